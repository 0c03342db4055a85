"""Pair features for the grasp-part selector (documented in the README, version FEATURE_VERSION).

A part is described by its class and its semi-axes s1 ≥ s2 ≥ s3 (m). For a pair (A, B), with D the
larger of the two parts' longest semi-axes:

* per part: one-hot of the 7 classes (all zero for ``unknown``), s1/D, s2/D, s3/D, log(s1/s3)
  (elongation), log(s2/s3) (flatness);
* between the parts: log(V_A/V_B) with V = s1·s2·s3 (volume ratio), log(s1_A/s1_B) (length ratio),
  log(s3_A/s3_B) (thickness ratio);
* where each part sits (version 2): for the centroid c_A of A's surface, the log radial ratio of
  c_A in B's fitted superquadric, ½·ε1·log F_B(c_A) (negative inside, positive outside; clipped to
  ±3), and the same for B in A. A handle's centroid lies outside the body; a rim's, like a lid's
  ring, lies inside it, although both are thin bent parts.

* along which axis (version 3): |cos| of the angle between the other part's symmetry axis and
  the line from its centre to this part's centroid, for A in B and B in A: a neck sits on the
  body's axis (≈ 1), a handle beside it (≈ 0), even when both are fitted as plain cylinders.
  The symmetry axis (:func:`symmetry_axes`) is z for cylinders and deformed models (z by
  construction); a box's or ellipsoid's fitted z may be any of its axes, so its symmetry axis is
  the one its semi-axis sets apart (version 5): the longest for rod-shaped or prolate ones (a
  screwdriver's handle fitted as a box with its length along x; a cup's body fitted as a
  40 × 61 × 41 mm ellipsoid), the shortest for flat ones (a plate's normal).

Only ratios and angles enter, so the features do not depend on the object's scale or pose.
"""

from __future__ import annotations

import numpy as np

from gbc_framework.records import PRIMITIVE_KINDS

FEATURE_VERSION = 5
PART_FEATURES = len(PRIMITIVE_KINDS) + 5
PAIR_FEATURES = 2 * PART_FEATURES + 7
KIND_INDEX = {k: i for i, k in enumerate(PRIMITIVE_KINDS)}


def one_hot(kinds: np.ndarray) -> np.ndarray:
    """(N, 7) one-hot rows; ``unknown`` (or any other kind) gives a zero row."""
    out = np.zeros((len(kinds), len(PRIMITIVE_KINDS)))
    idx = np.array([KIND_INDEX.get(str(k), -1) for k in kinds], dtype=int)
    ok = idx >= 0
    out[np.flatnonzero(ok), idx[ok]] = 1.0
    return out


def radial_position(centroids: np.ndarray, params: np.ndarray) -> np.ndarray:
    """½·ε1·log F of each centroid (N, 3) in the matching model (N, 15), clipped to ±3; NaN rows
    of ``params`` (no fitted model) give 0."""
    from gbc_framework.superquadric import log_inside_outside, to_canonical

    c = np.asarray(centroids, dtype=float).reshape(-1, 1, 3)
    p = np.asarray(params, dtype=float).reshape(-1, 15)
    ok = np.isfinite(p).all(axis=1) & (p[:, :3] > 0).all(axis=1)
    out = np.zeros(len(p))
    if ok.any():
        q = p[ok]
        with np.errstate(invalid="ignore", divide="ignore"):
            log_f = log_inside_outside(to_canonical(c[ok], q), q)[:, 0]
        v = 0.5 * q[:, 3] * log_f
        out[ok] = np.where(np.isfinite(v), np.clip(v, -3.0, 3.0), 0.0)  # beyond a bend's fold: no answer
    return out


ROD = 1.5
"""A box or ellipsoid is rod-shaped when its longest semi-axis is at least this many times the next."""


