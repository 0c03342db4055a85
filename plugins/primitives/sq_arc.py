"""A tube along a circular arc (a C-shaped handle) fitted directly, and the two-sided distance that
tells it from the plate a superquadric fit settles on: the radial distance amplifies a long, thin
model's lateral misfit, so a disc through the C scores better than the tube that the C is."""

from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares
from scipy.spatial import cKDTree

from gbc_framework.superquadric import ALPHA, E1, E2, K, R, T, canonical_surface, from_canonical, rotation_vector

from .sq_starts import BENT_A3, MAX_BEND

ARC_E1 = 0.2
"""Profile squareness of the arc tube: a cylinder's flat ends."""
MIN_ARC_SPAN = 0.6
"""Arcs spanning less (rad) are straight enough for the rigid and bent fits."""


def arc_tube_start(q: np.ndarray) -> np.ndarray | None:
    """Bent-cylinder parameters (normalised frame) of the circular-arc tube that best fits ``q``
    in its principal plane (a torus section by least squares), or None when the points do not
    follow an arc: a span under MIN_ARC_SPAN, or a curvature or arc length out of the fit's bounds."""
    centre = q.mean(axis=0)
    _, _, vt = np.linalg.svd(q - centre, full_matrices=False)
    u, v, n = vt
    d = q - centre
    x, y, h = d @ u, d @ v, d @ n

    def residual(s: np.ndarray) -> np.ndarray:
        cx, cy, ch, radius, tube = s
        return np.hypot(np.hypot(x - cx, y - cy) - radius, h - ch) - tube

    # start: the algebraic circle through the in-plane points
    a = np.column_stack([x, y, np.ones_like(x)])
    (bx, by, c0), *_ = np.linalg.lstsq(a, x**2 + y**2, rcond=None)
    cx, cy = bx / 2.0, by / 2.0
    radius = float(np.sqrt(max(c0 + cx**2 + cy**2, 1e-6)))
    fit = least_squares(residual, [cx, cy, 0.0, radius, 0.05 * radius], loss="soft_l1", f_scale=0.02, max_nfev=200)
    cx, cy, ch, radius, tube = fit.x
    radius, tube = abs(float(radius)), abs(float(tube))
    phi = np.sort(np.arctan2(y - cy, x - cx))
    gaps = np.diff(np.r_[phi, phi[0] + 2.0 * np.pi])
    widest = int(np.argmax(gaps))
    span = 2.0 * np.pi - float(gaps[widest])
    if span < MIN_ARC_SPAN or radius <= 1.0 / MAX_BEND or radius * span / 2.0 >= BENT_A3 or tube >= radius:
        return None
    mid = float(phi[(widest + 1) % len(phi)]) + span / 2.0
    outward = np.cos(mid) * u + np.sin(mid) * v
    tangent = -np.sin(mid) * u + np.cos(mid) * v
    x_axis = -outward  # the model bends towards +x: the arc's centre
    rotation = np.stack([x_axis, np.cross(tangent, x_axis), tangent], axis=1)
    p = np.zeros(15)
    p[0] = p[1] = max(tube, 0.005)
    p[2] = radius * span / 2.0
    p[E1], p[E2] = ARC_E1, 1.0
    p[K], p[ALPHA] = 1.0 / radius, 0.0
    p[T] = centre + cx * u + cy * v + ch * n + radius * outward
    p[R] = rotation_vector(rotation)
    return p


def surface_distances(p: np.ndarray, q: np.ndarray) -> tuple[float, float]:
    """Mean distance from the points to the model's surface grid, and from the grid to the points.
    Their mean is the two-sided distance that makes a model with surface where there are no points
    (a disc over a C's opening) pay; the first alone is the tube's fit error, which the radial
    distance misjudges."""
    grid, _ = canonical_surface(p, 40, 64)
    surface = from_canonical(grid, p)
    return float(cKDTree(surface).query(q)[0].mean()), float(cKDTree(q).query(surface)[0].mean())
