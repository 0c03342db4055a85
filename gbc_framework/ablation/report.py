"""Summary of an ablation run: a markdown table grouped by variant and two plots (PNG)."""
from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..destinations import atomic_write, atomic_write_text


def _rate(rows: list[dict], key: str) -> str:
    vals = [r.get(key) for r in rows if r.get(key) is not None]
    if not vals:
        return "—"
    hits = sum(bool(v) for v in vals)
    return f"{hits / len(vals):.0%} ({hits}/{len(vals)})"


def _median(rows: list[dict], key: str) -> str:
    vals = [r[key] for r in rows if isinstance(r.get(key), (int, float))]
    return f"{np.median(vals):.3g}" if vals else "—"


def summary_markdown(rows: list[dict[str, Any]]) -> str:
    variants = sorted({r["variant"] for r in rows})
    head = "| variant | jobs | ran | success | force closure | AO | CO most people | CO at least one | seg. Rand error | median s | p90 s | errors |"
    lines = [head, "|---|---:|---:|---|---|---|---|---|---:|---:|---:|---|"]
    for v in variants:
        rs = [r for r in rows if r["variant"] == v]
        ok = [r for r in rs if r.get("ok")]
        secs = [r["seconds"] for r in rs if "seconds" in r]
        errors = {}
        for r in rs:
            if not r.get("ok"):
                errors[r.get("error_class")] = errors.get(r.get("error_class"), 0) + 1
        lines.append(
            f"| {v} | {len(rs)} | {_rate(rs, 'ok')} | {_rate(ok, 'success')} | {_rate(ok, 'force_closure')} | {_rate(ok, 'selection_ao')} | "
            f"{_rate(ok, 'selection_mp')} | {_rate(ok, 'selection_alo')} | {_median(ok, 'seg_RI')} | "
            f"{np.median(secs) if secs else float('nan'):.2f} | {np.percentile(secs, 90) if secs else float('nan'):.2f} | "
            f"{', '.join(f'{k}: {n}' for k, n in errors.items()) or '—'} |"
        )
    return "\n".join(lines) + "\n"


def plots(rows: list[dict[str, Any]], rundir: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = []
    variants = sorted({r["variant"] for r in rows})
    fig, ax = plt.subplots(figsize=(6, 4))
    for v in variants:
        pts = [(r["vertices"], r["seconds"]) for r in rows if r["variant"] == v and r.get("ok") and r.get("vertices")]
        if pts:
            x, y = zip(*pts)
            ax.scatter(x, y, label=v, s=14)
    ax.set_xscale("log")
    ax.set_xlabel("vertices")
    ax.set_ylabel("seconds per object")
    ax.set_title("time vs object size")
    if variants:
        ax.legend(fontsize=7)
    fig.tight_layout()
    out.append(atomic_write(rundir / "time_vs_vertices.png", lambda tmp: fig.savefig(tmp, dpi=110)))
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6, 4))
    rates = [np.mean([bool(r.get("ok") and r.get("success")) for r in rows if r["variant"] == v]) for v in variants]
    ax.bar(range(len(variants)), rates, color="#4477aa")
    ax.set_xticks(range(len(variants)), variants, rotation=30, ha="right", fontsize=7)
    ax.set_ylim(0, 1)
    ax.set_ylabel("success rate")
    ax.set_title("success by variant")
    fig.tight_layout()
    out.append(atomic_write(rundir / "success_by_variant.png", lambda tmp: fig.savefig(tmp, dpi=110)))
    plt.close(fig)
    return out


def write_report(rows: list[dict[str, Any]], rundir: str | Path, pictures: bool = False) -> Path:
    d = Path(rundir)
    text = "# Ablation summary\n\n" + summary_markdown(rows) + "\nPlots: `time_vs_vertices.png`, `success_by_variant.png`.\n"
    atomic_write_text(d / "summary.md", text)
    plots(rows, d)
    from .html_report import write_html_report

    write_html_report(rows, d, pictures=pictures)
    return d / "summary.md"
