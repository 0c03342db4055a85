"""An ablation run's ``report.html``: the summary table, the plots, and (with pictures) a thumbnail per
object and variant linking to that job's self-contained 3-D viewer. Everything is inlined or relative
to the run folder, so the folder can be copied and opened offline."""

from __future__ import annotations

import base64
import html
import re
from pathlib import Path
from typing import Any

from ..destinations import atomic_write_text
from ..render import render_thumbnail
from ..scene import load_scene
from ..viewer import write_viewer
from .summary import summary_table


def _img(path: Path, alt: str, width: int | None = None) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    w = f' width="{width}"' if width else ""
    return f'<img alt="{html.escape(alt)}"{w} src="data:image/png;base64,{data}">'


def safe_name(job: str) -> str:
    """A file name for a job id (variant|object|seed)."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", job)


def write_html_report(rows: list[dict[str, Any]], rundir: str | Path, pictures: bool = True) -> Path:
    """Write ``rundir/report.html`` (and, with ``pictures``, ``thumbs/*.png`` and ``viewers/*.html``)."""
    d = Path(rundir)
    parts = [
        f"<h1>Ablation report</h1><p>{len(rows)} jobs, run folder <code>{html.escape(str(d))}</code>.</p>",
        "<h2>Summary</h2>",
        summary_table(rows).html(),
        "<h2>Plots</h2>",
    ]
    for name in ("time_vs_vertices.png", "success_by_variant.png"):
        if (d / name).is_file():
            parts.append(_img(d / name, name, 480))
    variants = sorted({r["variant"] for r in rows})
    objects = sorted({r["object"] for r in rows})
    cell: dict[tuple[str, str], list[str]] = {}
    notes = []
    for r in rows:
        key = (r["object"], r["variant"])
        label = "ok" if r.get("success") else ("no grasp" if r.get("ok") else f"error: {r.get('error_class')}")
        entry = html.escape(f"seed {r.get('seed')}: {label}")
        result = r.get("result")
        if pictures and result and Path(result).is_file():
            name = safe_name(r["job"])
            try:
                scene = load_scene(result)
                thumb = render_thumbnail(scene, d / "thumbs" / f"{name}.png")
                write_viewer(scene, d / "viewers" / f"{name}.html")
                entry = f'<a href="viewers/{name}.html">{_img(thumb, r["job"], 200)}</a><br>{entry}'
            except Exception as exc:  # one unreadable result must not lose the report
                notes.append(f"{r['job']}: no picture ({type(exc).__name__}: {exc})")
        elif result:
            link = str(Path(result).relative_to(d)) if Path(result).is_relative_to(d) else result
            entry = f'<a href="{html.escape(link)}">{entry}</a>'
        cell.setdefault(key, []).append(entry)
    grid = [
        "<table class='grid'><thead><tr><th>object</th>"
        + "".join(f"<th>{html.escape(v)}</th>" for v in variants)
        + "</tr></thead><tbody>"
    ]
    for o in objects:
        grid.append(
            f"<tr><th>{html.escape(o)}</th>"
            + "".join(f"<td>{'<hr>'.join(cell.get((o, v), ['—']))}</td>" for v in variants)
            + "</tr>"
        )
    grid.append("</tbody></table>")
    parts += ["<h2>Objects × variants</h2>", "".join(grid)]
    if notes:
        parts.append("<h2>Notes</h2><ul>" + "".join(f"<li>{html.escape(n)}</li>" for n in notes) + "</ul>")
    page = (
        "<!doctype html><html lang='en'><head><meta charset='utf-8'><title>Ablation report</title>"
        "<meta http-equiv='Content-Security-Policy' content=\"default-src 'none'; style-src 'unsafe-inline'; img-src "
        'data:">'
        "<style>body{font:14px sans-serif;margin:20px} table{border-collapse:collapse;margin:8px 0} td,th{border:1px "
        "solid #ccc;"
        "padding:4px 8px;vertical-align:top;text-align:left} .grid td{text-align:center}</style></head><body>"
        + "".join(parts)
        + "</body></html>\n"
    )
    return atomic_write_text(d / "report.html", page)
