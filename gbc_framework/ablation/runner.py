"""Run an ablation: jobs on local worker processes or a Dask cluster, results appended as they come.

``results.jsonl`` is the record: one JSON line per finished job, written by this process alone,
flushed and fsynced, so a run killed at any moment loses at most the jobs still running. Every
job is keyed by a hash of its settings: ``--resume`` skips the jobs already in it with the same
settings, and sets aside (never deletes, never counts) torn or corrupt lines and rows whose settings
changed. ``results.csv`` is rebuilt from it (same rows), and ``manifest.json`` records versions, the
ablation, git revision and machine.
"""

from __future__ import annotations

import csv
import hashlib
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Callable, Iterable

from ..destinations import atomic_write, atomic_write_text, check_folder
from ..errors import GBCError
from ..pipeline import PROVENANCE_PACKAGES
from ..version import __version__, installed_versions
from .datasets import load_dataset
from .jobs import job_id, run_job
from .spec import Ablation
from .workers import KILL_GRACE_S, failed_row, run_in_workers


def _file_digest(path: str) -> str:
    digest = hashlib.sha256()
    try:
        with open(path, "rb") as fh:
            for block in iter(lambda: fh.read(1 << 20), b""):
                digest.update(block)
    except OSError as exc:  # the job itself reports the unreadable mesh
        digest.update(f"unreadable: {exc}".encode())
    return digest.hexdigest()


def settings_hash(settings: dict[str, Any]) -> str:
    """A short hash of everything a job's result depends on."""
    return hashlib.sha256(json.dumps(settings, sort_keys=True, default=str).encode()).hexdigest()[:16]


def make_jobs(ab: Ablation) -> list[dict[str, Any]]:
    """One job per variant × object × seed, each keyed by a hash of its complete settings: the
    variant's pipeline, the seed, the time limit, and the mesh file's and labels' contents."""
    items = load_dataset(ab.dataset.kind, ab.dataset.path, ab.dataset.limit)
    digests = {item.mesh: _file_digest(item.mesh) for item in items}
    jobs = []
    for v in ab.variants:
        for item in items:
            for seed in ab.seeds:
                job = {
                    "id": job_id(v.name, item.id, seed),
                    "variant": v.name,
                    "choices": v.choices,
                    "pipeline": v.pipeline,
                    "seed": seed,
                    "timeout": ab.timeout,
                    "item": {
                        "id": item.id,
                        "mesh": item.mesh,
                        "labels": item.labels,
                        "segmentations": list(item.segmentations),
                    },
                }
                job["settings"] = settings_hash(
                    {
                        "pipeline": v.pipeline,
                        "seed": seed,
                        "timeout": ab.timeout,
                        "mesh": digests[item.mesh],
                        "labels": item.labels,
                        "segmentations": [_file_digest(f) for f in item.segmentations],
                    }
                )
                jobs.append(job)
    return jobs


def read_results(path: Path) -> list[dict[str, Any]]:
    """The parseable rows of a results.jsonl (read only: a bad line is skipped)."""
    return _parse_results(path)[0]


def _parse_results(path: Path) -> tuple[list[dict[str, Any]], list[tuple[int, str]]]:
    if not path.exists():
        return [], []
    rows, bad = [], []
    for number, line in enumerate(path.read_bytes().decode("utf-8", errors="replace").splitlines(), start=1):
        if not line.strip():
            continue
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            row = None
        if isinstance(row, dict) and isinstance(row.get("job"), str):
            rows.append(row)
        else:
            bad.append((number, line))
    return rows, bad


def repair_results(path: Path) -> tuple[list[dict[str, Any]], Path | None]:
    """Keep every parseable row of a results.jsonl; lines that are not (a line torn by a kill, a
    corrupt line anywhere) are moved to ``results.jsonl.bad`` with their line numbers. Returns the
    rows and the .bad file when there was one."""
    rows, bad = _parse_results(path)
    if not bad:
        return rows, None
    aside = path.with_name(path.name + ".bad")
    with open(aside, "a", encoding="utf-8") as fh:
        fh.write("".join(f"{path.name} line {number}: {line}\n" for number, line in bad))
    atomic_write_text(path, "".join(json.dumps(r, default=str) + "\n" for r in rows))
    return rows, aside


