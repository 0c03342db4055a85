"""Benchmark of the segmenters (issue 3) on the Princeton segmentation benchmark subset, their
speed on subdivided meshes, and the parts they find on the real labelled objects.

    .venv/bin/python benchmarks/segmentation.py --data ../shared/data/psb            # tables
    .venv/bin/python benchmarks/segmentation.py --data ../shared/data/psb --write    # + RESULTS.md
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
import trimesh  # noqa: E402

from gbc_framework.config import build_config, read_yaml  # noqa: E402
from gbc_framework.evaluation import MeshGeometry, score_against_humans  # noqa: E402
from gbc_framework.manager import PluginManager  # noqa: E402
from gbc_framework.meshio import load_object, object_from_mesh  # noqa: E402
from gbc_framework.output import read_seg  # noqa: E402
from gbc_framework.stages import RunContext  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from results_file import publish  # noqa: E402

HERE = Path(__file__).resolve().parent
SEGMENTERS = ("curvature", "curvature-no-fit-check", "spectral", "components", "whole")
NO_FIT_CHECK_PIPELINE = HERE.parent / "examples" / "pipelines" / "no-fit-check.yaml"
VARIANTS = {"curvature-no-fit-check": read_yaml(NO_FIT_CHECK_PIPELINE)["stages"]["segmenter"]}
"""Segmenter variants measured besides the registered plugins with their defaults (the ablation
the README shows, read from its pipeline file)."""


def segmenters(pm: PluginManager) -> dict[str, object]:
    out = {}
    for name in SEGMENTERS:
        choice = build_config({"stages": {"segmenter": VARIANTS.get(name, {"plugin": name})}}, pm).stages["segmenter"]
        out[name] = choice.plugin.spec.factory(choice.params)
    return out


def psb(data: Path, pm: PluginManager) -> list[str]:
    ref = json.loads((data / "reference_scores.json").read_text())
    segs = segmenters(pm)
    rows = [
        "| mesh | category | faces | humans: parts (median) | "
        + " | ".join(f"{s}: RI / parts / s" for s in SEGMENTERS)
        + " |",
        "|---|---|---:|---:|" + "---|" * len(SEGMENTERS),
    ]
    scores: dict[str, list[dict]] = {s: [] for s in SEGMENTERS}
    cats: dict[str, dict[str, list[float]]] = {s: {} for s in SEGMENTERS}
    for mid in sorted(ref, key=int):
        obj = load_object(data / "off" / f"{mid}.off", bodies="all")
        geom = MeshGeometry.of(obj.mesh)
        humans = [read_seg(p) for p in sorted((data / "seg" / mid).glob("*.seg"))]
        cells = []
        for name, seg in segs.items():
            t = time.perf_counter()
            labels = seg.segment(obj, RunContext(0, np.random.default_rng(0), "segmenter")).face_labels
            dt = time.perf_counter() - t
            s = score_against_humans(labels, humans, geom)
            s.update(parts=len(np.unique(labels)), seconds=dt)
            scores[name].append(s)
            cats[name].setdefault(ref[mid]["category"], []).append(s["RI"])
            cells.append(f"{s['RI']:.3f} / {s['parts']} / {dt:.2f}")
        nh = int(np.median([len(np.unique(h)) for h in humans]))
        rows.append(f"| {mid} | {ref[mid]['category']} | {obj.face_count:,} | {nh} | " + " | ".join(cells) + " |")
    human_ri = np.mean([r["human_leave_one_out"]["RI"] for r in ref.values()])
    summary = [
        "| method | mean Rand error | " + " | ".join(sorted(cats["curvature"])) + " | CD | GCE | LCE | HD | median s |",
        "|---|---:|" + "---:|" * len(cats["curvature"]) + "---:|---:|---:|---:|---:|",
    ]
    for name in SEGMENTERS:
        rs = scores[name]

        def mean(key, rs=rs):
            vals = [r[key] for r in rs if r[key] is not None]
            return f"{np.mean(vals):.3f}" if vals else "—"

        summary.append(
            f"| `{name}` | **{np.mean([r['RI'] for r in rs]):.3f}** | "
            + " | ".join(f"{np.mean(v):.3f}" for _, v in sorted(cats[name].items()))
            + f" | {mean('CD')} | {mean('GCE')} | {mean('LCE')} | {mean('HD')} | "
            f"{np.median([r['seconds'] for r in rs]):.2f} |"
        )
    summary.append(
        f"| humans (leave-one-out) | {human_ri:.3f} | "
        + " | ".join(
            f"{np.mean([r['human_leave_one_out']['RI'] for r in ref.values() if r['category'] == c]):.3f}"
            for c in sorted(cats["curvature"])
        )
        + " | | | | | |"
    )
    return summary + ["", "Per mesh (Rand error against all human segmentations / parts found / seconds):", ""] + rows


def speed(pm: PluginManager) -> list[str]:
    seg = segmenters(pm)["curvature"]
    from gbc_framework.examples import make_example

    base = make_example("mug")
    rows = ["| faces | curvature segmenter s (median of 3) | µs per face |", "|---:|---:|---:|"]
    for target in (30_000, 60_000, 120_000, 240_000, 480_000):
        edge = np.sqrt(float(base.area) / target / 0.433)
        for _ in range(4):  # subdivision overshoots: correct the edge length until the count is close
            v, f = trimesh.remesh.subdivide_to_size(base.vertices, base.faces, max_edge=edge)
            if abs(len(f) / target - 1.0) < 0.35:
                break
            edge *= np.sqrt(len(f) / target)
        obj = object_from_mesh(trimesh.Trimesh(v, f), f"mug-{target}")
        times = []
        for _ in range(3):
            t = time.perf_counter()
            seg.segment(obj, RunContext(0, np.random.default_rng(0), "segmenter"))
            times.append(time.perf_counter() - t)
        rows.append(f"| {obj.face_count:,} | {np.median(times):.3f} | {np.median(times) / obj.face_count * 1e6:.1f} |")
    return rows


def real_objects(objects: Path, pm: PluginManager) -> list[str]:
    labels_path = objects / "labels.json"
    if not labels_path.exists():
        return ["(`../shared/data/objects` not available)"]
    seg = segmenters(pm)["curvature"]
    rows = ["| object | faces | parts | labelled parts: separated? | s |", "|---|---:|---:|---|---:|"]
    separated = total = 0
    for entry in json.loads(labels_path.read_text()):
        obj = load_object(objects / entry["file"], bodies="all")
        t = time.perf_counter()
        lab = seg.segment(obj, RunContext(0, np.random.default_rng(0), "segmenter")).face_labels
        dt = time.perf_counter() - t
        owner = {}
        for part in entry["parts"]:
            groups = part.get("groups") or [list(range(len(part["face_ids"])))]
            found = None
            for g in groups:
                ids = [part["face_ids"][i] for i in g]
                label, count = Counter(lab[ids].tolist()).most_common(1)[0]
                if 2 * count > len(ids):
                    found = label
            owner[part["part"]] = found
        shared = Counter(v for v in owner.values() if v is not None)
        verdict = {
            k: ("yes" if v is not None and shared[v] == 1 else ("split" if v is None else "merged"))
            for k, v in owner.items()
        }
        separated += sum(v == "yes" for v in verdict.values())
        total += len(verdict)
        rows.append(
            f"| {entry['name']} | {obj.face_count:,} | {len(np.unique(lab))} | "
            + ", ".join(f"{k}: {v}" for k, v in verdict.items())
            + f" | {dt:.2f} |"
        )
    rows.append(f"| **all** | | | **{separated}/{total} labelled parts are a segment of their own** | |")
    return [
        "A labelled part is separated when most of its labelled faces fall in one segment that holds no other "
        "labelled part ('split': no segment holds most of them; 'merged': it shares its segment).",
        "",
    ] + rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=HERE.parent.parent / "shared" / "data" / "psb")
    ap.add_argument("--objects", type=Path, default=HERE.parent.parent / "shared" / "data" / "objects")
    ap.add_argument("--write", action="store_true")
    args = ap.parse_args()
    pm = PluginManager(autoload=False)
    started = time.perf_counter()
    text = ["Command: `.venv/bin/python benchmarks/segmentation.py --data ../shared/data/psb --write`.", ""]
    if (args.data / "reference_scores.json").exists():
        text += ["### Princeton segmentation benchmark subset (18 meshes)", ""] + psb(args.data, pm) + [""]
    text += ["### Speed (subdivided generated mug)", ""] + speed(pm) + [""]
    text += ["### Real labelled objects", ""] + real_objects(args.objects, pm) + [""]
    text += [f"Total benchmark time: {time.perf_counter() - started:.0f} s.", ""]
    publish("segmentation", "\n".join(text), args.write, "## Segmentation (`curvature`, `spectral` and baselines)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
