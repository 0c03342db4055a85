"""Hands on objects (issue 7): the full pipeline with the ``rlg`` placer and the ``ompl`` approach for
each hand, on generated example objects and on the real objects of ../shared (when present).

    .venv/bin/python benchmarks/hands.py [--shared ../shared/data/objects] [--hands dlr rutgers] \
        [--seeds 0 1 2] [--grasps 1] [--write]

Writes the paper's Tables III/IV without pictures (object, hand, fingers, ε, collision-free, times)
and a success summary to benchmarks/RESULTS.md with --write. Success: a collision-free force-closure
hand grasp and an exact approach path. Objects whose chosen part does not fit the hand (the placer
says "not graspable by ...") are counted apart.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import multiprocessing as mp  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from results_file import publish  # noqa: E402

HERE = Path(__file__).resolve().parent
HANDS = ("dlr", "rutgers", "barrett", "parallel_jaw")
GENERATED = (
    "mug",
    "wine_glass",
    "hammer",
    "bottle",
    "spoon",
    "box",
    "screwdriver",
    "pan",
    "can",
    "flashlight",
    "knife",
    "dumbbell",
)

HAND_PARAMS = {"parallel_jaw": {"torsion": 0.005}}
"""Two contacts need soft-finger pads (5 mm of torsional friction) to be force closure."""

_PIPELINES: dict = {}


def _pipeline(hand: str, seed: int, grasps: int):
    if (hand, seed, grasps) not in _PIPELINES:
        from gbc_framework.config import build_config
        from gbc_framework.manager import PluginManager
        from gbc_framework.pipeline import Pipeline

        pm = PluginManager(autoload=False)
        cfg = {
            "stages": {
                "closure": {"plugin": "prop1", "params": {"max_seconds": 0.5}},
                "hand": {"plugin": "rlg", "params": {"hand": hand, "grasps": grasps, **HAND_PARAMS.get(hand, {})}},
                "approach": {"plugin": "ompl"},
            }
        }
        _PIPELINES[hand, seed, grasps] = Pipeline(build_config({**cfg, "seed": seed}, pm), pm)
    return _PIPELINES[hand, seed, grasps]


def default_selector() -> str:
    """The default pipeline's selector (the chain the table measures)."""
    from gbc_framework.config import build_config
    from gbc_framework.manager import PluginManager

    return build_config({}, PluginManager(autoload=False)).stages["selector"].plugin.name


