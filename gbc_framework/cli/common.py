"""What every ``gbc`` subcommand shares: one-line argument errors, the common flags, warnings."""

from __future__ import annotations

import argparse
import sys
from typing import Sequence


class OneLineErrorParser(argparse.ArgumentParser):
    """argparse with one-line errors."""

    def error(self, message: str) -> None:  # type: ignore[override]
        sys.stderr.write(f"gbc: error: {message} (see '{self.prog} --help')\n")
        raise SystemExit(2)


def add_common_flags(p: argparse.ArgumentParser, top: bool) -> None:
    """``--debug``, ``--strict-plugins`` and ``-v``, accepted before or after the subcommand."""
    default = False if top else argparse.SUPPRESS
    p.add_argument("--debug", action="store_true", default=default, help="show tracebacks of errors")
    p.add_argument(
        "--strict-plugins",
        action="store_true",
        default=default,
        help="a third-party plugin that fails to load is an error",
    )
    p.add_argument(
        "-v", "--verbose", action="store_true", default=default, help="print progress of each stage on stderr"
    )


def warn(lines: Sequence[str]) -> None:
    """Print warnings as every command does: ``gbc: warning: ...`` on stderr."""
    for line in lines:
        sys.stderr.write(f"gbc: warning: {line}\n")