def symmetry_axes(params: np.ndarray) -> np.ndarray:
    """Unit symmetry axis of each model (N, 15) → (N, 3), in object coordinates: z for tapered or
    bent models and for cylinders (round cross-section, flat profile: z by construction); for boxes
    and ellipsoids the axis whose semi-axis differs most from the other two, in ratio: the longest
    when rod-shaped (ROD) or prolate (s1/s2 ≥ s2/s3), else the shortest. Which of two near-equal
    semi-axes a fit calls z is arbitrary (it changed with the fitter's seed); this choice is not."""
    from gbc_framework.superquadric import E1, E2, KX, KY, A, K, R, rotation_matrices
    from gbc_plugins.primitives.sq_fit import ROUND  # the fitter's class cut

    p = np.asarray(params, dtype=float).reshape(-1, 15)
    rot = rotation_matrices(p[:, R])
    a = p[:, A]
    longest, shortest = np.argmax(a, axis=1), np.argmin(a, axis=1)
    s3, s2, s1 = np.sort(a, axis=1).T
    lengthwise = (s1 >= ROD * s2) | (s1 * s3 >= s2 * s2)  # rod-shaped, or s1/s2 ≥ s2/s3
    deformed = (np.abs(p[:, KX]) + np.abs(p[:, KY]) > 0) | (p[:, K] > 0)
    cylinder = (p[:, E2] >= ROUND) & (p[:, E1] < ROUND)
    pick = np.where(deformed | cylinder, 2, np.where(lengthwise, longest, shortest))
    return rot[np.arange(len(p)), :, pick]


def axial_position(centroids: np.ndarray, params: np.ndarray) -> np.ndarray:
    """|cos| of the angle between each model's symmetry axis and the line from its centre to the
    centroid (N,); NaN rows of ``params`` or a centroid at the centre give 0."""
    c = np.asarray(centroids, dtype=float).reshape(-1, 3)
    p = np.asarray(params, dtype=float).reshape(-1, 15)
    ok = np.isfinite(p).all(axis=1)
    out = np.zeros(len(p))
    if ok.any():
        axis = symmetry_axes(p[ok])
        d = c[ok] - p[ok, 9:12]
        n = np.linalg.norm(d, axis=1)
        out[ok] = np.where(n > 1e-12, np.abs(np.einsum("ij,ij->i", d, axis)) / np.maximum(n, 1e-12), 0.0)
    return out


def position_features(centroids_a, params_a, centroids_b, params_b) -> tuple[np.ndarray, ...]:
    """The four position features of pairs: radial and axial position of A in B, then of B in A."""
    return (
        radial_position(centroids_a, params_b),
        radial_position(centroids_b, params_a),
        axial_position(centroids_a, params_b),
        axial_position(centroids_b, params_a),
    )


def pair_features(kind_a, sizes_a, kind_b, sizes_b, rel_ab=None, rel_ba=None, ax_ab=None, ax_ba=None) -> np.ndarray:
    """(N, PAIR_FEATURES) features of N pairs; sizes are (N, 3) semi-axes in any order; ``rel_ab``
    is A's centroid position in B (:func:`radial_position`), 0 when unknown."""
    sa = np.sort(np.maximum(np.asarray(sizes_a, dtype=float).reshape(-1, 3), 1e-6), axis=1)[:, ::-1]
    sb = np.sort(np.maximum(np.asarray(sizes_b, dtype=float).reshape(-1, 3), 1e-6), axis=1)[:, ::-1]
    d = np.maximum(sa[:, :1], sb[:, :1])

    def part(kinds, s):
        return np.hstack(
            [one_hot(np.asarray(kinds).reshape(-1)), s / d, np.log(s[:, :1] / s[:, 2:]), np.log(s[:, 1:2] / s[:, 2:])]
        )

    va, vb = sa.prod(axis=1, keepdims=True), sb.prod(axis=1, keepdims=True)
    between = np.hstack([np.log(va / vb), np.log(sa[:, :1] / sb[:, :1]), np.log(sa[:, 2:] / sb[:, 2:])])
    n = len(sa)
    rab = np.zeros(n) if rel_ab is None else np.asarray(rel_ab, dtype=float).reshape(n)
    rba = np.zeros(n) if rel_ba is None else np.asarray(rel_ba, dtype=float).reshape(n)
    aab = np.zeros(n) if ax_ab is None else np.asarray(ax_ab, dtype=float).reshape(n)
    aba = np.zeros(n) if ax_ba is None else np.asarray(ax_ba, dtype=float).reshape(n)
    return np.hstack(
        [part(kind_a, sa), part(kind_b, sb), between, rab[:, None], rba[:, None], aab[:, None], aba[:, None]]
    )
