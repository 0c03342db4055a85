"""A process pool for training jobs: ``run(fn, jobs)`` over spawned workers with one torch and BLAS
thread each, or in this process for one worker."""

from __future__ import annotations

import os
from contextlib import contextmanager


@contextmanager
def worker_pool(workers: int):
    """A ``run(fn, jobs) -> results`` (in job order) over ``workers`` spawned processes (one torch
    and BLAS thread each), or in this process when ``workers`` ≤ 1."""
    if workers <= 1:
        yield run_here
        return
    import multiprocessing as mp

    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    with mp.get_context("spawn").Pool(workers, initializer=_one_thread) as pool:
        yield lambda fn, jobs: pool.map(fn, jobs, chunksize=1) if len(jobs) > 1 else run_here(fn, jobs)


def run_here(fn, jobs: list) -> list:
    """``fn`` of every job in this process, in order (the one-worker ``run``)."""
    return [fn(j) for j in jobs]


def _one_thread() -> None:
    import torch

    torch.set_num_threads(1)


def call_task(task: tuple):
    """``fn(job)`` of a (fn, job) task: lets one map run different kinds of job."""
    fn, job = task
    return fn(job)
