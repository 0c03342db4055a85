"""The commands of the README and docs/ work as written, and their pipeline listings match the shipped files."""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
from pathlib import Path

import pytest
from conftest import REPO
from test_cli import GBC
from test_manager import EXAMPLE_PLUGIN, make_distribution

README = (REPO / "README.md").read_text()
DOC_ORDER = (
    "cli",
    "pipelines",
    "segmentation",
    "primitives",
    "selection",
    "closure",
    "hands",
    "check",
    "hooks",
    "conventions",
    "install",
)
"""docs/*.md pages in the order their commands run (after the README's); every page is listed."""
DOCS = [README] + [(REPO / "docs" / f"{name}.md").read_text() for name in DOC_ORDER]
BENCHMARK = ".venv/bin/python benchmarks/"
"""Benchmark commands are documented, not run by the suite (they take minutes and need ../shared)."""


def readme_commands() -> list[str]:
    """Every `.venv/bin/...` line of a code block in the README and then docs/, in order."""
    blocks = [b for text in DOCS for b in re.findall(r"```[a-z]*\n(.*?)```", text, re.S)]
    lines = [line.strip() for b in blocks for line in b.splitlines()]
    return [line for line in lines if line.startswith(".venv/bin/") and not line.startswith(BENCHMARK)]


def test_every_docs_page_is_checked():
    assert {p.stem for p in (REPO / "docs").glob("*.md")} - {"catalogue"} == set(DOC_ORDER)


RUN_ELSEWHERE = {
    "train-selector": "test_selectors.py::test_the_readme_training_command_reproduces_the_shipped_weights",
    "train-ranker": "test_ranker.py::test_the_training_command_trains_weights_the_plugin_loads",
}
"""README commands another test runs and checks more closely: the MLP's training as written (about two
minutes: run once, not twice), the ranker's on two objects (the full training takes minutes and
../shared; benchmarks/selection_cv.py reproduces the shipped weights with it)."""


def test_readme_documents_every_cli_command():
    from gbc_framework.cli import commands
    from gbc_framework.manager import PluginManager

    documented = {shlex.split(c)[1] for c in readme_commands() if c.startswith(".venv/bin/gbc ")}
    assert documented >= set(commands(PluginManager(autoload=False)))


def test_readme_pipeline_listings_match_the_files():
    listings = [m for text in DOCS for m in re.findall(r"```yaml\n# (examples/pipelines/\S+)\n(.*?)```", text, re.S)]
    assert len(listings) >= 3
    for name, body in listings:
        assert (REPO / name).read_text() == body, name


@pytest.mark.slow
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
        if argv[0] == ".venv/bin/python" and argv[1].startswith("examples/"):  # an example script
            proc = subprocess.run(
                [str(Path(GBC).with_name("python")), *argv[1:]],
                cwd=tmp_path,
                env=env,
                capture_output=True,
                text=True,
                timeout=600,
            )
            assert proc.returncode == 0, f"{command}\n{proc.stdout}\n{proc.stderr}"
            continue
        if argv[0] != ".venv/bin/gbc":
            pytest.fail(f"README command with an unknown program: {command}")
        if argv[1] in RUN_ELSEWHERE:
            continue
        proc = subprocess.run([GBC, *argv[1:]], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
        assert proc.returncode == 0, f"{command}\n{proc.stdout}\n{proc.stderr}"
        ran += 1
    assert ran == sum(
        c.startswith(".venv/bin/gbc ") and shlex.split(c)[1] not in RUN_ELSEWHERE for c in readme_commands()
    )
