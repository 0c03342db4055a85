"""The install is reproducible: one lock pins every dependency, under a distribution name of our own."""

from __future__ import annotations

import importlib.metadata as metadata
import re

import tomllib
from conftest import REPO

import gbc_framework

LOCK = REPO / "requirements.lock"
MUST_PIN = (
    "numpy",
    "scipy",
    "trimesh",
    "manifold3d",
    "torch",
    "pytorch-kinematics",
    "coal",
    "ompl",
    "pluggy",
    "pydantic",
    "pyyaml",
    "rtree",
    "matplotlib",
    "pytest",
    "jsonschema",
    "dask",
    "example-robot-data",
)


def _pins() -> dict[str, str]:
    pins = {}
    for line in LOCK.read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            name, sep, version = line.partition("==")
            assert sep, f"requirements.lock: {line!r} is not an exact pin"
            pins[re.sub(r"[-_.]+", "-", name.lower())] = version
    return pins


def test_the_lock_pins_every_runtime_and_test_dependency_exactly():
    pins = _pins()
    assert set(MUST_PIN) <= set(pins), sorted(set(MUST_PIN) - set(pins))
    assert pins["torch"].startswith("2.13.0")  # the CPU build on the project's machines
    assert int(pins["manifold3d"].split(".")[0]) < 4  # 4.x unites other triangles (constraints.txt)


def test_every_declared_dependency_is_in_the_lock():
    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    declared = list(project["dependencies"]) + [d for extra in project["optional-dependencies"].values() for d in extra]
    names = {re.sub(r"[-_.]+", "-", re.split(r"[\s<>=!\[;~]", d, maxsplit=1)[0].lower()) for d in declared}
    assert names <= set(_pins()), sorted(names - set(_pins()))


def test_the_distribution_has_a_name_of_its_own():
    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    assert project["name"] == gbc_framework.DISTRIBUTION == "gbc-grasping"
    assert metadata.version(gbc_framework.DISTRIBUTION) == gbc_framework.__version__ == project["version"]
    assert metadata.entry_points(group="console_scripts", name="gbc")  # the command keeps its short name
