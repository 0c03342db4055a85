"""gbc ablate under faults: workers that die or hang, a killed parent, changed or corrupt result
files, and file names that repeat. A hostile plugin package is fake-installed for the workers."""

from __future__ import annotations

import json
import multiprocessing
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from test_cli import GBC
from test_manager import make_distribution

from gbc_framework.ablation import runner
from gbc_framework.ablation.runner import make_jobs, read_results, run_ablation
from gbc_framework.ablation.spec import load_ablation
from gbc_framework.ablation.workers import run_in_workers
from gbc_framework.examples import make_example

HOSTILE = '''
import os
import time

import numpy as np

from gbc_framework import NoParams, StagePlugin, hookimpl
from gbc_framework.records import Segmentation


class Whole:
    """One part, except on the object named box: there it {what}."""

    def __init__(self, params):
        pass

    def segment(self, obj, ctx):
        if obj.name == "box":
            {action}
        return Segmentation(np.zeros(obj.face_count, dtype=np.int64), "{name}")


@hookimpl
def gbc_segmenters():
    yield StagePlugin("{name}", Whole, NoParams, "hostile test segmenter")
'''


@pytest.fixture
def hostile(tmp_path, monkeypatch):
    """Fake-install segmenters ``dies`` (os._exit(9) on the box) and ``hangs`` (sleeps an hour on
    it), visible to forked workers, Dask workers and gbc subprocesses."""
    site = tmp_path / "site"
    site.mkdir()
    for name, what, action in (("dies", "kills its process", "os._exit(9)"), ("hangs", "hangs", "time.sleep(3600)")):
        (site / f"gbc_{name}_plugin.py").write_text(
            textwrap.dedent(HOSTILE.format(name=name, what=what, action=action))
        )
        make_distribution(site, f"gbc-{name}", "1.0", {name: f"gbc_{name}_plugin"})
    monkeypatch.syspath_prepend(str(site))
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(site), os.environ.get("PYTHONPATH", "")]))
    monkeypatch.setenv("GBC_DISABLE_PLUGIN_AUTOLOAD", "0")
    return site


def _ablation(tmp_path, dataset, variants: str, timeout: float = 120, seeds: str = "[0]") -> Path:
    path = tmp_path / "ablation.yaml"
    path.write_text(
        "version: 1\npipeline: {stages: {closure: {plugin: prop1, params: {max_seconds: 2, stop_after: 2}}}}\n"
        f"axes:\n  seg:\n    stage: segmenter\n    variants:\n{variants}"
        f"dataset: {{kind: meshes, path: {dataset}}}\nseeds: {seeds}\ntimeout: {timeout}\n"
    )
    return path


def test_a_worker_that_dies_is_a_failed_row_and_the_run_finishes(tmp_path, dataset, hostile):
    from gbc_framework.manager import PluginManager

    pm = PluginManager()
    ab = load_ablation(_ablation(tmp_path, dataset, "      dies: {plugin: dies}\n      whole: {plugin: whole}\n"), pm)
    rows = run_ablation(ab, tmp_path / "run", workers=2, progress=lambda r: None)
    assert len(rows) == 6
    (dead,) = [r for r in rows if not r["ok"]]
    assert dead["variant"] == "dies" and dead["object"] == "box"
    assert dead["error_class"] == "WorkerDied" and "exit code 9" in dead["error"]
    again = run_ablation(ab, tmp_path / "run", workers=2, resume=True, progress=lambda r: None)
    assert len(again) == 6  # nothing left to run: the dead job's row stands


@pytest.mark.slow
def test_a_hung_job_on_dask_is_cut_at_its_time_limit(tmp_path, dataset, hostile, monkeypatch):
    pytest.importorskip("distributed")
    from gbc_framework.manager import PluginManager

    monkeypatch.setattr(runner, "KILL_GRACE_S", 1.0)
    ab = load_ablation(
        _ablation(tmp_path, dataset, "      hangs: {plugin: hangs}\n      whole: {plugin: whole}\n", timeout=20),
        PluginManager(),
    )
    start = time.monotonic()
    rows = run_ablation(ab, tmp_path / "dask", workers=2, executor="dask", progress=lambda r: None)
    assert time.monotonic() - start < 120
    (hung,) = [r for r in rows if not r["ok"]]
    assert hung["variant"] == "hangs" and hung["object"] == "box" and hung["error_class"] == "JobTimeout"
    assert sum(r["ok"] for r in rows) == 5


