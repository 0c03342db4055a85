"""Benchmark of bent and tapered fits (issue 22) on meshes made independently of the fitter: trimesh
primitives, deformed here by our own taper and circular bend (not gbc_framework.superquadric's),
posed at random, with scan-like noise; then C-shaped handles with a little of the body at their ends.

    .venv/bin/python benchmarks/deformed_parts.py            # prints markdown tables
    .venv/bin/python benchmarks/deformed_parts.py --write    # also updates benchmarks/RESULTS.md

Every part goes through the ``superquadric`` plugin as the pipeline runs it (the whole mesh one part).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import trimesh  # noqa: E402
from scipy.spatial.transform import Rotation  # noqa: E402

from gbc_framework.meshio import object_from_mesh  # noqa: E402
from gbc_framework.parts import parts_from_segmentation  # noqa: E402
from gbc_framework.records import PRIMITIVE_KINDS, Segmentation  # noqa: E402
from gbc_framework.stages import RunContext  # noqa: E402
from gbc_plugins.primitives.superquadric import SuperquadricFitter, SuperquadricParams  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from results_file import publish  # noqa: E402

HERE = Path(__file__).resolve().parent
NOISE = 0.0003
"""Gaussian noise (m) on every vertex: a good depth scan's."""


def _fine(mesh: trimesh.Trimesh, edge: float) -> trimesh.Trimesh:
    v, f = trimesh.remesh.subdivide_to_size(mesh.vertices, mesh.faces, max_edge=edge)
    return trimesh.Trimesh(v, f)


def prism(a: np.ndarray, eps: float, around: int = 96, along: int = 48) -> trimesh.Trimesh:
    """A closed prism along z whose cross-section is the superellipse |x/a1|^(2/ε) + |y/a2|^(2/ε) = 1
    (ε 0.1: a square with slightly rounded corners; 1: an ellipse), with flat caps."""
    t = np.linspace(0, 2 * np.pi, around, endpoint=False)
    c, s = np.cos(t), np.sin(t)
    ring = np.column_stack([a[0] * np.sign(c) * np.abs(c) ** eps, a[1] * np.sign(s) * np.abs(s) ** eps])
    z = np.linspace(-a[2], a[2], along)
    side = np.column_stack([np.tile(ring, (along, 1)), np.repeat(z, around)])
    v = np.vstack([side, [[0, 0, -a[2]], [0, 0, a[2]]]])
    i, j = np.meshgrid(np.arange(along - 1), np.arange(around), indexing="ij")
    p0, p1 = i * around + j, i * around + (j + 1) % around
    q0, q1 = p0 + around, p1 + around
    faces = [
        np.column_stack([p0.ravel(), p1.ravel(), q1.ravel()]),
        np.column_stack([p0.ravel(), q1.ravel(), q0.ravel()]),
    ]
    bottom, top = len(v) - 2, len(v) - 1
    faces.append(np.column_stack([np.full(around, bottom), (np.arange(around) + 1) % around, np.arange(around)]))
    last = (along - 1) * around
    faces.append(
        np.column_stack([np.full(around, top), last + np.arange(around), last + (np.arange(around) + 1) % around])
    )
    mesh = trimesh.Trimesh(v, np.vstack(faces))
    mesh.fix_normals()
    return _fine(mesh, float(min(a[:2])) / 3)


def straight(kind: str, a: np.ndarray) -> trimesh.Trimesh:
    """A box (ε 0.1 cross-section), cylinder or ellipsoid with semi-axes ``a`` (z the long axis)."""
    if kind == "box":
        return prism(a, 0.1)
    if kind == "cylinder":
        return prism(a, 1.0)
    sphere = trimesh.creation.icosphere(4)
    sphere.apply_scale(a)
    return sphere


def turned(mesh: trimesh.Trimesh, angle: float) -> trimesh.Trimesh:
    """Rotated about z: the bend then acts in a plane at that angle to the cross-section's axes."""
    m = mesh.copy()
    m.apply_transform(trimesh.transformations.rotation_matrix(angle, [0, 0, 1]))
    return m


def tapered(mesh: trimesh.Trimesh, a3: float, kx: float, ky: float) -> trimesh.Trimesh:
    """Cross-section scaled by 1 + K z / a3 along z (our own taper)."""
    v = mesh.vertices.copy()
    v[:, 0] *= 1 + kx * v[:, 2] / a3
    v[:, 1] *= 1 + ky * v[:, 2] / a3
    return trimesh.Trimesh(v, mesh.faces)