def split_for_resume(
    rows: list[dict[str, Any]], jobs: list[dict[str, Any]]
) -> tuple[list[dict[str, Any]], list[dict[str, Any]], list[str]]:
    """Rows still valid for these jobs (same id, same settings), the rows that are not, and what
    changed, per variant: a row never stands for settings it was not run with."""
    current = {j["id"]: j for j in jobs}
    keep, stale, seen = [], [], set()
    changed: dict[str, dict[str, int]] = {}
    for r in rows:
        job = current.get(r["job"])
        if job is not None and r.get("settings") == job["settings"] and r["job"] not in seen:
            keep.append(r)
            seen.add(r["job"])
            continue
        stale.append(r)
        why = (
            "a repeated row"
            if job is not None and r["job"] in seen
            else ("settings changed" if job is not None else "no longer in the ablation")
        )
        counts = changed.setdefault(str(r.get("variant")), {})
        counts[why] = counts.get(why, 0) + 1
    notes = [
        f"variant {v!r}: " + ", ".join(f"{why} ({n} row{'s' if n != 1 else ''})" for why, n in whys.items())
        for v, whys in changed.items()
    ]
    return keep, stale, notes


def _git_revision() -> str | None:
    try:
        return (
            subprocess.run(
                ["git", "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5, cwd=Path(__file__).parent
            ).stdout.strip()
            or None
        )
    except (OSError, subprocess.SubprocessError):
        return None


def write_manifest(rundir: Path, ab: Ablation, executor: str, workers: int) -> None:
    packages = installed_versions((*PROVENANCE_PACKAGES, "dask", "distributed"))
    manifest = {
        "schema": "gbc.ablation/1",
        "gbc_version": __version__,
        "ablation_file": ab.source,
        "ablation": ab.raw,
        "variants": [{"name": v.name, "choices": v.choices, "pipeline": v.pipeline} for v in ab.variants],
        "seeds": list(ab.seeds),
        "executor": executor,
        "workers": workers,
        "git_revision": _git_revision(),
        "machine": {"platform": platform.platform(), "python": sys.version.split()[0], "cpus": os.cpu_count()},
        "packages": packages,
        "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }
    atomic_write_text(rundir / "manifest.json", json.dumps(manifest, indent=1, default=str) + "\n")


def write_csv(rows: list[dict[str, Any]], path: Path) -> None:
    keys: list[str] = []
    for r in rows:
        keys.extend(k for k in r if k not in keys and k != "traceback")

    def write(tmp: Path) -> None:
        with open(tmp, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=keys, extrasaction="ignore")
            w.writeheader()
            w.writerows(rows)

    atomic_write(path, write)


class _Progress:
    def __init__(self, total: int, stream=sys.stderr):
        self.total, self.done, self.stream = total, 0, stream
        self.tty = stream.isatty()
        self.start = time.perf_counter()

    def __call__(self, row: dict[str, Any]) -> None:
        self.done += 1
        state = "ok" if row.get("ok") else f"failed ({row.get('error_class')})"
        job = f"{row['variant']} {row['object']} seed {row['seed']}"
        text = f"[{self.done}/{self.total}] {job}: {state} {row.get('seconds', 0):.1f} s"
        if self.tty:
            bar = "#" * int(30 * self.done / max(self.total, 1))
            self.stream.write(f"\r[{bar:<30}] {self.done}/{self.total} {time.perf_counter() - self.start:.0f} s  ")
            if self.done == self.total:
                self.stream.write("\n")
        else:
            self.stream.write(text + "\n")
        self.stream.flush()


def _run_local(jobs: list[dict], workers: int) -> Iterable[dict]:
    return run_in_workers(jobs, workers, run_job)


def _run_dask(jobs: list[dict], workers: int, scheduler: str | None) -> Iterable[dict]:
    """Jobs on a Dask cluster, as many in flight as it has workers. A job past its time limit (plus
    a grace period) is cancelled and the worker running it restarted: a hang cannot stall the run."""
    try:
        from distributed import Client, LocalCluster
        from distributed import wait as dask_wait
    except ImportError:
        raise GBCError("--executor dask needs Dask: pip install 'gbc-grasping[dask]'") from None
    cluster = None
    if scheduler:
        client = Client(scheduler)
    else:
        cluster = LocalCluster(
            n_workers=max(1, min(workers, len(jobs))), threads_per_worker=1, processes=True, dashboard_address=None
        )
        client = Client(cluster)
    try:
        slots = max(1, len(client.scheduler_info().get("workers", {})) or workers)
        queue = list(reversed(jobs))
        active: dict[Any, tuple[dict, float, float]] = {}
        counter = 0
        while queue or active:
            while queue and len(active) < slots:
                job = queue.pop()
                counter += 1
                future = client.submit(run_job, job, key=f"gbc-{counter}-{job['id']}", pure=False)
                limit = float(job.get("timeout") or 0)
                active[future] = (
                    job,
                    time.perf_counter(),
                    time.monotonic() + limit + KILL_GRACE_S if limit > 0 else float("inf"),
                )
            wait_s = min(5.0, max(0.05, min(d for _, _, d in active.values()) - time.monotonic()))
            try:
                done = dask_wait(list(active), timeout=wait_s, return_when="FIRST_COMPLETED").done
            except TimeoutError:
                done = set()
            for future in done:
                job, began, _ = active.pop(future)
                try:
                    yield future.result()
                except Exception as exc:  # a worker lost for good (KilledWorker), a cancelled task
                    yield failed_row(job, type(exc).__name__, f"{exc} (on Dask)", time.perf_counter() - began)
            now = time.monotonic()
            for future in [f for f, (_, _, deadline) in active.items() if now > deadline]:
                job, began, _ = active.pop(future)
                holders = [addr for addr, keys in client.processing().items() if future.key in keys]
                future.cancel()
                if holders:
                    client.restart_workers(holders, raise_for_error=False)
                yield failed_row(
                    job,
                    "JobTimeout",
                    f"job exceeded the time limit of {job['timeout']:g} s and did not stop; "
                    "its Dask worker was restarted",
                    time.perf_counter() - began,
                )
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def run_ablation(
    ab: Ablation,
    rundir: str | Path,
    *,
    workers: int = 1,
    executor: str = "local",
    scheduler: str | None = None,
    resume: bool = False,
    progress: Callable[[dict], None] | None = None,
    note: Callable[[str], None] | None = None,
) -> list[dict[str, Any]]:
    """Run every job not yet finished; return all rows of the run. ``note`` receives one line per
    thing set aside on resume (corrupt lines, rows whose settings changed)."""
    note = note or (lambda text: sys.stderr.write(f"gbc: warning: {text}\n"))
    out = check_folder(rundir, ("results.jsonl", "results.csv", "manifest.json", "summary.md", "report.html"))
    out.mkdir(parents=True, exist_ok=True)
    results = out / "results.jsonl"
    if results.exists() and results.stat().st_size and not resume:
        raise GBCError(f"{results}: a run is already there; use --resume to continue it or another -o")
    all_jobs = make_jobs(ab)
    rows, aside = repair_results(results)
    if aside is not None:
        note(f"{results}: lines that are not result rows were moved to {aside}; their jobs run again")
    rows, stale, changes = split_for_resume(rows, all_jobs)
    if stale:
        kept = out / "results.stale.jsonl"
        with open(kept, "a", encoding="utf-8") as fh:
            fh.write("".join(json.dumps(r, default=str) + "\n" for r in stale))
        atomic_write_text(results, "".join(json.dumps(r, default=str) + "\n" for r in rows))
        for line in changes:
            note(f"resume: {line}: set aside in {kept}, not counted; changed jobs run again")
    done = {r["job"] for r in rows}
    jobs = [j for j in all_jobs if j["id"] not in done]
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
