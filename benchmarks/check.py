"""Does the grasp hold? (issue 26): the full pipeline with a hand (rlg, ompl) and the ``mujoco`` check on
generated objects and the real objects of ../shared, each lifted with its labelled up axis.

    .venv/bin/python benchmarks/check.py [--hands dlr rutgers] [--grasps 3] [--shake 0.05] [--write]

Reports, per hand: how many hand grasps hold, on how many objects the first-ranked grasp holds, the
median check time (simulation alone, and the convex decomposition, cached after the first time), and
whether the placer's ε or clearance predicts holding (AUC: the chance that a grasp that holds has the
higher value). Failure reasons are counted.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import multiprocessing as mp  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from collections import Counter  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import yaml  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from hands import GENERATED, HAND_PARAMS, default_selector  # noqa: E402
from results_file import publish  # noqa: E402

HERE = Path(__file__).resolve().parent
SHARED = HERE.parent.parent / "shared" / "data"
AXES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}
REAL_SIX = (
    "ycb_025_mug",
    "psb_21_cup",
    "ycb_065-a_cups",
    "ycb_006_mustard_bottle",
    "bidex_pen",
    "ycb_005_tomato_soup_can",
)
"""The issue's six real objects: mugs, cups, bottles, markers (a pen) and boxes (a can: ../shared has no box)."""

_PIPELINES: dict = {}


def _pipeline(hand: str, grasps: int, up: tuple, shake: float, extra: tuple = ()):
    key = (hand, grasps, up, shake, extra)
    if key not in _PIPELINES:
        from gbc_framework.config import build_config
        from gbc_framework.manager import PluginManager
        from gbc_framework.pipeline import Pipeline

        pm = PluginManager(autoload=False)
        cfg = {
            "stages": {
                "closure": {"plugin": "prop1", "params": {"max_seconds": 0.5}},
                "hand": {"plugin": "rlg", "params": {"hand": hand, "grasps": grasps, **HAND_PARAMS.get(hand, {})}},
                "approach": {"plugin": "ompl"},
                "check": {"plugin": "mujoco", "params": {"up": list(up), "shake_acceleration": shake, **dict(extra)}},
            }
        }
        _PIPELINES.clear()
        _PIPELINES[key] = Pipeline(build_config(cfg, pm), pm)
    return _PIPELINES[key]


def run_one(job: tuple) -> dict:
    hand, name, path, up, grasps, shake, extra = job
    from gbc_framework.meshio import load_object

    row = {"object": name, "hand": hand, "grasps": []}
    try:
        started = time.perf_counter()
        result = _pipeline(hand, grasps, up, shake, extra).run(load_object(path))
        row["total_s"] = time.perf_counter() - started
    except Exception as exc:  # one object's failure must not lose the others
        row["error"] = f"{type(exc).__name__}: {exc}"
        return row
    row["hand_reason"] = result.hand.reason if result.hand is not None and not result.hand.success else ""
    if result.hand is None:
        row["hand_reason"] = result.closure.reason or "no hand grasp"
    for rank, plan in enumerate(result.hand_grasps, 1):
        c = plan.check
        if c is None:
            continue
        row["grasps"].append(
            {
                "rank": rank,
                "held": c.success,
                "slip": c.slip,
                "reason": c.reason,
                "epsilon": plan.hand.epsilon,
                "clearance": plan.hand.clearance,
                "check_s": c.stats.get("seconds", float("nan")) - c.stats.get("decompose_seconds", 0.0),
                "decompose_s": c.stats.get("decompose_seconds", 0.0) if c.stats.get("pieces_from") == "coacd" else 0.0,
                "pieces": c.stats.get("pieces", 0),
                "mass": c.stats.get("mass_kg", float("nan")),
                "forces": sum(c.finger_forces.values()),
            }
        )
    return row


def auc(scores_held: list[float], scores_failed: list[float]) -> float:
    """P(a grasp that holds scores higher than one that fails), ties counted half (Mann–Whitney)."""
    a, b = np.asarray(scores_held, float), np.asarray(scores_failed, float)
    a, b = a[np.isfinite(a)], b[np.isfinite(b)]
    if not len(a) or not len(b):
        return float("nan")
    greater = (a[:, None] > b[None, :]).sum() + 0.5 * (a[:, None] == b[None, :]).sum()
    return float(greater / (len(a) * len(b)))


