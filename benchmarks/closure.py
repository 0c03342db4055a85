"""Benchmark of the closure stage (issue 5): Prop-1 throughput, time to the first grasp, soundness and
recall against the exact LP test, quality at equal time budget, basis-volume placement.

    .venv/bin/python benchmarks/closure.py            # prints markdown tables
    .venv/bin/python benchmarks/closure.py --write    # also updates benchmarks/RESULTS.md

Runs on one core (BLAS threads pinned to 1 before numpy is imported).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import argparse  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import trimesh  # noqa: E402
from results_file import publish  # noqa: E402

from gbc_framework.contacts import ClosureParams, sample_surface  # noqa: E402
from gbc_framework.examples import make_example  # noqa: E402
from gbc_framework.meshio import load_object, object_from_mesh  # noqa: E402
from gbc_framework.parts import parts_from_segmentation  # noqa: E402
from gbc_framework.records import Segmentation  # noqa: E402
from gbc_framework.stages import RunContext  # noqa: E402
from gbc_framework.wrench import contact_wrenches, force_closure, friction_cone_edges  # noqa: E402
from gbc_plugins.closure.prop1 import Prop1Closure, Prop1Params  # noqa: E402
from gbc_plugins.closure.sampling import SamplingClosure  # noqa: E402
from gbc_plugins.closure.wrench_basis import (  # noqa: E402
    basis_inverses,
    certify_grasps,
    scan_candidates,
    single_basis_throughput_test,
)

HERE = Path(__file__).resolve().parent
SHARED_OBJECTS = HERE.parent.parent / "shared" / "data" / "objects"
MU, M = 0.5, 8


def whole_part(obj):
    return parts_from_segmentation(obj, Segmentation(np.zeros(obj.face_count, dtype=int), "whole"))[0]


def ctx(seed):
    return RunContext(seed=seed, rng=np.random.default_rng(seed), stage="closure")


def edge_wrenches(obj, points, normals):
    return contact_wrenches(points, friction_cone_edges(normals, MU, M), obj.center_of_mass, obj.torque_scale)


def pct(values, q):
    return float(np.percentile(np.asarray(values, dtype=float), q))


# ------------------------------------------------------------------ A. throughput


def throughput(n_candidates: int) -> list[str]:
    obj = object_from_mesh(trimesh.creation.icosphere(subdivisions=4, radius=0.05), "sphere")
    part = whole_part(obj)
    rng = np.random.default_rng(0)
    pts, nrm, _ = sample_surface(obj, part, n_candidates, rng)
    edges = edge_wrenches(obj, pts, nrm)
    first = edges[rng.choice(n_candidates, 3, replace=False)].reshape(1, 3 * M, 6)
    inv, _ = basis_inverses(first, 4)
    edges_t = np.ascontiguousarray(edges.reshape(-1, 6).T)
    times = []
    for _ in range(5):
        t = time.perf_counter()
        accepted = single_basis_throughput_test(inv[0, 0], edges_t, M)
        times.append(time.perf_counter() - t)
    paper_rate = n_candidates / min(times)
    unit = edges / np.linalg.norm(edges, axis=-1, keepdims=True)
    order = np.arange(n_candidates)
    t = time.perf_counter()
    hits, _, tested = scan_candidates(inv[0], unit, True, order, need=n_candidates + 1)
    ext_rate = tested / (time.perf_counter() - t)
    return [
        "| test | candidates | certified | candidates/s (one core) |",
        "|---|---:|---:|---:|",
        f"| paper: one basis, single cone edges | {n_candidates:,} | {int(accepted.sum()):,} | {paper_rate:,.0f} |",
        f"| extended: 4 bases, edges then edge pairs | {n_candidates:,} | {len(hits):,} | {ext_rate:,.0f} |",
    ]


# ------------------------------------------------------------------ B. time to first grasp


def first_grasp(seeds: int) -> list[str]:
    rows = [
        "| part (example object) | points | precompute ms (median) | first certified ms (median / p90) | first "
        "exactly verified ms (median / p90) | found |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for name, points in (("spoon", 629), ("bottle", 7360), ("mug", 183534)):
        obj = object_from_mesh(make_example(name), name)
        part = whole_part(obj)
        pre, cert, verified, found = [], [], [], 0
        planner = Prop1Closure(Prop1Params(candidates=points, stop_after=1, keep=1, max_seconds=10))
        for seed in range(seeds + 1):
            r = planner.plan(obj, part, None, ctx(seed))
            if seed == 0:
                continue  # warm-up
            s = r.stats
            pre.append(s["precompute_seconds"] * 1e3)
            if s["first_grasp_seconds"] is not None:
                found += 1
                cert.append((s["first_certified_seconds"] - s["precompute_seconds"]) * 1e3)
                verified.append((s["first_grasp_seconds"] - s["precompute_seconds"]) * 1e3)
        rows.append(
            f"| {name} | {points:,} | {pct(pre, 50):.1f} | {pct(cert, 50):.2f} / {pct(cert, 90):.2f} | "
            f"{pct(verified, 50):.2f} / {pct(verified, 90):.2f} | {found}/{seeds} |"
        )
    return rows


# ------------------------------------------------------------------ C. soundness and recall


VARIANTS = (
    ("paper: 1 basis, single edges, last finger n-th", 1, False, False),
    ("paper + every finger as n-th", 1, False, True),
    ("1 basis + edge pairs + every finger", 1, True, True),
    ("2 bases + edge pairs + every finger", 2, True, True),
    ("4 bases + edge pairs + every finger", 4, True, True),
    ("8 bases + edge pairs + every finger", 8, True, True),
)


def test_parts() -> dict[str, object]:
    parts: dict[str, object] = {
        "box": object_from_mesh(trimesh.creation.box(extents=[0.05, 0.08, 0.2]), "box"),
        "cylinder": object_from_mesh(trimesh.creation.cylinder(radius=0.03, height=0.2, sections=64), "cylinder"),
        "sphere": object_from_mesh(trimesh.creation.icosphere(subdivisions=4, radius=0.05), "sphere"),
    }
    real = ("ycb_025_mug.ply", "ycb_048_hammer.ply", "ycb_006_mustard_bottle.ply")
    if SHARED_OBJECTS.exists():
        for f in real:
            parts[f"real: {f[:-4]}"] = load_object(SHARED_OBJECTS / f)
    else:
        for name in ("mug", "hammer"):
            parts[f"generated: {name}"] = object_from_mesh(make_example(name), name)
    return parts


def soundness(per_part: int) -> tuple[list[str], dict]:
    rows = [
        "| part | grasps | exact FC | " + " | ".join(v[0] for v in VARIANTS) + " |",
        "|---|---:|---:|" + "---:|" * len(VARIANTS),
    ]
    totals = {v[0]: [0, 0, 0, 0.0] for v in VARIANTS}  # certified∧fc, fc, false positives, seconds
    n_total = 0
    lp_seconds = 0.0
    for name, obj in test_parts().items():
        rng = np.random.default_rng(abs(hash(name)) % 2**32)
        pts, nrm, _ = sample_surface(obj, whole_part(obj), per_part * 4, rng)
        w = edge_wrenches(obj, pts, nrm).reshape(per_part, 4, M, 6)
        t = time.perf_counter()
        exact = np.array([force_closure(g.reshape(-1, 6)) for g in w])
        lp_seconds += time.perf_counter() - t
        n_total += per_part
        cells = []
        for label, nb, pairs, roles in VARIANTS:
            t = time.perf_counter()
            cert = certify_grasps(w, nb, pairs, roles)
            dt = time.perf_counter() - t
            fp = int((cert & ~exact).sum())
            rec = cert[exact].mean() if exact.any() else float("nan")
            cells.append(f"{rec:.1%} ({fp} FP)")
            tot = totals[label]
            tot[0] += int((cert & exact).sum())
            tot[1] += int(exact.sum())
            tot[2] += fp
            tot[3] += dt
        rows.append(f"| {name} | {per_part:,} | {exact.mean():.1%} | " + " | ".join(cells) + " |")
    summary = [
        "| variant | recall vs exact | false positives | µs per grasp |",
        "|---|---:|---:|---:|",
    ]
    for label, (hit, fc, fp, sec) in totals.items():
        summary.append(f"| {label} | {hit / fc:.1%} | {fp} / {n_total:,} | {sec / n_total * 1e6:.1f} |")
    summary.append(f"| exact LP test (reference) | 100% | — | {lp_seconds / n_total * 1e6:.0f} |")
    return rows, {"summary": summary, "grasps": n_total}


# ------------------------------------------------------------------ D. quality at equal budget


def quality(budget: float, seeds: int) -> list[str]:
    rows = [
        f"| object | method | FC grasps found in {budget:.2f} s (median) | best ε (median) | median ε of found |",
        "|---|---|---:|---:|---:|",
    ]
    for name in ("mug", "wine_glass", "hammer", "bottle", "spoon"):
        obj = object_from_mesh(make_example(name), name)
        part = whole_part(obj)
        common = dict(max_seconds=budget, stop_after=0, keep=1000, max_iterations=10**9)
        for label, planner in (
            ("sampling", SamplingClosure(ClosureParams(**common))),
            ("prop1 extended", Prop1Closure(Prop1Params(**common))),
            ("prop1 paper", Prop1Closure(Prop1Params(variant="paper", **common))),
        ):
            counts, best, med = [], [], []
            for seed in range(seeds):
                r = planner.plan(obj, part, None, ctx(seed))
                eps = [g.epsilon for g in r.grasps]
                counts.append(len(eps))
                best.append(max(eps) if eps else 0.0)
                med.append(float(np.median(eps)) if eps else 0.0)
            rows.append(f"| {name} | {label} | {pct(counts, 50):.0f} | {pct(best, 50):.4f} | {pct(med, 50):.4f} |")
    return rows


# ------------------------------------------------------------------ E. placement criterion


def placement(sets: int) -> list[str]:
    rows = [
        "| object | first n−1 contacts | candidates certified as 4th finger (mean) | sets with ≥ 1 certified |",
        "|---|---|---:|---:|",
    ]
    for name in ("mug", "hammer", "bottle"):
        obj = object_from_mesh(make_example(name), name)
        rng = np.random.default_rng(1)
        pts, nrm, _ = sample_surface(obj, whole_part(obj), 2000, rng)
        edges = edge_wrenches(obj, pts, nrm)
        unit = edges / np.linalg.norm(edges, axis=-1, keepdims=True)
        triples = np.stack([rng.choice(len(pts), 3, replace=False) for _ in range(sets)])
        inv, vol = basis_inverses(edges[triples].reshape(sets, 3 * M, 6), 1)
        rates = np.zeros(sets)
        for i in range(sets):
            hits, _, tested = scan_candidates(inv[i], unit, False, np.arange(len(pts)), need=len(pts) + 1)
            rates[i] = len(hits) / tested
        top = np.argsort(-vol[:, 0])[: max(1, sets // 10)]
        rows.append(f"| {name} | random sets | {rates.mean():.2%} | {(rates > 0).mean():.0%} |")
        rows.append(f"| {name} | top 10 % by basis volume | {rates[top].mean():.2%} | {(rates[top] > 0).mean():.0%} |")
    return rows


# ------------------------------------------------------------------ main


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="update the closure section of benchmarks/RESULTS.md")
    ap.add_argument("--quick", action="store_true", help="small sizes (smoke run)")
    args = ap.parse_args()
    q = args.quick
    started = time.perf_counter()
    out = [
        f"Machine: {platform.processor() or platform.machine()}, Python {sys.version.split()[0]}, one BLAS thread. "
        f"Command: `.venv/bin/python benchmarks/closure.py --write`.",
        "",
    ]
    out += ["### Prop-1 candidate test throughput", ""] + throughput(100_000 if q else 1_000_000) + [""]
    out += [
        "### Time to the first force-closure 4-finger grasp (paper's Table II sizes)",
        "",
        "Search time after the one-time precompute (candidate sampling, cones and wrenches), over 20 seeds. "
        "'Exactly verified' includes the exact LP test and ε of the first grasp.",
        "",
    ]
    out += first_grasp(3 if q else 20) + [""]
    rows, extra = soundness(300 if q else 2500)
    out += [
        f"### Soundness and recall against the exact LP test ({extra['grasps']:,} random 4-finger grasps, μ = 0.5, 8 "
        "cone edges)",
        "",
    ]
    out += extra["summary"] + ["", "Per part (recall, false positives):", ""] + rows + [""]
    out += ["### Quality at equal time budget", ""] + quality(0.1 if q else 0.3, 2 if q else 5) + [""]
    out += (
        ["### Does the basis-volume criterion help place the first n−1 fingers?", ""]
        + placement(40 if q else 300)
        + [""]
    )
    out += [f"Total benchmark time: {time.perf_counter() - started:.0f} s.", ""]
    publish("closure", "\n".join(out), args.write, "## Closure (`prop1` and `sampling`)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
