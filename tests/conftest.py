"""Shared fixtures. Entry-point autoloading is off for the whole suite, so plugins installed on the
machine cannot leak into the tests; tests of entry points turn it back on explicitly. The hands'
reach-map cache goes to a fresh folder of the session, never the user's, removed when the process ends
(each xdist worker has its own)."""

from __future__ import annotations

import atexit
import os
import shutil
import tempfile
from pathlib import Path

os.environ["GBC_DISABLE_PLUGIN_AUTOLOAD"] = "1"
_SESSION_CACHE = tempfile.mkdtemp(prefix="gbc-test-cache-")
os.environ["GBC_CACHE_DIR"] = _SESSION_CACHE
atexit.register(shutil.rmtree, _SESSION_CACHE, ignore_errors=True)

import numpy as np  # noqa: E402
import pytest  # noqa: E402
import trimesh  # noqa: E402

from gbc_framework.examples import make_example  # noqa: E402
from gbc_framework.manager import PluginManager  # noqa: E402
from gbc_framework.meshio import load_object  # noqa: E402
from gbc_framework.version import installed_versions  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared"


def shared_path(*parts: str) -> Path:
    """A path inside ../shared, or skip the test when it is not there (a user's fresh clone)."""
    p = SHARED.joinpath(*parts)
    if not p.exists():
        pytest.skip(f"{p} not available")
    return p


def installed(distribution: str) -> bool:
    """Whether a distribution (an optional extra's package) is installed."""
    return bool(installed_versions([distribution]))


@pytest.fixture
def manager() -> PluginManager:
    return PluginManager(autoload=False)


@pytest.fixture(scope="session")
def mug_path(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("examples") / "mug.ply"
    make_example("mug").export(path)
    return path


@pytest.fixture(scope="session")
def mug(mug_path):
    return load_object(mug_path)


@pytest.fixture
def two_boxes_path(tmp_path) -> Path:
    a = trimesh.creation.box(extents=[0.1, 0.05, 0.05])
    b = trimesh.creation.box(extents=[0.03, 0.03, 0.03])
    b.apply_translation([0.2, 0, 0])
    path = tmp_path / "two_boxes.stl"
    trimesh.util.concatenate([a, b]).export(path)
    return path


@pytest.fixture
def dataset(tmp_path) -> Path:
    """A folder of three generated meshes (mug, hammer, box), as an ablation's dataset."""
    d = tmp_path / "meshes"
    d.mkdir()
    for name in ("mug", "hammer", "box"):
        make_example(name).export(d / f"{name}.ply")
    return d


def sphere_points(n: int, rng: np.random.Generator) -> np.ndarray:
    p = rng.normal(size=(n, 3))
    return p / np.linalg.norm(p, axis=1, keepdims=True)
