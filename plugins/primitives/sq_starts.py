"""Starting points of the superquadric fit: the rigid fit's PCA frames, and the tapered and bent
fits' initial parameters from slices of the points along the shape axis (and the mirrored bend)."""

from __future__ import annotations

import numpy as np

from gbc_framework.superquadric import ALPHA, E1, E2, KX, KY, K, R, T, rotation_vector

MAX_BEND = 8.0
"""Upper bound of a bent model's curvature k, per unit bounding-box diagonal (a bend radius of an
eighth of the part's size)."""
BENT_A3 = 1.2
"""Upper bound of a bent model's a3 (half its arc length) in units of the part's bounding-box
diagonal: a C-shaped handle's arc is longer than the box around it (a semicircle's half-arc is 0.7
diagonals), while straight models stay within half a diagonal (0.6)."""


RIGID = np.r_[0:5, 9:15]
TAPERED = np.r_[0:7, 9:15]
BENT = np.r_[0:5, 7:15]


def start_frames(pts: np.ndarray) -> list[np.ndarray]:
    """PCA frames with each principal axis in turn as z (right-handed rotation matrices)."""
    _, _, vt = np.linalg.svd(pts - pts.mean(axis=0), full_matrices=False)
    axes = np.zeros((3, 3))
    axes[: len(vt)] = vt
    frames = []
    for zi in range(3):
        xi, yi = [i for i in range(3) if i != zi]
        rot = np.stack([axes[xi], axes[yi], axes[zi]], axis=1)
        if np.linalg.det(rot) < 0:
            rot[:, 0] = -rot[:, 0]
        frames.append(rot)
    return frames


def rigid_start(pts: np.ndarray, rot: np.ndarray) -> np.ndarray:
    local = pts @ rot
    lo, hi = local.min(axis=0), local.max(axis=0)
    p = np.zeros(15)
    p[:3] = np.maximum((hi - lo) / 2.0, 0.005)
    p[E1] = p[E2] = 0.6
    p[T] = rot @ ((lo + hi) / 2.0)
    p[R] = rotation_vector(rot)
    return p


def _slices(local: np.ndarray, a3: float, n: int = 9) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-slice (z centre, xy centroid, xy spread) of points along the local z axis."""
    edges = np.linspace(-a3, a3, n + 1)
    idx = np.clip(np.searchsorted(edges, local[:, 2]) - 1, 0, n - 1)
    counts = np.bincount(idx, minlength=n)
    keep = counts >= 3
    zc = 0.5 * (edges[:-1] + edges[1:])
    cx = np.bincount(idx, local[:, 0], n) / np.maximum(counts, 1)
    cy = np.bincount(idx, local[:, 1], n) / np.maximum(counts, 1)
    sx = np.sqrt(np.maximum(np.bincount(idx, local[:, 0] ** 2, n) / np.maximum(counts, 1) - cx**2, 0))
    sy = np.sqrt(np.maximum(np.bincount(idx, local[:, 1] ** 2, n) / np.maximum(counts, 1) - cy**2, 0))
    return zc[keep], np.stack([cx, cy], 1)[keep], np.stack([sx, sy], 1)[keep]


BEND_STARTS = (None, 0.8, 1.6)
"""Bend angles k·a3 (rad) the bent fit starts from: the slice centroids' own estimate (None), and a
moderate and a half-circle bend in the estimated plane. The estimate alone falls short on C-shaped
handles (a parabola through the slices is flatter than the arc) and the solver then stays near a
straight model; started at 0.8 rad or more it finds the arc."""


def bend_start(rigid: np.ndarray, pts: np.ndarray, angle: float | None = None) -> np.ndarray:
    """Bending initialised from the curvature of the slice centroids along z, or (``angle``) at that
    bend angle in the plane of their curvature."""
    from gbc_framework.superquadric import rotation_matrices

    p = rigid.copy()
    rot = rotation_matrices(p[R])
    local = (pts - p[T]) @ rot
    z, cen, spread = _slices(local, p[2])
    if len(z) < 3:
        p[K] = 0.5
        return p
    coef = np.polyfit(z, cen, 2)  # (3, 2): c2, c1, c0 per coordinate
    c2 = coef[0]
    curv = 2.0 * np.linalg.norm(c2)
    p[K] = float(np.clip(curv, 0.05, 6.0))
    p[ALPHA] = float(np.arctan2(c2[1], c2[0]))
    p[T] = p[T] + rot @ np.array([coef[2, 0], coef[2, 1], 0.0])
    half_chord = p[2]
    if angle is not None:
        p[K] = float(np.clip(np.sin(angle) / half_chord, 0.05, MAX_BEND - 0.01))  # inside the bound, as a3 is
        p[2] = min(angle / p[K], BENT_A3 - 0.01)
    else:
        s = min(half_chord * p[K], 0.999)
        p[2] = min(np.arcsin(s) / p[K], BENT_A3 - 0.01)
    if len(spread):
        width = np.sqrt(2.0) * np.median(spread, axis=0)
        p[0:2] = np.clip(width, 0.005, p[0:2])
    return p


MIRROR_BELOW = 0.5
"""A bent fit whose distance is above this fraction of the rigid fit's is tried bent the other way
too (bent parts found the right way fit 5-10 times better than rigid)."""


def mirrored_bend(p: np.ndarray) -> np.ndarray:
    """The bent model ``p`` bent the other way (α + π) over the same region: its apex moved to where
    its ends were. A thick bent part fitted bent the wrong way is a local minimum of the solver."""
    from gbc_framework.superquadric import rotation_matrices

    q = p.copy()
    theta = p[K] * p[2]
    sagitta = (1.0 - np.cos(theta)) / max(p[K], 1e-9)
    direction = rotation_matrices(p[R]) @ np.array([np.cos(p[ALPHA]), np.sin(p[ALPHA]), 0.0])
    q[ALPHA] = (p[ALPHA] + 2 * np.pi) % (2 * np.pi) - np.pi  # α + π, wrapped to [-π, π)
    q[T] = p[T] + sagitta * direction
    return q


def axis_as_z(p: np.ndarray, axis: int) -> np.ndarray:
    """The same rigid model with its ``axis`` (0: x, 1: y) renamed z by a cyclic permutation of the
    frame and semi-axes (ε1, ε2 kept): a start for deformations along that axis."""
    from gbc_framework.superquadric import rotation_matrices

    order = [1, 2, 0] if axis == 0 else [2, 0, 1]
    q = p.copy()
    q[:3] = p[order]
    q[R] = rotation_vector(rotation_matrices(p[R])[:, order])
    return q


def taper_start(rigid: np.ndarray, pts: np.ndarray) -> np.ndarray:
    from gbc_framework.superquadric import rotation_matrices

    p = rigid.copy()
    local = (pts - p[T]) @ rotation_matrices(p[R])
    z, _, spread = _slices(local, p[2])
    if len(z) >= 3:
        for i, ki in ((0, KX), (1, KY)):
            slope, w0 = np.polyfit(z, spread[:, i], 1)
            if w0 > 1e-6:
                p[ki] = float(np.clip(slope * p[2] / w0, -0.9, 0.9))
    return p
