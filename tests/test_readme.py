"""The README's commands work as written, and its pipeline listings match the shipped files."""
from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess

import pytest

from conftest import REPO
from test_cli import GBC
from test_manager import EXAMPLE_PLUGIN, make_distribution

README = (REPO / "README.md").read_text()


def readme_commands() -> list[str]:
    blocks = re.findall(r"```[a-z]*\n(.*?)```", README, re.S)
    return [line.strip() for b in blocks for line in b.splitlines() if line.strip().startswith(".venv/bin/")]


RUN_ELSEWHERE = {"train-selector": "test_selectors.py::test_the_readme_training_command_reproduces_the_shipped_weights",
                 "train-ranker": "test_ranker.py::test_the_training_command_trains_weights_the_plugin_loads"}
"""README commands another test runs and checks more closely: the MLP's training as written (about two
minutes: run once, not twice), the ranker's on two objects (the full training takes minutes and
../shared; benchmarks/selection_cv.py reproduces the shipped weights with it)."""


def test_readme_documents_every_cli_command():
    from gbc_framework.cli import COMMANDS

    documented = {shlex.split(c)[1] for c in readme_commands() if c.startswith(".venv/bin/gbc ")}
    assert documented >= set(COMMANDS)


def test_readme_pipeline_listings_match_the_files():
    for name, body in re.findall(r"```yaml\n# (examples/pipelines/\S+)\n(.*?)```", README, re.S):
        assert (REPO / name).read_text() == body, name


def test_readme_commands_run_as_written(tmp_path):
    """Runs every `.venv/bin/...` command of the README in order, in a scratch copy of the layout
    `make demo` leaves (examples/ and build/demo/mug.ply); `pip install` of the example plugin is
    replaced by exposing it through real package metadata."""
    shutil.copytree(REPO / "examples", tmp_path / "examples")
    env = dict(os.environ, GBC_DISABLE_PLUGIN_AUTOLOAD="1")
    assert subprocess.run([GBC, "example", "mug", "-o", "build/demo/mug.ply"], cwd=tmp_path, env=env).returncode == 0
    ran = 0
    for command in readme_commands():
        argv = shlex.split(command)
        if argv[0] == ".venv/bin/pip":
            site = tmp_path / "site"
            make_distribution(site, "gbc-example-plugin", "0.1.0", {"slabs": "gbc_example_plugin"})
            env.update(GBC_DISABLE_PLUGIN_AUTOLOAD="0", PYTHONPATH=os.pathsep.join([str(site), str(EXAMPLE_PLUGIN)]))
            continue
        if argv[0] != ".venv/bin/gbc":
            pytest.fail(f"README command with an unknown program: {command}")
        if argv[1] in RUN_ELSEWHERE:
            continue
        proc = subprocess.run([GBC, *argv[1:]], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
        assert proc.returncode == 0, f"{command}\n{proc.stdout}\n{proc.stderr}"
        ran += 1
    assert ran == sum(c.startswith(".venv/bin/gbc ") and shlex.split(c)[1] not in RUN_ELSEWHERE for c in readme_commands())
