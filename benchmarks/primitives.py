"""Benchmark of the superquadric fitter (issue 4): class accuracy, accuracy of the fitted surface and
fit time on a synthetic suite with known ground truth, and the fits of real segmented parts.

    .venv/bin/python benchmarks/primitives.py            # prints markdown tables
    .venv/bin/python benchmarks/primitives.py --write    # also updates benchmarks/RESULTS.md

Synthetic suite: for each of the 7 classes and each condition (noise 0 %, 1 %, 3 % of the part's
size; full view or 70 % partial view), `--per-cell` random parts with 500–5,000 points. The surface
error is the symmetric model-to-ground-truth distance / the ground truth's bounding-box diagonal.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from collections import Counter  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from gbc_framework.config import build_config  # noqa: E402
from gbc_framework.manager import PluginManager  # noqa: E402
from gbc_framework.meshio import load_object  # noqa: E402
from gbc_framework.pipeline import Pipeline  # noqa: E402
from gbc_framework.records import PRIMITIVE_KINDS  # noqa: E402
from gbc_plugins.primitives.sq_fit import FitOptions, fit_superquadric, model_chamfer  # noqa: E402
from gbc_plugins.primitives.sq_synthetic import random_model, synthetic_points  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from results_file import publish  # noqa: E402

HERE = Path(__file__).resolve().parent
SHARED_OBJECTS = HERE.parent.parent / "shared" / "data" / "objects"
CONDITIONS = [(noise, visible) for visible in (1.0, 0.7) for noise in (0.0, 0.01, 0.03)]
SHORT = {
    "box": "box",
    "cylinder": "cyl",
    "sphere": "sph",
    "bent_box": "b-box",
    "bent_cylinder": "b-cyl",
    "tapered_box": "t-box",
    "tapered_cylinder": "t-cyl",
    "unknown": "?",
}


def synthetic(per_cell: int, seed: int) -> list[str]:
    rng = np.random.default_rng(seed)
    options = FitOptions()
    rows: list[dict] = []
    for noise, visible in CONDITIONS:
        for kind in PRIMITIVE_KINDS:
            for _ in range(per_cell):
                p = random_model(kind, rng)
                n = int(rng.integers(500, 5001))
                pts = synthetic_points(p, n, rng, noise=noise, visible=visible)
                fit = fit_superquadric(pts, options, rng)
                rows.append(
                    dict(
                        kind=kind,
                        got=fit.kind,
                        noise=noise,
                        visible=visible,
                        n=n,
                        seconds=fit.seconds,
                        error=model_chamfer(fit.params, p),
                    )
                )
    out = [
        f"{len(rows)} parts ({per_cell} per class and condition, 500–5,000 points each).",
        "",
        "| view | noise | parts | class accuracy | median surface error / diagonal | p90 surface error | median fit "
        "ms |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for noise, visible in CONDITIONS:
        cell = [r for r in rows if r["noise"] == noise and r["visible"] == visible]
        acc = np.mean([r["kind"] == r["got"] for r in cell])
        err = [r["error"] for r in cell]
        out.append(
            f"| {'full' if visible == 1 else '70 % partial'} | {noise:.0%} | {len(cell)} | {acc:.1%} | "
            f"{np.median(err):.2%} | "
            f"{np.percentile(err, 90):.2%} | {np.median([r['seconds'] for r in cell]) * 1e3:.0f} |"
        )
    for label, sel in (
        ("full views, ≤ 1 % noise", lambda r: r["visible"] == 1 and r["noise"] <= 0.01),
        ("partial views, ≤ 1 % noise", lambda r: r["visible"] < 1 and r["noise"] <= 0.01),
        ("all", lambda r: True),
    ):
        cell = [r for r in rows if sel(r)]
        out.append(
            f"| **{label}** | | {len(cell)} | **{np.mean([r['kind'] == r['got'] for r in cell]):.1%}** | "
            f"{np.median([r['error'] for r in cell]):.2%} | {np.percentile([r['error'] for r in cell], 90):.2%} | "
            f"{np.median([r['seconds'] for r in cell]) * 1e3:.0f} |"
        )
    conf = Counter((r["kind"], r["got"]) for r in rows)
    cols = list(PRIMITIVE_KINDS) + ["unknown"]
    out += [
        "",
        "Confusion matrix, all conditions (rows: true class, columns: fitted class):",
        "",
        "| true \\ fitted | " + " | ".join(SHORT[c] for c in cols) + " |",
        "|---|" + "---:|" * len(cols),
    ]
    for k in PRIMITIVE_KINDS:
        out.append(f"| {k} | " + " | ".join(str(conf.get((k, c), 0)) for c in cols) + " |")
    return out


def timing(count: int, seed: int) -> list[str]:
    rng = np.random.default_rng(seed)
    options = FitOptions()
    per_kind: dict[str, list[float]] = {}
    for i in range(count):
        kind = PRIMITIVE_KINDS[i % 7]
        p = random_model(kind, rng)
        pts = synthetic_points(p, 2000, rng, noise=0.01 if i % 2 else 0.0)
        per_kind.setdefault(kind, []).append(fit_superquadric(pts, options, rng).seconds * 1e3)
    alls = [t for v in per_kind.values() for t in v]
    out = [
        f"Fit time per 2,000-point part ({count} parts, half with 1 % noise), one BLAS thread:",
        "",
        "| class | median ms | p90 ms |",
        "|---|---:|---:|",
    ]
    for k, v in per_kind.items():
        out.append(f"| {k} | {np.median(v):.0f} | {np.percentile(v, 90):.0f} |")
    out.append(f"| **all** | **{np.median(alls):.0f}** | **{np.percentile(alls, 90):.0f}** |")
    return out


def real_parts() -> list[str]:
    """Fit the parts of the shared real objects as the default pipeline segments them."""
    labels_path = SHARED_OBJECTS / "labels.json"
    if not labels_path.exists():
        return ["(`../shared/data/objects` not available: real parts not measured)"]
    labels = json.loads(labels_path.read_text())
    pm = PluginManager(autoload=False)
    config = build_config({"stages": {"closure": {"plugin": "prop1", "params": {"max_seconds": 0.5}}}}, pm)
    pipeline = Pipeline(config, pm)
    seg_plugin = config.stages["segmenter"].plugin.name
    out = [
        f"Segmenter: `{seg_plugin}` (the default pipeline's). A part is named after the labelled part most of whose "
        "labelled faces it holds.",
        "",
        "| object | part | faces | named part | class | ε1, ε2 | surface distance / diagonal | fit ms |",
        "|---|---:|---:|---|---|---|---:|---:|",
    ]
    for entry in labels:
        obj = load_object(SHARED_OBJECTS / entry["file"], bodies="all")
        result = pipeline.run(obj)
        face_label = result.segmentation.face_labels
        names: dict[int, str] = {}
        for lp in entry["parts"]:
            ids = [i for i in lp.get("face_ids", []) if i < len(face_label)]
            if ids:
                lab, n = Counter(face_label[ids].tolist()).most_common(1)[0]
                if n * 2 > len(ids):
                    names[lab] = names.get(lab, "") + ("+" if lab in names else "") + lp["part"]
        for part, prim in zip(result.parts, result.primitives):
            out.append(
                f"| {entry['name']} | {part.label} | {len(part.face_ids)} | {names.get(part.label, '')} | "
                f"{prim.kind} | "
                f"{prim.epsilon[0]:.2f}, {prim.epsilon[1]:.2f} | {prim.chamfer_rel:.2%} | "
                f"{prim.fit_seconds * 1e3:.0f} |"
            )
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="update the primitives section of benchmarks/RESULTS.md")
    ap.add_argument("--per-cell", type=int, default=6, help="parts per class and condition (default 6: 252 parts)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    started = time.perf_counter()
    text = ["Command: `.venv/bin/python benchmarks/primitives.py --write`.", "", "### Synthetic suite", ""]
    text += synthetic(args.per_cell, args.seed) + [""]
    text += ["### Fit time", ""] + timing(70, args.seed + 1) + [""]
    text += ["### Real parts (`../shared/data/objects`)", ""] + real_parts() + [""]
    text += [f"Total benchmark time: {time.perf_counter() - started:.0f} s.", ""]
    publish("primitives", "\n".join(text), args.write, "## Primitives (`superquadric`)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
