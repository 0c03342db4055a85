"""Local worker processes for ablation jobs that survive their workers: a worker that dies (an
out-of-memory kill, a segfault in a C extension, a plugin's ``os._exit``) or hangs past the job's
time limit becomes a failed row for that job alone, and a fresh worker takes its place.

Each worker holds one job at a time, so a death is always charged to the right job. Workers end
when the parent dies (``PR_SET_PDEATHSIG`` on Linux, and a watchdog thread everywhere).
"""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import signal
import sys
import threading
import time
from multiprocessing.connection import Connection, wait
from typing import Any, Callable, Iterable, Iterator

from .jobs import start_row

KILL_GRACE_S = 10.0
"""Seconds past a job's own time limit (enforced inside the worker) before the worker is killed."""
PR_SET_PDEATHSIG = 1


def end_with_parent(parent_pid: int) -> None:
    """Make this process die when ``parent_pid`` does: the kernel's parent-death signal on Linux,
    and a thread that polls the parent as a fallback (other systems, a re-parented process)."""
    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent_pid:  # the parent died before the signal was armed
        os._exit(1)

    def watch() -> None:
        while True:
            time.sleep(1.0)
            if os.getppid() != parent_pid:
                os._exit(1)

    threading.Thread(target=watch, name="gbc-parent-watchdog", daemon=True).start()


def _worker_main(conn: Connection, parent_pid: int, run: Callable[[dict], dict]) -> None:
    end_with_parent(parent_pid)
    while True:
        try:
            job = conn.recv()
        except EOFError:
            return
        if job is None:
            return
        conn.send(run(job))


class _Worker:
    def __init__(self, context, run: Callable[[dict], dict]):
        self.conn, child = context.Pipe()
        # not daemonic: a job may start processes of its own; the worker ends with the parent anyway
        self.process = context.Process(
            target=_worker_main, args=(child, os.getpid(), run), daemon=False, name="gbc-ablation-worker"
        )
        self.process.start()
        child.close()
        self.job: dict | None = None
        self.deadline = float("inf")

    def give(self, job: dict) -> None:
        self.job = job
        limit = float(job.get("timeout") or 0)
        self.deadline = time.monotonic() + limit + KILL_GRACE_S if limit > 0 else float("inf")
        self.conn.send(job)

    def stop(self) -> None:
        try:
            self.conn.send(None)
        except (OSError, BrokenPipeError):
            pass
        self.process.join(timeout=5)
        if self.process.is_alive():
            self.process.kill()
            self.process.join()

    def kill(self) -> None:
        self.process.kill()
        self.process.join()


def failed_row(job: dict, error_class: str, error: str, seconds: float) -> dict[str, Any]:
    """The row of a job whose worker died or was killed (the same keys run_job starts a row with)."""
    row = start_row(job, None)
    row.update(error_class=error_class, error=error, seconds=seconds)
    return row


def _exit_text(code: int | None) -> str:
    if code is not None and code < 0:
        try:
            return f"killed by signal {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit code {code}"


def run_in_workers(jobs: Iterable[dict], workers: int, run: Callable[[dict], dict]) -> Iterator[dict]:
    """Yield one row per job as they finish, on ``workers`` processes (never more than there are jobs)."""
    queue = list(jobs)
    queue.reverse()
    context = multiprocessing.get_context()
    pool = [_Worker(context, run) for _ in range(max(1, min(workers, len(queue))))] if queue else []
    started: dict[int, float] = {}
    try:
        for w in pool:
            if queue:
                started[id(w)] = time.perf_counter()
                w.give(queue.pop())
        while any(w.job is not None for w in pool):
            busy = [w for w in pool if w.job is not None]
            timeout = max(0.0, min(w.deadline for w in busy) - time.monotonic())
            ready = wait([w.conn for w in busy] + [w.process.sentinel for w in busy], timeout=min(timeout, 5.0))
            for i, w in enumerate(pool):
                if w.job is None:
                    continue
                seconds = time.perf_counter() - started[id(w)]
                row = None
                if w.conn in ready:
                    try:
                        row = w.conn.recv()
                    except (EOFError, OSError):
                        row = None
                if row is None and (w.process.sentinel in ready or w.conn in ready):
                    w.process.join(timeout=5)
                    row = failed_row(
                        w.job,
                        "WorkerDied",
                        f"worker died ({_exit_text(w.process.exitcode)}) while running the job",
                        seconds,
                    )
                    w = pool[i] = _Worker(context, run)
                elif row is None and time.monotonic() > w.deadline:
                    w.kill()
                    row = failed_row(
                        w.job,
                        "JobTimeout",
                        f"job exceeded the time limit of {w.job['timeout']:g} s and did not stop; "
                        "its worker was killed",
                        seconds,
                    )
                    w = pool[i] = _Worker(context, run)
                if row is None:
                    continue
                w.job, w.deadline = None, float("inf")
                yield row
                if queue:
                    started[id(w)] = time.perf_counter()
                    w.give(queue.pop())
    finally:
        for w in pool:
            if w.job is None:
                w.stop()
            else:
                w.kill()
