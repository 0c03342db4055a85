"""The residuals the superquadric fit minimises: Solina–Bajcsy's √(a1a2a3)(F^ε1 − 1) or the radial
distance per point, and, when asked, a cost for semi-axes that reach past the points."""

from __future__ import annotations

import numpy as np

from gbc_framework.superquadric import E1, log_inside_outside, to_canonical

MAX_LOG_RESIDUAL = 300.0
"""Cap of e1·log F in the implicit cost: a point that far out only needs a huge residual, and its
square and finite differences stay finite (at 700 they overflowed, and the solver saw inf)."""


def residuals(
    pb: np.ndarray, pts: np.ndarray, cost: str, bent: bool = True, tapered: bool = True, overreach_weight: float = 0.0
) -> np.ndarray:
    """(..., N) per point (and 6 more with ``overreach_weight``) for models ``pb`` (..., 15); the
    leading axes let one call evaluate every finite-difference step of the Jacobian."""
    can = to_canonical(pts, pb, bent, tapered)
    log_f = np.minimum(log_inside_outside(can, pb), 700.0)
    e1 = pb[..., E1][..., None]
    if cost == "radial":
        per_point = np.linalg.norm(can, axis=-1) * (1.0 - np.exp(-0.5 * e1 * log_f))
    else:
        vol = np.sqrt(np.prod(pb[..., :3], axis=-1))[..., None]
        per_point = vol * np.expm1(np.minimum(e1 * log_f, MAX_LOG_RESIDUAL))
    if overreach_weight <= 0:
        return per_point
    return np.concatenate([per_point, overreach_weight * np.sqrt(pts.shape[0]) * overreach(pb, can)], axis=-1)


OVERREACH_SLACK = 1.1
"""A semi-axis may reach this far past the farthest point on either side before it costs: sparse
points seldom lie exactly on a model's extremes."""


def overreach(pb: np.ndarray, can: np.ndarray) -> np.ndarray:
    """(..., 6): how far each semi-axis reaches past the points (canonical coordinates ``can``) on
    its + and − sides, beyond OVERREACH_SLACK. A sheet's points otherwise fit one face of a far
    larger model (a knife blade as a box as wide as it is long)."""
    reach = np.concatenate([np.max(can, axis=-2), -np.min(can, axis=-2)], axis=-1)
    return np.maximum(np.concatenate([pb[..., :3]] * 2, axis=-1) - OVERREACH_SLACK * reach, 0.0)
