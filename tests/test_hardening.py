"""Faults a user or a plugin author meets (issue 25), through the installed gbc command: outputs
that are not regular files, a blocked batch member, permissions, hostile plugin packages, odd
pipeline files and inputs. Each says what went wrong in one line and loses nothing else."""

from __future__ import annotations

import json
import os
import stat
import subprocess
import textwrap
from pathlib import Path

import numpy as np
import pytest
import trimesh
from test_cli import GBC, _one_line_error, gbc
from test_manager import make_distribution

from gbc_framework.examples import make_example

FAST = "version: 1\nstages:\n  closure: {plugin: sampling, params: {max_seconds: 3, stop_after: 2}}\n"


@pytest.fixture(scope="module")
def meshes(tmp_path_factory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("meshes")
    out = {}
    for name in ("box", "mug", "hammer"):
        out[name] = d / f"{name}.ply"
        make_example(name).export(out[name])
    (d / "fast.yaml").write_text(FAST)
    out["fast"] = d / "fast.yaml"
    return out


def test_a_fifo_as_output_is_refused_before_any_work(tmp_path, meshes):
    fifo = tmp_path / "labels.seg"
    os.mkfifo(fifo)
    line = _one_line_error(gbc("segment", str(meshes["box"]), "-o", str(fifo)))
    assert "is a FIFO" in line and "regular files or new paths" in line
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)  # still the FIFO
    folder = tmp_path / "grasp.json"
    folder.mkdir()
    line = _one_line_error(gbc("grasp", str(meshes["box"]), "-p", str(meshes["fast"]), "-o", str(tmp_path)))
    assert "grasp.json" in line and "is a folder" in line


def test_a_blocked_batch_member_fails_alone(tmp_path, meshes):
    batch = tmp_path / "batch"
    batch.mkdir()
    (batch / "mug").write_text("in the way")
    run = gbc(
        "grasp",
        str(meshes["box"]),
        str(meshes["mug"]),
        str(meshes["hammer"]),
        "-p",
        str(meshes["fast"]),
        "-o",
        str(batch),
    )
    assert run.returncode == 1, run.stderr
    rows = {Path(r["mesh"]).stem: r for r in json.loads((batch / "batch.json").read_text())["objects"]}
    assert set(rows) == {"box", "mug", "hammer"}
    assert rows["box"]["ok"] and rows["hammer"]["ok"] and not rows["mug"]["ok"]
    assert "exists and is not a folder" in rows["mug"]["error"]
    assert (batch / "mug").read_text() == "in the way" and (batch / "hammer" / "grasp.json").is_file()


@pytest.mark.parametrize("mask", [0o022, 0o027])
def test_every_output_file_follows_the_umask(tmp_path, meshes, mask):
    out = tmp_path / "out"
    old = os.umask(mask)
    try:
        run = gbc("grasp", str(meshes["box"]), "-p", str(meshes["fast"]), "-o", str(out), "--render")
    finally:
        os.umask(old)
    assert run.returncode == 0, run.stderr
    modes = {p.name: stat.S_IMODE(p.stat().st_mode) for p in out.iterdir()}
    assert set(modes) == {"grasp.json", "segmentation.seg", "grasp.png"}
    assert set(modes.values()) == {0o666 & ~mask}


def _site_with(tmp_path: Path, name: str, source: str) -> tuple[Path, dict[str, str]]:
    site = tmp_path / "site"
    site.mkdir(exist_ok=True)
    (site / f"{name.replace('-', '_')}.py").write_text(textwrap.dedent(source))
    make_distribution(site, name, "1.0", {"p": name.replace("-", "_")})
    env = dict(
        os.environ,
        GBC_DISABLE_PLUGIN_AUTOLOAD="0",
        PYTHONPATH=os.pathsep.join([str(site), os.environ.get("PYTHONPATH", "")]),
    )
    return site, env


def test_a_package_that_exits_at_import_is_a_load_failure(tmp_path):
    _, env = _site_with(tmp_path, "gbc-exits", "import sys\nsys.exit(3)\n")
    listed = subprocess.run([GBC, "plugins"], capture_output=True, text=True, env=env, timeout=300)
    assert listed.returncode == 0 and "curvature" in listed.stdout
    assert "gbc-exits" in listed.stderr and "SystemExit: 3" in listed.stderr
    strict = subprocess.run([GBC, "--strict-plugins", "plugins"], capture_output=True, text=True, env=env, timeout=300)
    assert strict.returncode == 2 and "gbc-exits" in _one_line_error(strict)


