"""The summary table of an ablation run, one row per variant, rendered to markdown or to HTML."""

from __future__ import annotations

import html
from dataclasses import dataclass
from typing import Any

import numpy as np

HEADER = (
    "variant",
    "jobs",
    "ran",
    "success",
    "force closure",
    "AO",
    "CO most people",
    "CO at least one",
    "seg. Rand error",
    "median s",
    "p90 s",
    "errors",
)
RIGHT_ALIGNED = frozenset({"jobs", "ran", "seg. Rand error", "median s", "p90 s"})


@dataclass(frozen=True)
class SummaryTable:
    """Header and text cells of the summary; the renderers only lay them out."""

    header: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]

    def markdown(self) -> str:
        rule = "|" + "|".join("---:" if h in RIGHT_ALIGNED else "---" for h in self.header) + "|"
        lines = ["| " + " | ".join(self.header) + " |", rule] + ["| " + " | ".join(r) + " |" for r in self.rows]
        return "\n".join(lines) + "\n"

    def html(self) -> str:
        th = "".join(f"<th>{html.escape(c)}</th>" for c in self.header)
        tb = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>" for r in self.rows)
        return f"<table><thead><tr>{th}</tr></thead><tbody>{tb}</tbody></table>"


def _rate(rows: list[dict], key: str) -> str:
    vals = [r.get(key) for r in rows if r.get(key) is not None]
    if not vals:
        return "—"
    hits = sum(bool(v) for v in vals)
    return f"{hits / len(vals):.0%} ({hits}/{len(vals)})"


def _median(rows: list[dict], key: str) -> str:
    vals = [r[key] for r in rows if isinstance(r.get(key), (int, float))]
    return f"{np.median(vals):.3g}" if vals else "—"


def summary_table(rows: list[dict[str, Any]]) -> SummaryTable:
    """Per variant: jobs, share that ran, success and closure rates, selection scores, times, error kinds."""
    out = []
    for v in sorted({r["variant"] for r in rows}):
        rs = [r for r in rows if r["variant"] == v]
        ok = [r for r in rs if r.get("ok")]
        secs = [r["seconds"] for r in rs if "seconds" in r]
        errors: dict[Any, int] = {}
        for r in rs:
            if not r.get("ok"):
                errors[r.get("error_class")] = errors.get(r.get("error_class"), 0) + 1
        out.append(
            (
                v,
                str(len(rs)),
                _rate(rs, "ok"),
                _rate(ok, "success"),
                _rate(ok, "force_closure"),
                _rate(ok, "selection_ao"),
                _rate(ok, "selection_mp"),
                _rate(ok, "selection_alo"),
                _median(ok, "seg_RI"),
                f"{np.median(secs) if secs else float('nan'):.2f}",
                f"{np.percentile(secs, 90) if secs else float('nan'):.2f}",
                ", ".join(f"{k}: {n}" for k, n in errors.items()) or "—",
            )
        )
    return SummaryTable(HEADER, tuple(out))


def summary_markdown(rows: list[dict[str, Any]]) -> str:
    """The summary as a markdown table (``summary.md``)."""
    return summary_table(rows).markdown()