def objects(shared: Path, tmp: Path) -> list[tuple[str, str, tuple]]:
    from gbc_framework.examples import EXAMPLES, make_example
    from gbc_plugins.selectors.catalogue import TEMPLATES
    from gbc_plugins.selectors.catalogue_objects import object_mesh

    out = []
    for name in GENERATED:
        path = tmp / f"{name}.ply"
        mesh = make_example(name) if name in EXAMPLES else object_mesh(TEMPLATES[name], np.random.default_rng(0))[0]
        mesh.export(path)
        out.append((f"{name} (generated)", str(path), AXES["z"]))
    for folder in ("objects", "objects2"):
        labels = shared / folder / "labels.json"
        if not labels.is_file():
            continue
        for entry in json.loads(labels.read_text()):
            if folder == "objects2" and entry["name"] not in REAL_SIX:
                continue
            up = AXES.get(str(entry.get("up_axis", "z")), AXES["z"])
            out.append((entry["name"], str(shared / folder / entry["file"]), up))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--shared", default=str(SHARED))
    ap.add_argument("--hands", nargs="+", default=["dlr", "rutgers"])
    ap.add_argument("--grasps", type=int, default=3, help="hand grasps per object, each checked")
    ap.add_argument("--shake", type=float, default=0.05, help="peak shake acceleration (m/s²)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--only", nargs="*", help="object names to run (default: all)")
    ap.add_argument("--param", nargs="*", default=[], metavar="KEY=VALUE", help="more mujoco params (YAML values)")
    ap.add_argument("--write", action="store_true")
    args = ap.parse_args(argv)
    scratch = tempfile.TemporaryDirectory(prefix="gbc-check-")  # removed when main returns
    tmp = Path(scratch.name)
    found = [o for o in objects(Path(args.shared), tmp) if not args.only or o[0] in args.only]
    extra = tuple((k, yaml.safe_load(v)) for k, _, v in (item.partition("=") for item in args.param))
    jobs = [(h, n, p, up, args.grasps, args.shake, extra) for h in args.hands for n, p, up in found]
    started = time.perf_counter()
    with mp.get_context("spawn").Pool(args.workers) as pool:
        rows = pool.map(run_one, jobs, chunksize=1)
    wall = time.perf_counter() - started
    summary = [
        "| hand | objects | with a hand grasp | checked grasps | grasps that hold | objects: first grasp holds | "
        "objects: any holds | median check s | median CoACD s (first time) | AUC ε | AUC clearance |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    reasons: Counter = Counter()
    for h in args.hands:
        hr = [r for r in rows if r["hand"] == h]
        with_grasp = [r for r in hr if r["grasps"]]
        g = [x for r in with_grasp for x in r["grasps"]]
        held = [x for x in g if x["held"]]
        failed = [x for x in g if not x["held"]]
        for x in failed:
            reasons[(h, x["reason"].split(" (")[0].split(" during")[0].split(" cm")[0].rstrip("0123456789. "))] += 1
        first = sum(r["grasps"][0]["held"] for r in with_grasp)
        anyheld = sum(any(x["held"] for x in r["grasps"]) for r in with_grasp)
        check_s = np.median([x["check_s"] for x in g]) if g else float("nan")
        deco = [x["decompose_s"] for x in g if x["decompose_s"] > 0]
        summary.append(
            f"| {h} | {len(hr)} | {len(with_grasp)} | {len(g)} | "
            f"{len(held)} ({100 * len(held) / max(len(g), 1):.0f} %) "
            f"| {first}/{len(with_grasp)} | {anyheld}/{len(with_grasp)} | {check_s:.2f} | "
            f"{np.median(deco) if deco else float('nan'):.1f} | "
            f"{auc([x['epsilon'] for x in held], [x['epsilon'] for x in failed]):.2f} | "
            f"{auc([x['clearance'] for x in held], [x['clearance'] for x in failed]):.2f} |"
        )
    table = [
        "| object | hand | hand grasps | hold | first holds | slip of the first (cm) | ε of each "
        "| why the others fail |",
        "|---|---|---:|---:|---|---:|---|---|",
    ]
    for r in rows:
        if "error" in r:
            table.append(f"| {r['object']} | {r['hand']} | | | | | | error: {r['error'][:80]} |")
            continue
        g = r["grasps"]
        if not g:
            table.append(f"| {r['object']} | {r['hand']} | 0 | | | | | no hand grasp: {r['hand_reason'][:70]} |")
            continue
        why = "; ".join(sorted({x["reason"][:60] for x in g if not x["held"]}))
        table.append(
            f"| {r['object']} | {r['hand']} | {len(g)} | {sum(x['held'] for x in g)} | "
            f"{'yes' if g[0]['held'] else 'no'} | {100 * g[0]['slip']:.1f} | "
            f"{', '.join(format(x['epsilon'], '.3f') for x in g)} | {why} |"
        )
    six = [r for r in rows if r["object"] in REAL_SIX and r["hand"] == "dlr"]
    six_line = (
        f"The issue's six real objects with the DLR hand ({', '.join(REAL_SIX)}): the check ran on every hand grasp "
        f"of {sum(bool(r['grasps']) for r in six)} of {len(six)}; the first-ranked grasp holds on "
        f"{sum(bool(r['grasps']) and r['grasps'][0]['held'] for r in six)} of {len(six)}, some grasp holds on "
        f"{sum(any(x['held'] for x in r['grasps']) for r in six)}."
    )
    reason_lines = [f"- {h}: {why or '(none)'}: {n}" for (h, why), n in sorted(reasons.items(), key=lambda kv: -kv[1])]
    body = "\n".join(
        [
            "## Does the grasp hold? (issue 26)",
            "",
            f"`.venv/bin/python benchmarks/check.py {' '.join(sys.argv[1:] if argv is None else argv)}` — "
            f"{len(found)} objects ({len(GENERATED)} generated, the rest from ../shared, each lifted along its "
            f"labelled up axis), pipeline curvature → superquadric → {default_selector()} → prop1 → rlg "
            f"({args.grasps} hand grasps) → ompl → mujoco (lift 10 cm, shake {args.shake:g} m/s² on each axis, rock "
            f"± 15°, tolerance 2 cm, density 500 kg/m³, μ 0.5); {args.workers} worker processes; wall {wall:.0f} s.",
            "",
            *summary,
            "",
            six_line,
            "",
            "Why checked grasps fail:",
            "",
            *reason_lines,
            "",
            *table,
        ]
    )
    publish("check", body, args.write)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
