"""Where results go: only regular files or new paths, each written atomically with the user's umask.

A FIFO, a device or a directory in the place of an output file is refused before any work starts
(``/dev/null`` is never replaced). A file is written to a temporary name in its folder and renamed,
so a reader never sees half a file and a failed write leaves the old one.
"""

from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path
from typing import Callable, Iterable

from .errors import PathError


class OutputError(PathError):
    """An output path GBC will not write to (not a regular file, not a folder, not writable)."""


def _kind(mode: int) -> str:
    for test, name in (
        (stat.S_ISFIFO, "a FIFO"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISSOCK, "a socket"),
        (stat.S_ISDIR, "a folder"),
    ):
        if test(mode):
            return name
    return "not a regular file"


def check_file(path: str | Path) -> Path:
    """``path`` as an output file: absent or a regular file, in a folder that is (or can be) a folder."""
    p = Path(path)
    try:
        mode = os.stat(p).st_mode
    except FileNotFoundError:
        mode = None
    except OSError as exc:
        raise OutputError(p, f"cannot be written: {exc.strerror or exc}") from None
    if mode is not None and not stat.S_ISREG(mode):
        raise OutputError(p, f"is {_kind(mode)}: outputs are written only to regular files or new paths")
    for parent in p.parents:
        if parent.exists():
            if not parent.is_dir():
                raise OutputError(p, f"{parent} is not a folder")
            break
    return p


def check_folder(path: str | Path, files: Iterable[str] = ()) -> Path:
    """``path`` as an output folder (absent or a folder) whose ``files`` are each absent or regular."""
    p = Path(path)
    if p.exists() or p.is_symlink():
        if not p.is_dir():
            raise OutputError(p, "exists and is not a folder")
    else:
        check_file(p)  # its parents must be folders
    for name in files:
        check_file(p / name)
    return p


def file_mode() -> int:
    """The permissions a new file gets under the current umask (what ``open`` would give)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return 0o666 & ~mask


def atomic_write(path: str | Path, write: Callable[[Path], None]) -> Path:
    """Call ``write(temporary_path)``, then give the file the umask's mode and rename it to ``path``."""
    p = check_file(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(dir=p.parent, prefix=f".{p.name}.", suffix=".tmp" + p.suffix)
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        write(tmp)
        os.chmod(tmp, file_mode())
        os.replace(tmp, p)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return p


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    return atomic_write(path, lambda tmp: tmp.write_bytes(data))


def atomic_write_text(path: str | Path, text: str) -> Path:
    return atomic_write(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))
