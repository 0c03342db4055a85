"""Merging of adjacent segments that one superellipsoid fits nearly as well as it fits each of them.

Concavity alone cuts a long part of a noisy scan wherever ripples look like creases (a screwdriver's
shaft came out in four pieces); a cut between pieces that a single primitive explains is undone.
Two segments merge when the superellipsoid fitted to their union lies within ``tolerance`` (mean
distance, m) of its points and within ``ratio`` × the pieces' own mean distance (area-weighted,
at least NOISE_FLOOR × ``tolerance``): a body and its handle, or two coaxial cylinders of different
radii, fail one test or the other. A piece is also absorbed by its larger neighbour when their union
is fitted no worse than the larger piece alone (within ABSORB_LIMIT × ``tolerance``): a fluted
handle's side patch. Fits are rigid (no tapering or bending): three times faster, and a bent part's
pieces are left apart rather than risk merging a handle into its body.
"""

from __future__ import annotations

import numpy as np

from gbc_framework.parts import surface_frame
from gbc_plugins.primitives.sq_fit import FitOptions, fit_superquadric
from gbc_plugins.primitives.sq_record import SQFit
from gbc_plugins.primitives.superquadric import face_points

NOISE_FLOOR = 0.3
"""The pieces' own mean distance counts as at least this fraction of the tolerance: near-perfect
fits (a clean CAD cylinder's slices, a scanned shaft's 30 mm pieces fitted to 0.25 mm) make any
ratio meaningless, so a union fitted within ``ratio`` × this of the tolerance is one part."""
ABSORB_LIMIT = 2.0
"""A larger piece fitted worse than the tolerance (a fluted or knurled handle) absorbs a neighbour
only when its own fit is within this many tolerances (beyond, it is not one primitive)."""
MAX_POINTS = 2000
"""Points of a segment used for a fit (a fixed random subset of its vertices above this)."""
SMOOTHED_MIN_POINTS = 1000
"""Segments with fewer points are fitted as they are, never smoothed: on sparse points (a CAD
model's) the local quadrics of the noise estimate cannot follow the surface's curvature, so clean
pieces look noisy, and a fit to smoothed points, measured on the real ones, refuses their union."""
FIT_CHECK_OPTIONS = FitOptions(deformable=False, denoise_min_points=SMOOTHED_MIN_POINTS)
"""The fit check's fits: rigid, and smoothed only when a segment has points enough to tell noise."""


def fitted_segment(
    mesh, faces: np.ndarray, options: FitOptions, frame: np.ndarray | None = None
) -> tuple[SQFit, np.ndarray] | None:
    """The superquadric fitted to a segment's points (a fixed subset of MAX_POINTS at most), along
    ``frame`` (default: the mesh's :func:`.surface_frame`), and those points; None when they define
    no solid (too few, planar)."""
    pts = face_points(mesh, faces, MAX_POINTS, np.random.default_rng(0))
    frame = surface_frame(mesh) if frame is None else frame
    try:
        return fit_superquadric(pts, options, np.random.default_rng(0), frame=frame), pts
    except (ValueError, np.linalg.LinAlgError, FloatingPointError):
        return None


def fit_distance(mesh, faces: np.ndarray, options: FitOptions, frame: np.ndarray | None = None) -> float:
    """Mean radial distance (m) from the segment's points to the superquadric fitted to them
    (:func:`fitted_segment`); inf when they define no solid (too few, planar)."""
    result = fitted_segment(mesh, faces, options, frame)
    return float("inf") if result is None else float(result[0].mean_distance)


def merge_by_fit(
    mesh,
    labels: np.ndarray,
    tolerance: float,
    ratio: float,
    options: FitOptions | None = None,
    kept_fraction: float = 0.0,
) -> tuple[np.ndarray, int]:
    """Greedy merging, best-fitting union first; returns the labels (0..k−1) and the merge count.

    Segments under ``kept_fraction`` of the area never merge. The region merging already absorbed
    every small segment but thin handles behind a strong crease, and a union's fit hardly sees such a
    handle (a bucket's wire handle merged into its body). What else is that small is a crumb left
    where labels of a resampled copy came back to the input faces.
    Every label must be one connected set of faces (the union of two adjacent ones then is too)."""
    options = options or FIT_CHECK_OPTIONS
    labels = np.asarray(labels, dtype=np.int64).copy()
    adj = mesh.face_adjacency
    areas = mesh.area_faces
    frame = surface_frame(mesh)
    own: dict[int, float] = {}
    union: dict[tuple[int, int], float] = {}
    merges = 0
    while True:
        la, lb = labels[adj[:, 0]], labels[adj[:, 1]]
        cut = la != lb
        if not cut.any():
            break
        pairs = np.unique(np.stack([np.minimum(la[cut], lb[cut]), np.maximum(la[cut], lb[cut])], axis=1), axis=0)
        region_area = np.bincount(labels, areas)
        small = region_area < kept_fraction * region_area.sum()
        best, best_d = None, np.inf
        for a, b in pairs.tolist():
            if small[a] or small[b]:
                continue
            for r in (a, b):
                if r not in own:
                    own[r] = fit_distance(mesh, np.flatnonzero(labels == r), options, frame)
            if not (np.isfinite(own[a]) and np.isfinite(own[b])):  # a piece without a solid
                continue
            wa, wb = region_area[a], region_area[b]
            pieces = (wa * own[a] + wb * own[b]) / (wa + wb)
            larger = own[a] if wa >= wb else own[b]
            if not (pieces <= tolerance or larger <= ABSORB_LIMIT * tolerance):  # neither test can pass
                continue
            if (a, b) not in union:
                union[(a, b)] = fit_distance(mesh, np.flatnonzero((labels == a) | (labels == b)), options, frame)
            d = union[(a, b)]
            fits = d <= tolerance or (d <= larger and larger <= ABSORB_LIMIT * tolerance)
            if fits and d <= ratio * max(pieces, NOISE_FLOOR * tolerance) and d < best_d:
                best, best_d = (a, b), d
        if best is None:
            break
        a, b = best
        labels[labels == b] = a
        merges += 1
        own.pop(a, None)
        own.pop(b, None)
        union = {k: v for k, v in union.items() if a not in k and b not in k}
    return np.unique(labels, return_inverse=True)[1].astype(np.int64), merges
