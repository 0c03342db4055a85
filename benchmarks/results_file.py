"""The benchmarks' output: each prints its figures and, with --write, replaces its own section of RESULTS.md."""

from __future__ import annotations

import time
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "RESULTS.md"


def write_section(path: Path, key: str, body: str) -> None:
    """Replace (or append) the section between <!-- key:begin --> and <!-- key:end --> markers."""
    begin, end = f"<!-- {key}:begin -->", f"<!-- {key}:end -->"
    text = (
        path.read_text()
        if path.exists()
        else "# Benchmark results\n\nFigures written by the scripts in `benchmarks/`.\n"
    )
    block = f"{begin}\n{body.rstrip()}\n{end}"
    if begin in text and end in text:
        old = text[text.index(begin) + len(begin) : text.index(end)]
        if ":begin -->" in old:  # another script's section written inside this one: replacing would delete it
            raise SystemExit(f"{path}: section {key!r} holds another section; move it out of {key!r}'s markers first")
        text = text[: text.index(begin)] + block + text[text.index(end) + len(end) :]
    else:
        text = text.rstrip() + "\n\n" + block + "\n"
    path.write_text(text)


def publish(key: str, body: str, write: bool, heading: str = "") -> None:
    """Print ``body``; with ``write``, make it (under ``heading``) the section ``key`` of RESULTS.md."""
    print(body)
    if write:
        write_section(RESULTS, key, f"{heading}\n\n{body}" if heading else body)


def publish_timed(key: str, heading: str, head: list[str], lines: list[str], started: float, write: bool) -> None:
    """:func:`publish` of ``head`` and ``lines``, with the benchmark's total time (since ``started``) after them."""
    tail = ["", f"Total benchmark time: {time.perf_counter() - started:.0f} s.", ""]
    publish(key, "\n".join(head + lines + tail), write, heading)
