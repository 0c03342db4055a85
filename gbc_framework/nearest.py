"""Exact nearest surface points for a few query points on a large mesh, without trimesh's R-tree
(building it costs about a second on 200k faces): candidate faces come from a KD-tree of face
centroids, within the search radius plus the largest centroid-to-corner distance."""

from __future__ import annotations

import numpy as np
import trimesh
from scipy.spatial import cKDTree

CACHE_KEY = "gbc_centroid_tree"


def _centroid_tree(mesh: trimesh.Trimesh) -> tuple[cKDTree, float]:
    cached = mesh._cache[CACHE_KEY] if CACHE_KEY in mesh._cache else None
    if cached is None:
        centres = mesh.triangles_center
        reach = float(np.linalg.norm(mesh.triangles - centres[:, None, :], axis=2).max(initial=0.0))
        cached = (cKDTree(centres), reach)
        mesh._cache[CACHE_KEY] = cached
    return cached


def nearest_within(
    mesh: trimesh.Trimesh, points: np.ndarray, radius: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(closest points, distances, faces) like ``mesh.nearest.on_surface``, exact for every point
    with a surface point within ``radius``; a point with none gets distance inf and face −1."""
    points = np.asarray(points, dtype=float)
    tree, reach = _centroid_tree(mesh)
    closest = np.full_like(points, np.nan)
    distance = np.full(len(points), np.inf)
    face = np.full(len(points), -1, dtype=np.int64)
    for k, candidates in enumerate(tree.query_ball_point(points, radius + reach)):
        if not candidates:
            continue
        candidates = np.asarray(candidates, dtype=np.int64)
        on = trimesh.triangles.closest_point(
            mesh.triangles[candidates], np.repeat(points[k : k + 1], len(candidates), 0)
        )
        d = np.linalg.norm(on - points[k], axis=1)
        best = int(np.argmin(d))
        if d[best] <= radius:
            closest[k], distance[k], face[k] = on[best], d[best], candidates[best]
    return closest, distance, face