def test_a_package_reusing_a_built_in_name_is_a_warning(tmp_path, meshes):
    _, env = _site_with(
        tmp_path,
        "gbc-clash",
        """
        from gbc_framework import StagePlugin, hookimpl
        @hookimpl
        def gbc_segmenters():
            yield StagePlugin("curvature", lambda params: None, description="impostor")
        """,
    )
    listed = subprocess.run([GBC, "plugins"], capture_output=True, text=True, env=env, timeout=300)
    assert listed.returncode == 0 and "impostor" not in listed.stdout
    assert "gbc-clash" in listed.stderr and "built-in" in listed.stderr
    run = subprocess.run(
        [GBC, "grasp", str(meshes["box"]), "-p", str(meshes["fast"]), "-o", str(tmp_path / "out")],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    assert run.returncode == 0, run.stderr
    assert json.loads((tmp_path / "out" / "grasp.json").read_text())["segmentation"]["method"] == "curvature"


def test_a_stage_that_exits_fails_its_object_and_the_batch_goes_on(tmp_path, meshes):
    _, env = _site_with(
        tmp_path,
        "gbc-quitter",
        """
        import sys
        from gbc_framework import NoParams, StagePlugin, hookimpl
        class Quits:
            def __init__(self, params):
                pass
            def segment(self, obj, ctx):
                if obj.name == "mug":
                    sys.exit(0)
                from gbc_plugins.segmenters.whole import WholeSegmenter
                return WholeSegmenter(params).segment(obj, ctx)
        params = None
        @hookimpl
        def gbc_segmenters():
            yield StagePlugin("quits", Quits, NoParams)
        """,
    )
    pipeline = tmp_path / "quits.yaml"
    pipeline.write_text(FAST + "  segmenter: {plugin: quits}\n")
    run = subprocess.run(
        [GBC, "grasp", str(meshes["mug"]), str(meshes["box"]), "-p", str(pipeline), "-o", str(tmp_path / "b")],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    assert run.returncode == 1
    assert "stage segmenter (plugin 'quits') failed: SystemExit" in run.stderr
    rows = json.loads((tmp_path / "b" / "batch.json").read_text())["objects"]
    assert [r["ok"] for r in rows] == [False, True]


def test_odd_pipeline_files_get_one_line_errors(tmp_path, meshes):
    deep = tmp_path / "deep.yaml"
    deep.write_text("stages: " + "{a: " * 1000 + "1" + "}" * 1000 + "\n")
    assert "nested too deeply" in _one_line_error(gbc("validate", str(deep)))
    for stages, error in (
        ("closure: {plugin: prop1, params: {max_seconds: .inf}}", "max_seconds: Input should be a finite number"),
        ("hand: {plugin: rlg, params: {hand: dlrr}}", "unknown hand 'dlrr'; choose one of: "),
        ("approach: {plugin: ompl}", "plugin 'ompl' needs a hand stage"),
        ("hand: {plugin: rlg, params: {hand: dlr, fingers: 5}}", "hand 'dlr' has 4 fingers, 5 asked"),
    ):
        odd = tmp_path / "odd.yaml"
        odd.write_text(f"stages:\n  {stages}\n")
        assert error in _one_line_error(gbc("validate", str(odd))), stages


def test_max_seconds_stops_a_run(tmp_path, meshes):
    slow = tmp_path / "slow.yaml"
    slow.write_text(
        "stages:\n  closure: {plugin: sampling, params: {max_seconds: 600, stop_after: 0, max_iterations: 100000000}}\n"
    )
    line = _one_line_error(
        gbc("grasp", str(meshes["mug"]), "-p", str(slow), "-o", str(tmp_path / "o"), "--max-seconds", "3"), code=1
    )
    assert "exceeded the time limit of 3 s (--max-seconds)" in line


def test_nan_weights_are_an_error_naming_the_file(tmp_path, meshes):
    from gbc_plugins.selectors.pair_model import load_weights

    weights = load_weights()
    bad = tmp_path / "nan.npz"
    np.savez(bad, **{**weights.arrays(), "w1": weights.w1 * np.nan})
    pipeline = tmp_path / "nan.yaml"
    pipeline.write_text(f"stages:\n  selector: {{plugin: mlp, params: {{weights: {bad}}}}}\n")
    line = _one_line_error(gbc("grasp", str(meshes["box"]), "-p", str(pipeline), "-o", str(tmp_path / "o")))
    assert str(bad) in line and "NaN or infinite" in line


def test_a_reader_that_goes_away_ends_gbc_quietly():
    run = subprocess.run(
        f"'{GBC}' plugins | true",
        shell=True,
        capture_output=True,
        text=True,
        timeout=300,
        env=dict(os.environ, GBC_DISABLE_PLUGIN_AUTOLOAD="1"),
        executable="/bin/bash",
    )
    assert "Error" not in run.stderr and "Traceback" not in run.stderr


def test_latin1_bytes_in_an_obj_are_read(tmp_path):
    path = tmp_path / "tet.obj"
    path.write_bytes(
        b"# caf\xe9 cr\xe9\xe9\nv 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 0.1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
    )
    run = gbc("segment", str(path), "-o", str(tmp_path / "tet.seg"))
    assert run.returncode == 0, run.stderr
    assert "read as Latin-1" in run.stderr and len((tmp_path / "tet.seg").read_text().split()) == 4


def test_a_flipped_half_box_is_grasped_with_outward_normals(tmp_path):
    box = trimesh.creation.box(extents=[0.05, 0.06, 0.15])
    faces = box.faces.copy()
    faces[:6] = faces[:6, ::-1]
    path = tmp_path / "box.ply"
    trimesh.Trimesh(box.vertices, faces, process=False).export(path)
    pipeline = tmp_path / "fast.yaml"
    pipeline.write_text(FAST)
    run = gbc("grasp", str(path), "-p", str(pipeline), "-o", str(tmp_path / "o"))
    assert run.returncode == 0, run.stderr
    assert "6 of 12 faces were wound" in run.stderr and "not watertight" not in run.stderr
    grasp = json.loads((tmp_path / "o" / "grasp.json").read_text())["grasp"]
    com = np.zeros(3)
    for c in grasp["contacts"]:
        assert np.dot(np.array(c["normal"]), np.array(c["point"]) - com) > 0  # out of the box


def test_gbc_errors_cross_a_process_pool_whole():
    """A worker's error (a bad view in ``gbc train-ranker --workers 2``) reaches the parent as the
    same one-line error, not as a broken pool."""
    import pickle

    from gbc_framework.destinations import OutputError
    from gbc_framework.errors import ConfigError, MeshError, StageError

    for error in (
        ConfigError("<pipeline>", ["stages.primitives.plugin: Field required"]),
        MeshError("a.ply", "no faces"),
        StageError("a.ply", "primitives", "superquadric", ValueError("bad")),
        OutputError("out", "a FIFO"),
    ):
        back = pickle.loads(pickle.dumps(error))
        assert type(back) is type(error) and str(back) == str(error)
