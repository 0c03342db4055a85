"""Face-region helpers shared by the segmenters: connected labels, and merging of regions across
weak boundaries or below a size."""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from gbc_framework import parts


def mask_components(mesh, mask: np.ndarray) -> np.ndarray:
    """Connected-component index of every face, counting adjacency only between faces in ``mask``."""
    adj = mesh.face_adjacency
    keep = mask[adj[:, 0]] & mask[adj[:, 1]]
    n = len(mesh.faces)
    graph = coo_matrix((np.ones(int(keep.sum())), (adj[keep, 0], adj[keep, 1])), shape=(n, n))
    return connected_components(graph, directed=False)[1]


def connected_labels(mesh, labels: np.ndarray) -> np.ndarray:
    """Split every label into connected components (relabelled 0..k−1)."""
    return parts.connected_labels(mesh.face_adjacency, len(mesh.faces), labels)


def merge_regions(
    mesh,
    labels: np.ndarray,
    edge_score: np.ndarray,
    min_part_fraction: float,
    merge_threshold: float = -np.inf,
    face_score: np.ndarray | None = None,
    level_weight: float = 1.0,
    min_part_span: float = np.inf,
    small_part_crease: float = np.inf,
) -> np.ndarray:
    """Merge adjacent regions across weak boundaries, then absorb small regions; labels stay connected.

    A boundary's strength is the length-weighted mean of ``edge_score`` along it, minus
    ``level_weight`` × the larger mean ``face_score`` of the two regions it separates: a cut through
    a uniformly concave wall (the inside of a cup) is weak, a crease between two smooth parts is
    strong. The weakest boundary below ``merge_threshold`` goes first; then a region below
    ``min_part_fraction`` of the area joins the neighbour it shares the longest boundary with,
    unless it is a thin handle rather than a crumb: its principal bounding box's diagonal at least
    ``min_part_span`` × the object's, its area at least a tenth of ``min_part_fraction`` and that
    boundary's strength at least ``small_part_crease`` (a bucket's wire handle is a small area).
    """
    adj = mesh.face_adjacency
    ev = mesh.face_adjacency_edges
    length = np.linalg.norm(mesh.vertices[ev[:, 0]] - mesh.vertices[ev[:, 1]], axis=1)
    areas = mesh.area_faces
    total = float(areas.sum())
    centers = mesh.triangles_center
    object_span = float(np.linalg.norm(parts.principal_extents(centers)))
    labels = labels.copy()
    kept = np.zeros(len(labels), dtype=bool)  # faces of small regions kept as thin handles
    while True:
        k = int(labels.max()) + 1
        if k <= 1:
            break
        la, lb = labels[adj[:, 0]], labels[adj[:, 1]]
        cut = la != lb
        if not cut.any():
            break
        lo, hi = np.minimum(la[cut], lb[cut]), np.maximum(la[cut], lb[cut])
        uniq, inv = np.unique(lo * k + hi, return_inverse=True)
        blen = np.bincount(inv, length[cut])
        strength = np.bincount(inv, length[cut] * edge_score[cut]) / np.maximum(blen, 1e-300)
        region_area = np.bincount(labels, areas, k)
        a, b = uniq // k, uniq % k
        if face_score is not None:
            level = np.bincount(labels, areas * face_score, k) / np.maximum(region_area, 1e-300)
            strength = strength - level_weight * np.maximum(level[a], level[b])
        small_region = (region_area < min_part_fraction * total) & ~(np.bincount(labels, kept, k) > 0)
        small = small_region[a] | small_region[b]
        # the weakest boundary below the threshold first (pieces of one smooth body), then a small
        # region into the neighbour it shares the longest boundary with
        if strength.min() < merge_threshold:
            i = int(np.argmin(strength))
        elif small.any():
            i = int(np.argmax(np.where(small, blen, -1.0)))
            if strength[i] >= small_part_crease:
                handles = [
                    r
                    for r in (a[i], b[i])
                    if small_region[r]
                    and _is_long(
                        labels == r, areas, centers, object_span, min_part_span, 0.1 * min_part_fraction * total
                    )
                ]
                if handles:
                    for r in handles:
                        kept |= labels == r
                    continue
        else:
            break
        labels[labels == b[i]] = a[i]
        labels = np.unique(labels, return_inverse=True)[1].astype(np.int64)
    return labels


def _is_long(
    mask: np.ndarray, areas: np.ndarray, centers: np.ndarray, object_span: float, min_span: float, min_area: float
) -> bool:
    """A region whose bounding box's diagonal (along its principal axes: the same in any frame) is at
    least ``min_span`` × the object's and whose area is at least ``min_area``."""
    return bool(
        areas[mask].sum() >= min_area
        and np.linalg.norm(parts.principal_extents(centers[mask])) >= min_span * object_span
    )
