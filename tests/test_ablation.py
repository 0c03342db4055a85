"""gbc ablate: variants × dataset × seeds, locally and on a Dask LocalCluster, resumable after SIGKILL."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest
from test_cli import GBC

from gbc_framework.ablation.report import write_report
from gbc_framework.ablation.runner import read_results, run_ablation
from gbc_framework.ablation.spec import load_ablation
from gbc_framework.errors import ConfigError, GBCError

FAST = "{plugin: prop1, params: {max_seconds: 2, stop_after: 2}}"


def _ablation(tmp_path, dataset, variants=None, extra="", seeds="[0]") -> Path:
    variants = variants or "      whole: {plugin: whole}\n      components: {plugin: components}\n"
    path = tmp_path / "ablation.yaml"
    path.write_text(
        f"version: 1\npipeline: {{stages: {{closure: {FAST}}}}}\naxes:\n  seg:\n    stage: segmenter\n    "
        f"variants:\n{variants}"
        f"dataset: {{kind: meshes, path: {dataset}}}\nseeds: {seeds}\ntimeout: 60\n{extra}"
    )
    return path


def _check_run(rundir: Path, rows: list[dict], expected: int) -> None:
    assert len(rows) == expected and len({r["job"] for r in rows}) == expected
    assert all(r["ok"] for r in rows), [r.get("error") for r in rows if not r["ok"]]
    assert (rundir / "results.csv").read_text().count("\n") == expected + 1
    manifest = json.loads((rundir / "manifest.json").read_text())
    assert manifest["schema"] == "gbc.ablation/1" and len(manifest["variants"]) == 2
    summary = write_report(rows, rundir)
    assert "| whole |" in summary.read_text() and (rundir / "success_by_variant.png").stat().st_size > 1000


def test_local_ablation_with_two_workers(tmp_path, dataset, manager):
    ab = load_ablation(_ablation(tmp_path, dataset), manager)
    rows = run_ablation(ab, tmp_path / "run", workers=2, progress=lambda r: None)
    _check_run(tmp_path / "run", rows, 6)
    assert len({r["worker_pid"] for r in rows}) == 2 and os.getpid() not in {
        r["worker_pid"] for r in rows
    }  # each worker took a job
    by = {(r["variant"], r["object"]): r for r in rows}
    assert by[("whole", "mug")]["parts"] == 1 and by[("components", "mug")]["force_closure"]


def test_dask_local_cluster_with_two_workers(tmp_path, dataset, manager):
    pytest.importorskip("distributed")
    ab = load_ablation(_ablation(tmp_path, dataset), manager)
    rows = run_ablation(ab, tmp_path / "dask", workers=2, executor="dask", progress=lambda r: None)
    _check_run(tmp_path / "dask", rows, 6)


def test_a_failing_job_is_a_row_and_the_run_goes_on(tmp_path, dataset, manager):
    (dataset / "broken.ply").write_text("not a mesh")
    ab = load_ablation(_ablation(tmp_path, dataset), manager)
    rows = run_ablation(ab, tmp_path / "run", progress=lambda r: None)
    failed = [r for r in rows if not r["ok"]]
    assert len(rows) == 8 and len(failed) == 2
    assert {r["error_class"] for r in failed} == {"MeshError"} and "broken.ply" in failed[0]["error"]


def test_a_variant_with_a_bad_param_is_rejected_before_any_job(tmp_path, dataset, manager):
    path = _ablation(
        tmp_path,
        dataset,
        variants="      whole: {plugin: whole}\n      comp: {plugin: components, params: {min_area_fraction: 2}}\n",
    )
    with pytest.raises(ConfigError) as info:
        load_ablation(path, manager)
    assert "variant comp: stages.segmenter.params.min_area_fraction" in str(info.value)
    assert not (tmp_path / "run").exists()


def test_unknown_keys_and_an_existing_run_are_errors(tmp_path, dataset, manager):
    with pytest.raises(ConfigError, match="axes.seg.stage"):
        load_ablation(
            _ablation(tmp_path, dataset).parent
            / _write(
                tmp_path,
                "x.yaml",
                f"dataset: {{kind: meshes, path: {dataset}}}\naxes: "
                f"{{seg: {{stage: grasper, variants: {{a: {{plugin: whole}}}}}}}}\n",
            ),
            manager,
        )
    ab = load_ablation(_ablation(tmp_path, dataset, seeds="[0]"), manager)
    run_ablation(ab, tmp_path / "run", progress=lambda r: None)
    with pytest.raises(GBCError, match="--resume"):
        run_ablation(ab, tmp_path / "run", progress=lambda r: None)


def _write(tmp_path, name, text):
    (tmp_path / name).write_text(text)
    return tmp_path / name


def test_job_time_limit(tmp_path, dataset, manager):
    path = _ablation(tmp_path, dataset, variants="      curvature: {plugin: curvature}\n      whole: {plugin: whole}\n")
    path.write_text(path.read_text().replace("timeout: 60", "timeout: 0.001"))
    rows = run_ablation(load_ablation(path, manager), tmp_path / "run", progress=lambda r: None)
    assert any(r["error_class"] == "JobTimeout" for r in rows)


@pytest.mark.slow
def test_killed_run_resumes_without_losing_or_repeating_jobs(tmp_path, dataset):
    path = _ablation(tmp_path, dataset, seeds="[0, 1, 2]")
    env = dict(os.environ, GBC_DISABLE_PLUGIN_AUTOLOAD="1")
    rundir = tmp_path / "run"
    proc = subprocess.Popen(
        [GBC, "ablate", str(path), "-o", str(rundir)], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    results = rundir / "results.jsonl"
    deadline = time.time() + 120
    while time.time() < deadline and (not results.exists() or results.read_text().count("\n") < 3):
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    before = read_results(results)
    assert 3 <= len(before) < 18
    with open(results, "a") as fh:
        fh.write('{"job": "torn')  # a line cut by the kill
    run = subprocess.run(
        [GBC, "ablate", str(path), "-o", str(rundir), "--resume"], env=env, capture_output=True, text=True, timeout=600
    )
    assert run.returncode == 0, run.stderr
    rows = read_results(results)
    assert len(rows) == 18 and len({r["job"] for r in rows}) == 18
    assert [r["job"] for r in rows[: len(before)]] == [r["job"] for r in before]
    assert "summary.md" in run.stdout and (rundir / "summary.md").exists()
