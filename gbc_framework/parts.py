"""Turn a segmentation into Part records (faces, area, centroid, principal extents)."""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from .records import ObjectModel, Part, Segmentation


def check_segmentation(obj: ObjectModel, seg: Segmentation) -> Segmentation:
    """Verify one label per input face; relabel to 0..k-1 in order of first appearance."""
    labels = seg.face_labels
    if labels.shape != (obj.face_count,):
        raise ValueError(
            f"segmenter returned {labels.shape[0] if labels.ndim else 0} labels for {obj.face_count} faces"
        )
    if labels.min() < 0:
        raise ValueError("segmenter returned a negative label")
    _, first, inverse = np.unique(labels, return_index=True, return_inverse=True)
    order = np.argsort(np.argsort(first))
    relabelled = order[inverse]
    if np.array_equal(relabelled, labels):
        return seg
    return Segmentation(relabelled, seg.method, dict(seg.info))


def connected_labels(face_adjacency: np.ndarray, face_count: int, labels: np.ndarray) -> np.ndarray:
    """Split every label into its connected sets of faces (adjacent = sharing an edge), relabelled 0..k−1."""
    labels = np.asarray(labels, dtype=np.int64)
    a, b = face_adjacency[:, 0], face_adjacency[:, 1]
    same = labels[a] == labels[b]
    graph = coo_matrix((np.ones(int(same.sum())), (a[same], b[same])), shape=(face_count, face_count))
    return connected_components(graph, directed=False)[1].astype(np.int64)


def principal_extents(points: np.ndarray) -> np.ndarray:
    """Side lengths of the box aligned with the points' principal axes, largest first."""
    centred = points - points.mean(axis=0)
    if len(points) < 2:
        return np.zeros(3)
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    proj = centred @ vt.T
    ext = np.zeros(3)
    ext[: proj.shape[1]] = proj.max(axis=0) - proj.min(axis=0)
    return np.sort(ext)[::-1]


def principal_frame(centred: np.ndarray) -> np.ndarray:
    """A rotation whose columns are the (centred) points' principal axes, largest spread first, each
    signed so that the points' third moment along it is positive: a frame that turns with them."""
    axes = np.eye(3)
    if len(centred) >= 2:
        _, _, vt = np.linalg.svd(centred, full_matrices=False)
        axes[: len(vt)] = vt
    return _signed_frame(axes, ((centred @ axes.T) ** 3).sum(axis=0))


def _signed_frame(axes: np.ndarray, skew: np.ndarray) -> np.ndarray:
    """Rows ``axes`` turned to positive ``skew`` (third moments along them), made right-handed, as columns."""
    axes = axes.copy()
    axes[skew < 0] *= -1.0
    if np.linalg.det(axes) < 0:
        axes[2] *= -1.0
    return axes.T


def surface_frame(mesh) -> np.ndarray:
    """The principal frame (:func:`principal_frame`) of a mesh's surface, each face weighted by its area:
    it turns with the object and hardly moves with its tessellation. Fits made in it do not depend on
    the file's frame, and match the file's for a model drawn along its own axes."""
    area = np.asarray(mesh.area_faces, dtype=float)
    centres = np.asarray(mesh.triangles_center, dtype=float)
    total = float(area.sum())
    if not total > 0 or len(centres) < 2:
        return np.eye(3)
    w = area / total
    centred = centres - w @ centres
    _, vectors = np.linalg.eigh((centred * w[:, None]).T @ centred)
    axes = vectors[:, ::-1].T  # rows: largest spread first
    return _signed_frame(axes, (w[:, None] * (centred @ axes.T) ** 3).sum(axis=0))


def parts_from_segmentation(obj: ObjectModel, seg: Segmentation) -> tuple[Part, ...]:
    """One Part per label, ordered by label."""
    labels = seg.face_labels
    areas = obj.mesh.area_faces
    centers = obj.mesh.triangles_center
    order = np.argsort(labels, kind="stable")
    bounds = np.flatnonzero(np.diff(labels[order])) + 1
    parts = []
    for group in np.split(order, bounds):
        label = int(labels[group[0]])
        a = areas[group]
        total = float(a.sum())
        centroid = (centers[group] * a[:, None]).sum(axis=0) / total if total > 0 else centers[group].mean(axis=0)
        verts = obj.mesh.vertices[np.unique(obj.mesh.faces[group])]
        parts.append(Part(label=label, face_ids=group, area=total, centroid=centroid, extents=principal_extents(verts)))
    return tuple(parts)