def _children(pid: int) -> set[int]:
    out = set()
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.add(int(stat.parent.name))
    return out


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_workers_end_when_the_parent_is_killed(tmp_path, dataset, hostile):
    path = _ablation(tmp_path, dataset, "      hangs: {plugin: hangs}\n      whole: {plugin: whole}\n", timeout=600)
    proc = subprocess.Popen(
        [GBC, "ablate", str(path), "-o", str(tmp_path / "run"), "--workers", "2"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.time() + 120
    workers: set[int] = set()
    while time.time() < deadline and len(workers) < 2:
        workers = _children(proc.pid)
        time.sleep(0.2)
    assert len(workers) == 2
    time.sleep(1.0)  # let them arm their parent-death signal
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    deadline = time.time() + 15
    while time.time() < deadline and any(
        Path(f"/proc/{w}").exists() and "Z" not in Path(f"/proc/{w}/stat").read_text().rsplit(")", 1)[1].split()[0]
        for w in workers
        if Path(f"/proc/{w}/stat").exists()
    ):
        time.sleep(0.2)
    alive = [
        w
        for w in workers
        if Path(f"/proc/{w}/stat").exists() and Path(f"/proc/{w}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    ]
    assert not alive


def test_resume_after_the_ablation_changed_never_mixes_settings(tmp_path, dataset, manager):
    path = _ablation(tmp_path, dataset, "      whole: {plugin: whole}\n      comp: {plugin: components}\n")
    run_ablation(load_ablation(path, manager), tmp_path / "run", progress=lambda r: None)
    # comp's params change, whole is removed, curvature is new
    path.write_text(
        path.read_text()
        .replace("      whole: {plugin: whole}\n", "      curv: {plugin: whole}\n")
        .replace("{plugin: components}", "{plugin: components, params: {min_area_fraction: 0.2}}")
    )
    notes: list[str] = []
    ran: list[dict] = []
    rows = run_ablation(
        load_ablation(path, manager), tmp_path / "run", resume=True, progress=ran.append, note=notes.append
    )
    assert len(rows) == 6 and {r["variant"] for r in rows} == {"curv", "comp"} and len(ran) == 6
    assert any("'whole': no longer in the ablation (3 rows)" in n for n in notes)
    assert any("'comp': settings changed (3 rows)" in n for n in notes)
    stale = [json.loads(line) for line in (tmp_path / "run" / "results.stale.jsonl").read_text().splitlines()]
    assert len(stale) == 6
    again = run_ablation(
        load_ablation(path, manager), tmp_path / "run", resume=True, progress=ran.append, note=notes.append
    )
    assert len(again) == 6 and len(ran) == 6  # unchanged settings: nothing reruns


def test_a_corrupt_line_in_the_middle_keeps_every_good_row(tmp_path, dataset, manager):
    path = _ablation(tmp_path, dataset, "      whole: {plugin: whole}\n      comp: {plugin: components}\n")
    ab = load_ablation(path, manager)
    rows = run_ablation(ab, tmp_path / "run", progress=lambda r: None)
    results = tmp_path / "run" / "results.jsonl"
    lines = results.read_text().splitlines()
    lines[2] = lines[2][:40] + "\x00garbage"
    results.write_text("\n".join(lines) + "\n")
    ran: list[dict] = []
    again = run_ablation(ab, tmp_path / "run", resume=True, progress=ran.append, note=lambda text: None)
    assert len(again) == 6 and len(ran) == 1 and ran[0]["job"] == rows[2]["job"]
    assert [r["job"] for r in read_results(results)][:5] == [r["job"] for i, r in enumerate(rows) if i != 2]
    bad = (tmp_path / "run" / "results.jsonl.bad").read_text()
    assert bad.startswith("results.jsonl line 3: ") and "garbage" in bad


def test_meshes_sharing_a_stem_are_separate_jobs(tmp_path, manager):
    d = tmp_path / "same"
    d.mkdir()
    make_example("mug").export(d / "thing.ply")
    make_example("box").export(d / "thing.stl")
    path = _ablation(tmp_path, d, "      whole: {plugin: whole}\n")
    jobs = make_jobs(load_ablation(path, manager))
    assert len({j["id"] for j in jobs}) == 2 and {j["item"]["id"] for j in jobs} == {"thing.ply", "thing.stl"}


def _pid_and_workers(job: dict) -> dict:
    return {"job": job["id"], "pid": os.getpid()}


def test_no_more_workers_than_jobs():
    jobs = [{"id": str(i), "timeout": 0} for i in range(2)]
    seen = []
    for _row in run_in_workers(jobs, 16, _pid_and_workers):
        seen.append(len(multiprocessing.active_children()))
    assert max(seen) <= 2
