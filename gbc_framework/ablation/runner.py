"""Run an ablation: jobs on local worker processes or a Dask cluster, results appended as they come.

``results.jsonl`` is the record: one JSON line per finished job, written by this process alone,
flushed and fsynced, so a run killed at any moment loses at most the jobs still running; a partial
last line is dropped on resume. ``--resume`` skips every job already in it. ``results.csv`` is
rebuilt from it (same rows), and ``manifest.json`` records versions, the ablation, git revision
and machine.
"""
from __future__ import annotations

import csv
import importlib.metadata as metadata
import json
import os
import platform
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any, Callable, Iterable

from .. import __version__
from ..errors import GBCError
from ..pipeline import PROVENANCE_PACKAGES
from .datasets import load_dataset
from .jobs import job_id, run_job
from .spec import Ablation


def make_jobs(ab: Ablation) -> list[dict[str, Any]]:
    items = load_dataset(ab.dataset.kind, ab.dataset.path, ab.dataset.limit)
    jobs = []
    for v in ab.variants:
        for item in items:
            for seed in ab.seeds:
                jobs.append({"id": job_id(v.name, item.id, seed), "variant": v.name, "choices": v.choices, "pipeline": v.pipeline,
                             "seed": seed, "timeout": ab.timeout,
                             "item": {"id": item.id, "mesh": item.mesh, "labels": item.labels, "segmentations": list(item.segmentations)}})
    return jobs


def read_results(path: Path) -> list[dict[str, Any]]:
    """Rows of a results.jsonl; a torn last line (a killed run) is dropped and truncated away."""
    if not path.exists():
        return []
    rows, good = [], 0
    with open(path, "rb") as fh:
        data = fh.read()
    for line in data.splitlines(keepends=True):
        try:
            rows.append(json.loads(line))
            good += len(line)
        except json.JSONDecodeError:
            break
    if good < len(data):
        with open(path, "r+b") as fh:
            fh.truncate(good)
    return rows


def _git_revision() -> str | None:
    try:
        return subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5, cwd=Path(__file__).parent).stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        return None


def write_manifest(rundir: Path, ab: Ablation, executor: str, workers: int) -> None:
    packages = {}
    for pkg in (*PROVENANCE_PACKAGES, "dask", "distributed"):
        try:
            packages[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            pass
    manifest = {
        "schema": "gbc.ablation/1", "gbc_version": __version__, "ablation_file": ab.source, "ablation": ab.raw,
        "variants": [{"name": v.name, "choices": v.choices, "pipeline": v.pipeline} for v in ab.variants],
        "seeds": list(ab.seeds), "executor": executor, "workers": workers, "git_revision": _git_revision(),
        "machine": {"platform": platform.platform(), "python": sys.version.split()[0], "cpus": os.cpu_count()}, "packages": packages,
        "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }
    (rundir / "manifest.json").write_text(json.dumps(manifest, indent=1, default=str) + "\n")


def write_csv(rows: list[dict[str, Any]], path: Path) -> None:
    keys: list[str] = []
    for r in rows:
        keys.extend(k for k in r if k not in keys and k != "traceback")
    tmp = path.with_suffix(".csv.tmp")
    with open(tmp, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    os.replace(tmp, path)


class _Progress:
    def __init__(self, total: int, stream=sys.stderr):
        self.total, self.done, self.stream = total, 0, stream
        self.tty = stream.isatty()
        self.start = time.perf_counter()

    def __call__(self, row: dict[str, Any]) -> None:
        self.done += 1
        state = "ok" if row.get("ok") else f"failed ({row.get('error_class')})"
        text = f"[{self.done}/{self.total}] {row['variant']} {row['object']} seed {row['seed']}: {state} {row.get('seconds', 0):.1f} s"
        if self.tty:
            bar = "#" * int(30 * self.done / max(self.total, 1))
            self.stream.write(f"\r[{bar:<30}] {self.done}/{self.total} {time.perf_counter() - self.start:.0f} s  ")
            if self.done == self.total:
                self.stream.write("\n")
        else:
            self.stream.write(text + "\n")
        self.stream.flush()


def _run_local(jobs: list[dict], workers: int) -> Iterable[dict]:
    if workers <= 1:
        for j in jobs:
            yield run_job(j)
        return
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures = [pool.submit(run_job, j) for j in jobs]
        for f in as_completed(futures):
            yield f.result()


def _run_dask(jobs: list[dict], workers: int, scheduler: str | None) -> Iterable[dict]:
    try:
        from distributed import Client, LocalCluster, as_completed as dask_completed
    except ImportError:
        raise GBCError("--executor dask needs Dask: pip install 'gbc-grasping[dask]'") from None
    cluster = None
    if scheduler:
        client = Client(scheduler)
    else:
        cluster = LocalCluster(n_workers=max(workers, 1), threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
    try:
        futures = client.map(run_job, jobs, key=[f"gbc-{i}-{j['id']}" for i, j in enumerate(jobs)], pure=False)
        for f in dask_completed(futures):
            yield f.result()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def run_ablation(ab: Ablation, rundir: str | Path, *, workers: int = 1, executor: str = "local", scheduler: str | None = None,
                 resume: bool = False, progress: Callable[[dict], None] | None = None) -> list[dict[str, Any]]:
    """Run every job not yet finished; return all rows of the run."""
    out = Path(rundir)
    out.mkdir(parents=True, exist_ok=True)
    results = out / "results.jsonl"
    if results.exists() and results.stat().st_size and not resume:
        raise GBCError(f"{results}: a run is already there; use --resume to continue it or another -o")
    rows = read_results(results)
    done = {r["job"] for r in rows}
    jobs = [j for j in make_jobs(ab) if j["id"] not in done]
    from .html_report import safe_name

    for j in jobs:  # each job keeps its grasp.json + segmentation.seg (for pictures and viewers)
        j["outdir"] = str(out / "jobs" / safe_name(j["id"]))
    write_manifest(out, ab, executor, workers)
    report = progress or _Progress(len(jobs))
    runner = _run_dask(jobs, workers, scheduler) if executor == "dask" else _run_local(jobs, workers)
    with open(results, "a", encoding="utf-8") as fh:
        for row in runner:
            fh.write(json.dumps(row, default=str) + "\n")
            fh.flush()
            os.fsync(fh.fileno())
            rows.append(row)
            report(row)
    write_csv(rows, out / "results.csv")
    return rows
