"""An ablation run's report files: ``summary.md`` (the summary table), two plots (PNG) and ``report.html``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..destinations import atomic_write, atomic_write_text
from .html_report import write_html_report
from .summary import summary_markdown


def plots(rows: list[dict[str, Any]], rundir: Path) -> list[Path]:
    """Time against object size, and success rate by variant."""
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
    """Write summary.md, the plots and report.html into the run folder; returns summary.md's path."""
    d = Path(rundir)
    text = (
        "# Ablation summary\n\n"
        + summary_markdown(rows)
        + "\nPlots: `time_vs_vertices.png`, `success_by_variant.png`.\n"
    )
    atomic_write_text(d / "summary.md", text)
    plots(rows, d)
    write_html_report(rows, d, pictures=pictures)
    return d / "summary.md"
