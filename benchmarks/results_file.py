"""The benchmarks' output: each prints its figures and, with --write, replaces its own section of RESULTS.md."""

from __future__ import annotations

import hashlib
import re
import time
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "RESULTS.md"


def digest(body: str) -> str:
    """A short fingerprint of a section's text, written with it to tell a later hand edit."""
    return hashlib.sha1(body.strip().encode()).hexdigest()[:12]


def section_problem(key: str, old: str) -> str:
    """Why section ``key``'s current text (between its markers) must not be replaced, or ''."""
    if ":begin -->" in old:  # another script's section written inside this one: replacing would delete it
        return f"section {key!r} holds another section; move it out of {key!r}'s markers first"
    found = re.search(rf"\n<!-- {re.escape(key)}:written (\w+) -->\s*$", old)
    if found and digest(old[: found.start()]) != found.group(1):
        return f"section {key!r} was edited by hand since it was written; move that text out of its markers first"
    return ""


def write_section(path: Path, key: str, body: str) -> None:
    """Replace (or append) the section between <!-- key:begin --> and <!-- key:end --> markers,
    with its fingerprint, and refuse when the text there is not what the last write left."""
    begin, end = f"<!-- {key}:begin -->", f"<!-- {key}:end -->"
    text = (
        path.read_text()
        if path.exists()
        else "# Benchmark results\n\nFigures written by the scripts in `benchmarks/`.\n"
    )
    block = f"{begin}\n{body.rstrip()}\n<!-- {key}:written {digest(body)} -->\n{end}"
    if begin in text and end in text:
        old = text[text.index(begin) + len(begin) : text.index(end)]
        if problem := section_problem(key, old):
            raise SystemExit(f"{path}: {problem}")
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
