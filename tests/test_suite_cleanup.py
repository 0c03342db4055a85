"""The suite cleans up after itself: the per-process cache folder conftest makes is gone when the
process ends (a leaked folder per worker per run once filled a CI machine's disk)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

CONFTEST = Path(__file__).with_name("conftest.py")


def test_the_session_cache_folder_is_removed_when_the_process_ends():
    code = f"import runpy; ns = runpy.run_path({str(CONFTEST)!r}); print(ns['_SESSION_CACHE'])"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    folder = Path(done.stdout.strip().splitlines()[-1])
    assert folder.name.startswith("gbc-test-cache-")
    assert not folder.exists()