def run_one(job: tuple[str, str, str, int, int]) -> dict:
    hand, name, path, seed, grasps = job
    from gbc_framework.meshio import load_object

    row = {"object": name, "hand": hand, "seed": seed}
    try:
        pipeline = _pipeline(hand, seed, grasps)
        start = time.perf_counter()
        result = pipeline.run(load_object(path))
        row["total_s"] = time.perf_counter() - start
    except Exception as exc:  # one object's failure must not lose the others
        row.update(error=f"{type(exc).__name__}: {exc}")
        return row
    g, a = result.hand, result.approach
    row.update(
        fingers=len(g.contacts) if g else 0,
        success_hand=bool(g and g.success),
        epsilon=g.epsilon if g else 0.0,
        collision_free=bool(g and g.success),
        clearance=g.clearance if g else float("nan"),
        hand_s=result.timings.get("hand", 0.0),
        approach_s=result.timings.get("approach", 0.0),
        approach=bool(a and a.found),
        reason=(g.reason if g and not g.success else (a.reason if a and not a.found else "")),
        fits=not (g and g.reason.startswith("not graspable")),
    )
    return row


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--shared", default=str(HERE.parent.parent / "shared" / "data" / "objects"))
    ap.add_argument("--hands", nargs="+", default=list(HANDS))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument(
        "--seeds",
        nargs="+",
        type=int,
        default=[0, 1, 2],
        help="pipeline seeds: every object is run once per seed (a randomized search: one seed moves results by ±2 "
        "objects)",
    )
    ap.add_argument(
        "--grasps",
        type=int,
        default=1,
        help="hand grasps the placer finds per run (rlg's own default is 5; 1 keeps the table comparable with the "
        "first runs and a third as long)",
    )
    ap.add_argument("--write", action="store_true")
    args = ap.parse_args(argv)
    from gbc_framework.examples import EXAMPLES, make_example
    from gbc_plugins.selectors.catalogue import TEMPLATES
    from gbc_plugins.selectors.catalogue_objects import object_mesh

    scratch = tempfile.TemporaryDirectory(prefix="gbc-hands-")  # removed when main returns
    tmp = Path(scratch.name)
    objects = []
    for name in GENERATED:
        path = tmp / f"{name}.ply"
        mesh = make_example(name) if name in EXAMPLES else object_mesh(TEMPLATES[name], np.random.default_rng(0))[0]
        mesh.export(path)
        objects.append((f"{name} (generated)", str(path)))
    shared = Path(args.shared)
    if shared.is_dir():
        objects += [(p.stem, str(p)) for p in sorted(shared.glob("*.ply"))]
    jobs = [(h, n, p, seed, args.grasps) for h in args.hands for n, p in objects for seed in args.seeds]
    start = time.perf_counter()
    with mp.get_context("spawn").Pool(args.workers) as pool:
        rows = pool.map(run_one, jobs, chunksize=1)
    wall = time.perf_counter() - start
    first = args.seeds[0]
    ok_over = {}
    for r in rows:
        if "error" not in r and r["fits"]:
            k = (r["object"], r["hand"])
            done, runs = ok_over.get(k, (0, 0))
            ok_over[k] = (done + int(r["success_hand"] and r["approach"]), runs + 1)
    lines = [
        "| object | hand | fingers | ε | collision-free | approach | hand s | approach s | total s | ok over "
        f"{len(args.seeds)} seed(s) | note |",
        "|---|---|---:|---:|---|---|---:|---:|---:|---:|---|",
    ]
    for r in (r for r in rows if r["seed"] == first):
        if "error" in r:
            lines.append(f"| {r['object']} | {r['hand']} | | | | | | | | | error: {r['error'][:80]} |")
            continue
        done, runs = ok_over.get((r["object"], r["hand"]), (0, 0))
        lines.append(
            f"| {r['object']} | {r['hand']} | {r['fingers']} | {r['epsilon']:.4f} | "
            f"{'yes' if r['collision_free'] else 'no'} | "
            f"{'yes' if r['approach'] else 'no'} | {r['hand_s']:.2f} | {r['approach_s']:.2f} | {r['total_s']:.2f} | "
            f"{f'{done}/{runs}' if runs else '—'} | {r['reason'][:90]} |"
        )
    summary = [
        "| hand | objects | part fits | grasp found (of fitting) | with approach | per seed (with approach) | median "
        "s per grasp (hand + approach) | p90 s |",
        "|---|---:|---:|---:|---:|---|---:|---:|",
    ]
    for h in args.hands:
        hr = [r for r in rows if r["hand"] == h and "error" not in r]
        fit = [r for r in hr if r["fits"]]
        ok = [r for r in fit if r["success_hand"]]
        both = [r for r in ok if r["approach"]]
        per_seed = ", ".join(
            f"{sum(1 for r in both if r['seed'] == sd)}/{sum(1 for r in fit if r['seed'] == sd)}" for sd in args.seeds
        )
        t = np.array([r["hand_s"] + r["approach_s"] for r in both]) if both else np.zeros(1)
        errors = sum(1 for r in rows if r["hand"] == h and "error" in r)
        summary.append(
            f"| {h} | {len(hr) + errors} | {len(fit)} | {len(ok)}/{len(fit)} ({100 * len(ok) / max(len(fit), 1):.0f} "
            "%) | "
            f"{len(both)}/{len(fit)} ({100 * len(both) / max(len(fit), 1):.0f} %) | {per_seed} | {np.median(t):.2f} "
            f"| {np.percentile(t, 90):.2f} |"
        )
    body = "\n".join(
        [
            "## Hands on objects (issue 7)",
            "",
            f"`.venv/bin/python benchmarks/hands.py {' '.join(sys.argv[1:] if argv is None else argv)}` — "
            f"{len(objects)} objects ({len(GENERATED)} generated + "
            f"{len(objects) - len(GENERATED)} from ../shared), full pipeline (curvature → superquadric → "
            f"{default_selector()} → prop1 "
            f"→ rlg → ompl), {args.grasps} hand grasp(s) per run, "
            f"{args.workers} worker processes, one BLAS/torch thread each; seeds {', '.join(map(str, args.seeds))} "
            f"(counts are over object × seed runs; the per-object table shows seed {first}); wall {wall:.0f} s.",
            "",
            "Success = collision-free force-closure hand grasp (exact LP with the real contacts) and an exact OMPL "
            "path. "
            "Point contacts with friction (μ = 0.5), except the parallel-jaw gripper: soft-finger pads, torsion 5 mm.",
            "",
            *summary,
            "",
            *lines,
        ]
    )
    publish("hands", body, args.write)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
