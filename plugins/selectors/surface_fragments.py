"""Parts that are pieces of a neighbour's surface: the ranker passes them over.

Noise and coarse meshes make creases everywhere, so a patch of a mug's wall can come out as a part
of its own, small and thin and behind a strong crease, and then score like a handle. Such a patch
lies on the superellipsoid fitted to the larger part it shares most boundary with; a handle, a bail,
a knob or a neck stands off it. A part is a surface fragment when its points' mean distance to that
neighbour's model is within FRAGMENT_RATIO × the neighbour's own points' mean distance (at least
NOISE_FLOOR × FRAGMENT_TOLERANCE × the object's radius). The fits are the segmenter's fit check's.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from gbc_framework.parts import surface_frame
from gbc_framework.surface import edge_adjacency
from gbc_plugins.primitives.sq_fit import radial_distance
from gbc_plugins.primitives.superquadric import face_points
from gbc_plugins.segmenters.curvature_fields import object_radius
from gbc_plugins.segmenters.fit_merge import FIT_CHECK_OPTIONS, MAX_POINTS, NOISE_FLOOR, fitted_segment

FRAGMENT_RATIO = 2.5
"""How much farther from the neighbour's model than its own points a fragment's points may lie
(the segmenter's ``fit_merge_ratio``)."""
FRAGMENT_TOLERANCE = 0.03
"""The segmenter's fit-check tolerance (``fit_merge``), a fraction of the object's radius: the
neighbour's own distance counts as at least NOISE_FLOOR of it, as in the fit check."""


def _model(mesh, faces: np.ndarray, frame: np.ndarray) -> tuple[np.ndarray, float] | None:
    """The fit check's superellipsoid of these faces (along ``frame``) and its points' mean radial
    distance (m); None when the points define no solid."""
    result = fitted_segment(mesh, faces, FIT_CHECK_OPTIONS, frame)
    if result is None:
        return None
    fit, pts = result
    return fit.params, float(radial_distance(fit.params, pts).mean())


def surface_fragments(mesh, face_labels: np.ndarray, candidates: Sequence[int]) -> dict[int, int]:
    """{part label: the larger neighbour on whose model it lies} for the ``candidates`` that are
    surface fragments. Parts sharing no edge with a larger part (separate pieces) are never one."""
    labels = np.asarray(face_labels, dtype=np.int64)
    areas = np.bincount(labels, mesh.area_faces)
    if len(areas) < 2 or len(candidates) < 2:
        return {}
    adj, edges = edge_adjacency(mesh.faces)  # CAD meshes join pieces along non-manifold edges too
    la, lb = labels[adj[:, 0]], labels[adj[:, 1]]
    cut = la != lb  # the parts' boundaries
    la, lb, edges = la[cut], lb[cut], edges[cut]
    length = np.linalg.norm(mesh.vertices[edges[:, 0]] - mesh.vertices[edges[:, 1]], axis=1)
    floor = NOISE_FLOOR * FRAGMENT_TOLERANCE * object_radius(mesh)
    frame = surface_frame(mesh)
    models: dict[int, tuple[np.ndarray, float] | None] = {}
    out: dict[int, int] = {}
    for part in candidates:
        mine = (la == part) | (lb == part)
        other = np.where(la[mine] == part, lb[mine], la[mine])
        shared = np.bincount(other, length[mine], minlength=len(areas))
        shared[areas <= areas[part]] = 0.0  # only a larger neighbour
        if shared.max() <= 0.0:
            continue
        neighbour = int(np.argmax(shared))
        if neighbour not in models:
            models[neighbour] = _model(mesh, np.flatnonzero(labels == neighbour), frame)
        if models[neighbour] is None:
            continue
        params, own = models[neighbour]
        pts = face_points(mesh, np.flatnonzero(labels == part), MAX_POINTS, np.random.default_rng(0))
        if radial_distance(params, pts).mean() <= FRAGMENT_RATIO * max(own, floor):
            out[int(part)] = neighbour
    return out
