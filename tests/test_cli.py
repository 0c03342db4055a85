"""The gbc command end to end, as a user runs it (the installed console script, in a subprocess)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import shared_path

from gbc_framework.meshio import load_object
from gbc_framework.output import read_seg
from gbc_framework.wrench import force_closure, grasp_wrenches

GBC = shutil.which("gbc", path=str(Path(sys.executable).parent)) or shutil.which("gbc")


def gbc(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    assert GBC, "the gbc console script is not installed"
    env = dict(os.environ, GBC_DISABLE_PLUGIN_AUTOLOAD="1")
    return subprocess.run([GBC, *args], capture_output=True, text=True, env=env, cwd=cwd, timeout=600)


def _one_line_error(proc: subprocess.CompletedProcess, code: int = 2) -> str:
    assert proc.returncode == code, (proc.stdout, proc.stderr)
    lines = [line for line in proc.stderr.splitlines() if not line.startswith("gbc: warning")]
    assert len(lines) == 1 and lines[0].startswith("gbc: error: "), proc.stderr
    assert "Traceback" not in proc.stderr
    return lines[0]


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    d = tmp_path_factory.mktemp("demo")
    made = gbc("example", "mug", "-o", str(d / "mug.ply"))
    assert made.returncode == 0, made.stderr
    run = gbc("grasp", str(d / "mug.ply"), "-o", str(d / "out"), "--seed", "1")
    return d, run


def test_grasp_writes_a_verified_grasp_and_one_label_per_face(demo):
    d, run = demo
    assert run.returncode == 0, run.stderr
    assert "force closure: yes" in run.stdout
    doc = json.loads((d / "out" / "grasp.json").read_text())
    assert doc["schema"] == "gbc.grasp/1" and doc["success"]
    g = doc["grasp"]
    pts = np.array([c["point"] for c in g["contacts"]])
    nrm = np.array([c["normal"] for c in g["contacts"]])
    obj = load_object(d / "mug.ply")
    w = grasp_wrenches(pts, nrm, g["mu"], g["cone_edges"], obj.center_of_mass, obj.torque_scale)
    assert force_closure(w) and g["force_closure"] and g["epsilon"] > 0
    labels = read_seg(d / "out" / "segmentation.seg")
    assert labels.shape == (obj.face_count,)
    assert doc["selection"]["part"] in set(labels.tolist())
    assert doc["provenance"]["seed"] == 1
    assert set(doc["timings"]) >= {"segmenter", "closure", "total"}


def test_fingers_option(demo, tmp_path):
    d, _ = demo
    run = gbc("grasp", str(d / "mug.ply"), "-o", str(tmp_path), "--fingers", "3")
    assert run.returncode == 0, run.stderr
    assert json.loads((tmp_path / "grasp.json").read_text())["grasp"]["fingers"] == 3


def test_segment_command(demo, tmp_path):
    d, _ = demo
    out = tmp_path / "labels.seg"
    run = gbc("segment", str(d / "mug.ply"), "-o", str(out))
    assert run.returncode == 0, run.stderr
    assert len(out.read_text().splitlines()) == load_object(d / "mug.ply").face_count


def test_plugins_json_lists_every_stage():
    run = gbc("plugins", "--json")
    info = json.loads(run.stdout)
    assert set(info["stages"]) == {"segmenter", "primitives", "selector", "closure", "hand", "approach", "check"}
    assert all(info["stages"][s] for s in info["stages"])
    sampling = next(p for p in info["stages"]["closure"] if p["name"] == "sampling")
    assert sampling["provider"] == "gbc-grasping" and "mu" in sampling["params"]["properties"]
    assert "sampling" in gbc("plugins").stdout


def test_validate_and_schema(tmp_path):
    good = tmp_path / "good.yaml"
    good.write_text("version: 1\nseed: 2\nstages:\n  segmenter: {plugin: whole}\n")
    ok = gbc("validate", str(good))
    assert ok.returncode == 0 and "valid" in ok.stdout
    bad = tmp_path / "bad.yaml"
    bad.write_text("version: 1\nstages:\n  closure: {plugin: sampling, params: {mu: 0, colour: red}}\n")
    line = _one_line_error(gbc("validate", str(bad)))
    assert "stages.closure.params.mu" in line and "stages.closure.params.colour: unknown key" in line
    unknown = tmp_path / "unknown.yaml"
    unknown.write_text("stages:\n  segmenter: {plugin: x}\n")
    assert "unknown segmenter 'x'; choose one of: components, curvature, spectral, whole" in _one_line_error(
        gbc("validate", str(unknown))
    )
    schema = json.loads(gbc("schema").stdout)
    assert schema["title"] == "GBC pipeline file"


@pytest.mark.parametrize(
    "args,needle",
    [
        (["grasp", "missing.ply"], "missing.ply: file not found"),
        (["grasp"], "the following arguments are required"),
        (["frobnicate"], "invalid choice"),
        (["grasp", "x.ply", "--seed", "abc"], "invalid int value"),
        (["example", "teapot-of-doom", "-o", "t.ply"], "unknown example 'teapot-of-doom'"),
        (["validate", "nope.yaml"], "nope.yaml: file not found"),
    ],
)
def test_bad_arguments_give_one_line(args, needle, tmp_path):
    assert needle in _one_line_error(gbc(*args, cwd=tmp_path))


def test_bad_mesh_is_one_line_naming_the_file(tmp_path):
    bad = tmp_path / "nan.off"
    bad.write_text("OFF\n3 1 0\n0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n")
    line = _one_line_error(gbc("grasp", str(bad), "-o", str(tmp_path / "o")))
    assert str(bad) in line and "NaN" in line


def test_a_failure_in_a_batch_keeps_the_other_results(demo, tmp_path):
    d, _ = demo
    broken = tmp_path / "broken.ply"
    broken.write_text("not a mesh")
    run = gbc("grasp", str(d / "mug.ply"), str(broken), "-o", str(tmp_path / "batch"))
    assert run.returncode == 2
    assert (tmp_path / "batch" / "mug" / "grasp.json").exists()
    batch = json.loads((tmp_path / "batch" / "batch.json").read_text())
    rows = {Path(r["mesh"]).name: r for r in batch["objects"]}
    assert rows["mug.ply"]["ok"] and not rows["broken.ply"]["ok"]
    assert "cannot read" in rows["broken.ply"]["error"]


def test_example_list_and_formats(tmp_path):
    listed = gbc("example", "--list")
    for name in ("mug", "wine_glass", "hammer", "bottle", "spoon"):
        assert name in listed.stdout
    run = gbc("example", "hammer", "-o", str(tmp_path / "h.obj"))
    assert run.returncode == 0 and load_object(tmp_path / "h.obj").watertight
    assert "cannot write" in _one_line_error(gbc("example", "mug", "-o", str(tmp_path / "m.txt")))


def test_grasp_on_a_real_scanned_mug(tmp_path):
    mesh = shared_path("data", "objects", "ycb_025_mug.ply")
    run = gbc("grasp", str(mesh), "-o", str(tmp_path))
    assert run.returncode == 0, run.stderr
    doc = json.loads((tmp_path / "grasp.json").read_text())
    assert doc["grasp"]["force_closure"]
    assert len(read_seg(tmp_path / "segmentation.seg")) == doc["object"]["faces"]


def test_shipped_pipeline_files_validate():
    from conftest import REPO

    run = gbc("validate", str(REPO / "examples" / "pipelines" / "baseline.yaml"))
    assert run.returncode == 0, run.stderr


@pytest.mark.slow
def test_train_selector_writes_weights_a_pipeline_can_use(tmp_path, demo):
    d, _ = demo
    weights = tmp_path / "w.npz"
    run = gbc(
        "train-selector",
        "--seed",
        "1",
        "--variants",
        "20",
        "--epochs",
        "2",
        "--members",
        "2",
        "--realistic",
        "0",
        "--fragments",
        "0.5",
        "-o",
        str(weights),
    )
    assert run.returncode == 0, run.stderr
    assert "trained 2 MLPs" in run.stdout and "held-back variants" in run.stdout and weights.exists()
    from gbc_plugins.selectors.pair_model import load_weights

    assert load_weights(weights).meta["fragments"] == 0.5
    assert "--fragments must be a probability" in _one_line_error(
        gbc("train-selector", "--fragments", "1.5", "-o", str(tmp_path / "none.npz"))
    )
    assert "--members must be at least 1" in _one_line_error(
        gbc("train-selector", "--members", "0", "-o", str(tmp_path / "none.npz"))
    )
    assert "--workers must be at least 1" in _one_line_error(
        gbc("train-selector", "--workers", "0", "-o", str(tmp_path / "none.npz"))
    )
    pipeline = tmp_path / "p.yaml"
    pipeline.write_text(f"stages:\n  selector: {{plugin: mlp, params: {{weights: {weights}}}}}\n")
    assert gbc("grasp", str(d / "mug.ply"), "-p", str(pipeline), "-o", str(tmp_path / "o")).returncode == 0
    pipeline.write_text(f"stages:\n  selector: {{plugin: mlp, params: {{weights: {tmp_path / 'missing.npz'}}}}}\n")
    line = _one_line_error(gbc("grasp", str(d / "mug.ply"), "-p", str(pipeline), "-o", str(tmp_path / "o2")))
    assert "missing.npz: selector weights not found" in line


def test_catalogue_examples_are_generated(tmp_path):
    run = gbc("example", "teapot", "--seed", "2", "-o", str(tmp_path / "t.ply"))
    assert run.returncode == 0 and load_object(tmp_path / "t.ply").watertight
    assert "| teapot |" in gbc("example", "--catalogue").stdout


def test_negative_seed_and_ablation_validation(tmp_path, demo):
    d, _ = demo
    assert "--seed: must be a non-negative integer" in _one_line_error(
        gbc("grasp", str(d / "mug.ply"), "--seed", "-1", "-o", str(tmp_path))
    )
    ablation = tmp_path / "a.yaml"
    ablation.write_text(
        f"axes: {{seg: {{stage: segmenter, variants: {{w: {{plugin: whole}}}}}}}}\ndataset: "
        f"{{kind: meshes, path: {d}}}\n"
    )
    run = gbc("validate", str(ablation))
    assert run.returncode == 0 and "valid ablation (1 variants" in run.stdout