def bent(mesh: trimesh.Trimesh, curvature: float) -> trimesh.Trimesh:
    """The z axis bent into a circular arc of the given curvature in the x-z plane (our own bend)."""
    v = mesh.vertices.copy()
    r = 1.0 / curvature
    phi = v[:, 2] * curvature
    dist = r - v[:, 0]
    return trimesh.Trimesh(np.column_stack([r - dist * np.cos(phi), v[:, 1], dist * np.sin(phi)]), mesh.faces)


def posed(mesh: trimesh.Trimesh, rng: np.random.Generator) -> trimesh.Trimesh:
    m = mesh.copy()
    t = np.eye(4)
    t[:3, :3] = Rotation.random(random_state=rng.integers(2**31)).as_matrix()
    t[:3, 3] = rng.uniform(-0.2, 0.2, 3)
    m.apply_transform(t)
    m.vertices = m.vertices + rng.normal(0.0, NOISE, m.vertices.shape)
    return m


def suite(rng: np.random.Generator, per_class: int = 3) -> list[tuple[str, trimesh.Trimesh, dict]]:
    """The issue's parts: cross-sections 1.5-3 cm semi-axis, lengths 6-12 cm; bends of a half-arc of
    0.9-1.4 rad, tapers of 0.5-0.8."""
    out = []
    for kind in PRIMITIVE_KINDS:
        for _ in range(per_class):
            base = kind.split("_")[-1]
            a = np.array([rng.uniform(0.015, 0.03), rng.uniform(0.015, 0.03), rng.uniform(0.03, 0.06)])
            if base == "cylinder":
                a[1] = a[0]
            if base == "sphere":
                a[2] = rng.uniform(0.015, 0.03)
            mesh, info = straight(base, a), {}
            if kind.startswith("tapered"):
                k = rng.uniform(0.5, 0.8, 2) * rng.choice([-1, 1], 2)
                mesh, info = tapered(mesh, a[2], *k), {"taper": np.round(k, 2).tolist()}
            elif kind.startswith("bent"):
                half_arc, plane = rng.uniform(0.9, 1.4), rng.uniform(0, np.pi)
                mesh, info = (
                    bent(turned(mesh, plane), half_arc / a[2]),
                    {"half_arc": round(half_arc, 2), "plane_deg": round(np.degrees(plane))},
                )
            out.append((kind, posed(mesh, rng), info))
    return out


def c_handles(rng: np.random.Generator, count: int = 6) -> list[tuple[str, trimesh.Trimesh, dict]]:
    """C-shaped handles: a half-arc of 1.2-1.57 rad, cross-sections of 3-8 mm semi-axis on an arc
    radius of 2-4 cm, round or square, each end carrying a 1 mm thin patch of the body wall."""
    out = []
    for k in range(count):
        kind = "bent_cylinder" if k % 2 == 0 else "bent_box"
        radius, half_arc = rng.uniform(0.02, 0.04), rng.uniform(1.2, np.pi / 2)
        a = np.array([rng.uniform(0.003, 0.008), rng.uniform(0.003, 0.008), radius * half_arc])
        if kind == "bent_cylinder":
            a[1] = a[0]
        handle = bent(straight(kind.split("_")[1], a), 1.0 / radius)
        ends = []
        for sign in (-1, 1):  # a piece of the body's wall where the handle meets it
            phi = sign * half_arc
            centre = np.array([radius - radius * np.cos(phi), 0.0, radius * np.sin(phi)])
            wall = _fine(trimesh.creation.box(extents=[0.001, 2.5 * a[1], 2.5 * a[0]]), a[0])
            t = trimesh.transformations.rotation_matrix(-phi, [0, 1, 0])
            t[:3, 3] = centre
            wall.apply_transform(t)
            ends.append(wall)
        mesh = trimesh.util.concatenate([handle, *ends])
        out.append(
            (kind, posed(mesh, rng), {"half_arc": round(half_arc, 2), "section_mm": round(float(2000 * a[0]), 1)})
        )
    return out


def fit_whole(mesh: trimesh.Trimesh, seed: int):
    obj = object_from_mesh(mesh, "part.ply")
    parts = parts_from_segmentation(obj, Segmentation(np.zeros(len(mesh.faces), dtype=np.int64), "whole"))
    return SuperquadricFitter(SuperquadricParams()).fit(
        obj, parts, RunContext(seed, np.random.default_rng(seed), "primitives")
    )[0]


