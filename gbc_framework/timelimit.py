"""A wall-clock limit on a block of code (SIGALRM): the guard of ``gbc grasp --max-seconds`` and of
an ablation job's timeout. The exception is a BaseException, so no stage's error handling turns it
into a stage failure: it ends the whole run of that object."""

from __future__ import annotations

import signal
from contextlib import contextmanager
from typing import Iterator


class TimeLimitExceeded(BaseException):
    """The block ran past its wall-clock limit."""


@contextmanager
def time_limit(
    seconds: float | None, error: type[BaseException] = TimeLimitExceeded, what: str = "run"
) -> Iterator[None]:
    """Raise ``error`` in this (main) thread after ``seconds``; no limit when ``seconds`` is None or
    not positive, off the main thread, or where SIGALRM does not exist."""
    if not seconds or seconds <= 0 or not hasattr(signal, "setitimer"):
        yield
        return

    def _raise(signum, frame):
        raise error(f"{what} exceeded the time limit of {seconds:g} s")

    try:
        old = signal.signal(signal.SIGALRM, _raise)
    except ValueError:  # not in the main thread (e.g. a threaded Dask worker): the caller must enforce it
        yield
        return
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
