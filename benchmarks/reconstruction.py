"""Point-cloud input (issue 24): surfaces reconstructed from points sampled on the labelled objects,
against the objects' own meshes, and the default pipeline's choice on the cloud against its choice on
the mesh.

    .venv/bin/python benchmarks/reconstruction.py ../shared/data/objects/labels.json [--write]

Clouds: 6,000 area-uniform points with Gaussian noise of 0.1 % of the diagonal and no normals,
either all around the object (full) or only those a camera sees (partial: one viewpoint, 2.5
diagonals away, Open3D's hidden point removal).

Geometry: the two-way Chamfer distance and its 99th percentile, as fractions of the diagonal, and
how often the surface is closed. Open3D's screened Poisson is what GBC uses; Open3D's ball pivoting
is measured beside it, and so are PyMeshLab's screened Poisson and ball pivoting when ``pymeshlab``
can be imported (it is GPL-3, so it is not a dependency of this BSD project).

Choice: the segmentation of the cloud's surface is carried back to the mesh's faces (each face takes
the label of the nearest reconstructed face) and scored with Table I's rule.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import trimesh  # noqa: E402
from scipy.spatial import cKDTree  # noqa: E402

from gbc_framework.ablation.jobs import chosen_parts, selection_verdict  # noqa: E402
from gbc_framework.config import build_config  # noqa: E402
from gbc_framework.manager import PluginManager  # noqa: E402
from gbc_framework.meshio import load_object, object_from_cloud  # noqa: E402
from gbc_framework.pipeline import Pipeline  # noqa: E402
from gbc_framework.pointcloud import PointCloud  # noqa: E402
from gbc_framework.reconstruction import reconstruct_surface  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from results_file import publish_timed  # noqa: E402

HERE = Path(__file__).resolve().parent
POINTS = 6000
NOISE = 0.001
CAMERA = np.array([1.0, 0.35, 0.6]) / np.linalg.norm([1.0, 0.35, 0.6])


def sample_cloud(mesh: trimesh.Trimesh, partial: bool, seed: int = 0) -> np.ndarray:
    """Noisy points on the mesh; for a partial view, those a camera along CAMERA sees."""
    diagonal = float(np.linalg.norm(mesh.extents))
    points, _ = trimesh.sample.sample_surface(mesh, POINTS * (3 if partial else 1), seed=seed)
    if partial:  # the points a camera sees, by Katz et al.'s hidden point removal
        import open3d as o3d

        camera = mesh.bounds.mean(axis=0) + 2.5 * diagonal * CAMERA
        pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
        _, seen = pcd.hidden_point_removal(camera, 100.0 * diagonal)
        points = points[np.sort(np.asarray(seen))][:POINTS]
    rng = np.random.default_rng(seed)
    return points + rng.normal(0.0, NOISE * diagonal, points.shape)


def open3d_ball_pivoting(points: np.ndarray) -> trimesh.Trimesh:
    import open3d as o3d

    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    pcd.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(30))
    pcd.orient_normals_consistent_tangent_plane(30)
    d = float(np.mean(pcd.compute_nearest_neighbor_distance()))
    made = o3d.geometry.TriangleMesh.create_from_point_cloud_ball_pivoting(
        pcd, o3d.utility.DoubleVector([1.5 * d, 3 * d, 6 * d])
    )
    return trimesh.Trimesh(np.asarray(made.vertices), np.asarray(made.triangles), process=False)


def pymeshlab_surface(points: np.ndarray, method: str) -> trimesh.Trimesh:
    import pymeshlab

    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=points))
    ms.compute_normal_for_point_clouds(k=30, smoothiter=0)
    if method == "poisson":
        ms.generate_surface_reconstruction_screened_poisson(depth=8, preclean=True)
    else:
        ms.generate_surface_reconstruction_ball_pivoting()
    m = ms.current_mesh()
    return trimesh.Trimesh(m.vertex_matrix(), m.face_matrix(), process=False)


def methods() -> dict:
    found = {
        "Open3D screened Poisson (GBC)": lambda pts: reconstruct_surface(PointCloud(pts), Path("<cloud>")).mesh,
        "Open3D ball pivoting": open3d_ball_pivoting,
    }
    try:
        import pymeshlab  # noqa: F401
    except ImportError:
        return found
    found["PyMeshLab screened Poisson"] = lambda pts: pymeshlab_surface(pts, "poisson")
    found["PyMeshLab ball pivoting"] = lambda pts: pymeshlab_surface(pts, "ball")
    return found


def chamfer(truth: trimesh.Trimesh, made: trimesh.Trimesh) -> tuple[float, float]:
    a = trimesh.sample.sample_surface(truth, 20000, seed=1)[0]
    b = trimesh.sample.sample_surface(made, 20000, seed=2)[0]
    d1, d2 = cKDTree(b).query(a)[0], cKDTree(a).query(b)[0]
    return 0.5 * (d1.mean() + d2.mean()), max(np.percentile(d1, 99), np.percentile(d2, 99))


def verdict(entry: dict, face_labels: np.ndarray, part: int) -> str:
    v = selection_verdict(entry, chosen_parts(entry, face_labels, part))
    if entry["class"] == "AO":
        return "✓" if v["selection_ao"] else "✗"
    return "✓" if v["selection_mp"] else ("~" if v["selection_alo"] else "✗")


def evaluate(labels_path: Path) -> list[str]:
    entries = [e for e in json.loads(labels_path.read_text()) if e.get("usable", True)]
    found = methods()
    geometry = {(m, c): [] for m in found for c in ("full", "partial")}
    pm = PluginManager(autoload=False)
    pipeline = Pipeline(build_config({"seed": 0}, pm), pm)
    rows = ["| object | class | mesh | full cloud | partial view | partial: unseen |", "|---|---|---|---|---|---:|"]
    marks = {c: [] for c in ("mesh", "full", "partial")}
    for e in entries:
        obj = load_object(labels_path.parent / e["file"], bodies="all")
        diagonal = obj.diagonal
        on_mesh = pipeline.run(obj)
        cells = {"mesh": verdict(e, on_mesh.segmentation.face_labels, on_mesh.grasped_part)}
        unseen = ""
        for condition in ("full", "partial"):
            points = sample_cloud(obj.mesh, condition == "partial")
            for name, make in found.items():
                start = time.perf_counter()
                try:
                    made = make(points)
                    seconds = time.perf_counter() - start
                    c, c99 = chamfer(obj.mesh, made)
                    geometry[(name, condition)].append((c / diagonal, c99 / diagonal, made.is_watertight, seconds))
                except Exception as exc:  # a method that fails on an object is counted as failing
                    print(f"{e['name']} {condition} {name}: {type(exc).__name__}: {exc}", file=sys.stderr)
                    geometry[(name, condition)].append((np.nan, np.nan, False, time.perf_counter() - start))
            cloud = object_from_cloud(PointCloud(points), f"{e['name']}-{condition}")
            result = pipeline.run(cloud)
            _, _, nearest = trimesh.proximity.closest_point(cloud.mesh, obj.mesh.triangles_center)
            back = result.segmentation.face_labels[nearest]  # the cloud's parts on the mesh's faces
            mark = verdict(e, back, result.grasped_part)
            cells[condition] = mark + ("" if result.success else " (no grasp)")
            if condition == "partial":
                unseen = f"{cloud.cloud.unseen_fraction:.0%}"
        for c in marks:
            marks[c].append(cells[c][0])
        rows.append(
            f"| {e['name']} | {e['class']} | {cells['mesh']} | {cells['full']} | {cells['partial']} | {unseen} |"
        )
        print(rows[-1], flush=True)
    table = [
        "| method | cloud | Chamfer (median, % of diagonal) | 99th percentile (median) | closed | seconds (median) |",
        "|---|---|---:|---:|---:|---:|",
    ]
    for (name, condition), values in geometry.items():
        v = np.array([x[:2] for x in values], dtype=float)
        closed = sum(x[2] for x in values)
        table.append(
            f"| {name} | {condition} | {np.nanmedian(v[:, 0]):.2%} | {np.nanmedian(v[:, 1]):.2%} | "
            f"{closed}/{len(values)} | {np.median([x[3] for x in values]):.2f} |"
        )
    ao = [i for i, e in enumerate(entries) if e["class"] == "AO"]
    co = [i for i, e in enumerate(entries) if e["class"] == "CO"]

    def rate(c: str, idx: list[int], good: str) -> str:
        hits = sum(marks[c][i] in good for i in idx)
        return f"{hits}/{len(idx)}"

    summary = [
        "| input | AO | CO most people | CO at least one |",
        "|---|---:|---:|---:|",
        *[
            f"| {c} | {rate(c, ao, '✓')} | {rate(c, co, '✓')} | {rate(c, co, '✓~')} |"
            for c in ("mesh", "full", "partial")
        ],
    ]
    return table + ["", *summary, "", "Per object (✓ the right part, ~ a part someone grasps, ✗ neither):", "", *rows]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "labels", type=Path, nargs="?", default=HERE.parent.parent / "shared" / "data" / "objects" / "labels.json"
    )
    ap.add_argument("--write", action="store_true", help="replace the section in benchmarks/RESULTS.md")
    args = ap.parse_args()
    started = time.perf_counter()
    lines = evaluate(args.labels)
    settings = (
        f"Clouds of {POINTS:,} points with noise of {NOISE:.1%} of the diagonal, no normals; the default pipeline, "
        "seed 0. These objects guided the selector's features, so the choice columns compare inputs, not selectors."
    )
    command = "Command: `.venv/bin/python benchmarks/reconstruction.py ../shared/data/objects/labels.json --write`."
    publish_timed(
        "reconstruction", "## Point-cloud input (issue 24)", [command, "", settings, ""], lines, started, args.write
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