def table(rows: list[tuple[str, trimesh.Trimesh, dict]], title: str) -> tuple[list[str], dict]:
    lines = [
        f"{title}",
        "",
        "| true class | fitted | bend gain | taper gain | deformed distance / rigid | fit ms | parameters |",
        "|---|---|---:|---:|---:|---:|---|",
    ]
    right, times, worse = 0, [], 0
    for k, (kind, mesh, info) in enumerate(rows):
        prim = fit_whole(mesh, k)
        m = prim.margins
        right += prim.kind == kind
        times.append(prim.fit_seconds * 1000)
        best = min(m.get("bend_gain", 0.0), m.get("taper_gain", 0.0))
        worse += best < -1e-9
        ratio = 1 - max(m.get("bend_gain", 0.0), m.get("taper_gain", 0.0))
        lines.append(
            f"| {kind} | {prim.kind}{'' if prim.kind == kind else ' ✗'} | {m.get('bend_gain', float('nan')):+.3f} | "
            f"{m.get('taper_gain', float('nan')):+.3f} | {ratio:.3f} | {prim.fit_seconds * 1000:.0f} | {info} |"
        )
    bent_rows = [r for r in rows if r[0].startswith("bent")]
    bent_right = sum(fit_whole(m, rows.index((k, m, i))).kind == k for k, m, i in bent_rows)
    figures = {
        "right": right,
        "total": len(rows),
        "bent_right": bent_right,
        "bent": len(bent_rows),
        "median_ms": float(np.median(times)),
        "worse": worse,
    }
    lines += [
        "",
        f"**{right}/{len(rows)} classes right**, bent parts bent: {bent_right}/{len(bent_rows)}; "
        f"deformed fits worse than their rigid start: {worse}; median fit {figures['median_ms']:.0f} ms.",
    ]
    return lines, figures


def real_handles(label_files: list[Path], workers: int) -> list[str]:
    """The class of every labelled loop handle (mugs, cups, tankards, pitchers, kettles, buckets) of
    the real objects that the default segmenter isolates (a segment covering that labelled part and
    no other), pipeline seed 0."""
    from collections import Counter

    from gbc_plugins.selectors.labelled import read_labels, segment_all

    items = [
        i
        for i in read_labels(label_files)
        if i.family in ("mug", "bucket") and any("handle" in p["part"] and p["votes"] == 7 for p in i.entry["parts"])
    ]
    lines = ["| object | handle segment's class | bend gain | bend angle (rad) |", "|---|---|---:|---:|"]
    kinds = Counter()
    for seg in segment_all(items, (0,), workers):
        handle = next(p["part"] for p in seg.item.entry["parts"] if "handle" in p["part"] and p["votes"] == 7)
        part = next((p for p, c in zip(seg.parts, seg.covers) if c == (handle,)), None)
        if part is None:
            lines.append(f"| {seg.item.name} | not isolated | | |")
            kinds["not isolated"] += 1
            continue
        prim = next(q for q in seg.primitives if q.part_label == part.label)
        kinds[prim.kind] += 1
        lines.append(
            f"| {seg.item.name} | {prim.kind} | {prim.margins.get('bend_gain', float('nan')):+.2f} | "
            f"{prim.margins.get('bend_angle', float('nan')):.2f} |"
        )
    bent = sum(n for k, n in kinds.items() if k.startswith("bent"))
    isolated = sum(n for k, n in kinds.items() if k != "not isolated")
    shown = ", ".join(f"`{os.path.relpath(p, HERE.parent)}`" for p in label_files)
    return [
        f"Labelled loop handles of the real objects ({shown}), default segmentation, pipeline seed 0:",
        "",
        *lines,
        "",
        f"**{bent} of the {isolated} isolated handles are bent** "
        f"({', '.join(f'{k} {n}' for k, n in kinds.most_common())}).",
    ]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=22)
    ap.add_argument("--write", action="store_true")
    ap.add_argument(
        "--labels",
        nargs="*",
        type=Path,
        default=[HERE.parent.parent / "shared" / "data" / d / "labels.json" for d in ("objects", "objects2")],
        help="labels.json files whose handles are fitted too (default: ../shared's; none: skip)",
    )
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    a, _ = table(suite(rng), f"Independently generated parts (3 per class, random pose, {NOISE * 1000:.1f} mm noise):")
    b, _ = table(c_handles(rng), "C-shaped handles with a little of the body at both ends:")
    c = (
        real_handles([p for p in args.labels if p.exists()], args.workers)
        if any(p.exists() for p in args.labels)
        else []
    )
    text = (
        "\n".join(
            [
                f"Command: `.venv/bin/python benchmarks/deformed_parts.py --write` (seed {args.seed}).",
                "",
                *a,
                "",
                *b,
                "",
                *c,
            ]
        )
        + "\n"
    )
    publish("deformed-parts", text, args.write)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
