"""Contact wrenches and grasp quality: friction cones, the exact force-closure test, Ferrari–Canny ε.

Conventions (used by every closure plugin and by verification):

* ``normals`` point out of the object; a finger pushes along ``-normal``.
* A linearized friction cone with ``m`` edges has force directions
  ``f_j = -n + μ (cos θ_j t1 + sin θ_j t2)``, θ_j = 2πj/m: unit normal component, as in GraspIt.
* The primitive wrench of edge j at point p is ``w = (f_j, (p - c) × f_j / ρ)``, with c the object's
  centre of mass and ρ the *torque scale*: the largest distance from c to the surface. Forces and
  scaled torques are then commensurable and ε does not depend on the object's size.
* A grasp is force closure iff the origin lies strictly inside the convex hull of its primitive
  wrenches (equivalently, they positively span R⁶). :func:`force_closure` decides this exactly with
  a linear program (HiGHS); :func:`epsilon_l1` is the radius of the largest ball about the origin
  inside that hull (Ferrari–Canny, L1 / "sum" metric).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linprog
from scipy.spatial import ConvexHull, QhullError

WRENCH_DIM = 6
RANK_TOLERANCE = 1e-9
LP_MARGIN_TOLERANCE = 1e-9


def tangent_frames(normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit tangents (t1, t2) per normal, with (t1, t2, n) right-handed."""
    n = _unit(np.asarray(normals, dtype=float))
    helper = np.where(np.abs(n[:, :1]) < 0.9, np.array([[1.0, 0.0, 0.0]]), np.array([[0.0, 1.0, 0.0]]))
    t1 = _unit(np.cross(helper, n))
    t2 = np.cross(n, t1)
    return t1, t2


def friction_cone_edges(normals: np.ndarray, mu: float, edges: int = 8) -> np.ndarray:
    """Force directions (n, m, 3) of linearized friction cones pushing into the object."""
    if mu <= 0:
        raise ValueError(f"friction coefficient mu must be > 0, got {mu}")
    if edges < 3:
        raise ValueError(f"a friction cone needs at least 3 edges, got {edges}")
    n = _unit(np.asarray(normals, dtype=float).reshape(-1, 3))
    t1, t2 = tangent_frames(n)
    theta = 2.0 * np.pi * np.arange(edges) / edges
    tangential = np.cos(theta)[None, :, None] * t1[:, None, :] + np.sin(theta)[None, :, None] * t2[:, None, :]
    return -n[:, None, :] + mu * tangential


def contact_wrenches(points: np.ndarray, cone_edges: np.ndarray, center: np.ndarray, torque_scale: float) -> np.ndarray:
    """Primitive wrenches (n, m, 6) of the cone edges applied at ``points``."""
    p = np.asarray(points, dtype=float).reshape(-1, 1, 3) - np.asarray(center, dtype=float).reshape(1, 1, 3)
    f = np.asarray(cone_edges, dtype=float)
    torque = np.cross(np.broadcast_to(p, f.shape), f) / float(torque_scale)
    return np.concatenate([f, torque], axis=-1)


def soft_contact_wrenches(
    points: np.ndarray,
    normals: np.ndarray,
    cone_edges: np.ndarray,
    center: np.ndarray,
    torque_scale: float,
    torsion: float,
) -> np.ndarray:
    """Primitive wrenches (n, 2m, 6) of soft-finger contacts: each cone edge (unit normal force) with a
    torsional moment ±``torsion``·n about the contact normal (``torsion`` in m: the largest torsional
    moment per unit normal force). ``torsion`` = 0 gives the point contacts twice."""
    base = contact_wrenches(points, cone_edges, center, torque_scale)  # (n, m, 6)
    n = _unit(np.asarray(normals, dtype=float).reshape(-1, 3))
    twist = np.zeros((len(n), 1, 6))
    twist[:, 0, 3:] = float(torsion) * n / float(torque_scale)
    return np.concatenate([base + twist, base - twist], axis=1)


def grasp_wrenches(
    points: np.ndarray, normals: np.ndarray, mu: float, edges: int, center: np.ndarray, torque_scale: float
) -> np.ndarray:
    """All primitive wrenches of a grasp, stacked as rows (n·m, 6)."""
    cones = friction_cone_edges(normals, mu, edges)
    return contact_wrenches(points, cones, center, torque_scale).reshape(-1, WRENCH_DIM)


def force_closure_margin(wrenches: np.ndarray) -> float:
    """The LP margin s* = max min_i λ_i over λ ≥ 0, Σλ = 1, Σλ_i w_i = 0 (0 when rank < 6).

    s* > 0 with full rank means a strictly positive combination of all wrenches is zero, which with
    rank 6 is equivalent to the origin being strictly inside their convex hull.
    """
    w = np.asarray(wrenches, dtype=float).reshape(-1, WRENCH_DIM)
    k = len(w)
    if k <= WRENCH_DIM or not np.isfinite(w).all():
        return 0.0
    sv = np.linalg.svd(w, compute_uv=False)
    if sv[-1] <= RANK_TOLERANCE * max(sv[0], 1e-300):
        return 0.0
    # variables x = (λ_1..λ_k, s); minimise -s
    c = np.zeros(k + 1)
    c[-1] = -1.0
    a_eq = np.zeros((WRENCH_DIM + 1, k + 1))
    a_eq[:WRENCH_DIM, :k] = w.T
    a_eq[WRENCH_DIM, :k] = 1.0
    b_eq = np.zeros(WRENCH_DIM + 1)
    b_eq[WRENCH_DIM] = 1.0
    a_ub = np.hstack([-np.eye(k), np.ones((k, 1))])  # s - λ_i ≤ 0
    b_ub = np.zeros(k)
    bounds = [(0.0, None)] * k + [(None, 1.0)]
    res = linprog(c, A_ub=a_ub, b_ub=b_ub, A_eq=a_eq, b_eq=b_eq, bounds=bounds, method="highs")
    if res.status != 0:
        return 0.0
    return float(max(-res.fun, 0.0))


def force_closure(wrenches: np.ndarray) -> bool:
    """Exact test: True iff the origin is strictly inside the convex hull of the wrenches."""
    return force_closure_margin(wrenches) > LP_MARGIN_TOLERANCE


def hull_quality(wrenches: np.ndarray) -> tuple[float, float]:
    """(ε, volume) of the wrench hull: Ferrari–Canny L1 ε (0 if the origin is not inside) and the
    hull's volume (GraspIt's second figure); both 0 for a flat or degenerate wrench set."""
    w = np.asarray(wrenches, dtype=float).reshape(-1, WRENCH_DIM)
    if len(w) <= WRENCH_DIM:
        return 0.0, 0.0
    try:
        hull = ConvexHull(w)
    except (QhullError, ValueError):
        return 0.0, 0.0  # not full-dimensional: no ball fits
    offsets = hull.equations[:, -1]  # facets: n·x + offset ≤ 0 inside, |n| = 1
    return float(max(0.0, -offsets.max())), float(hull.volume)


def epsilon_l1(wrenches: np.ndarray) -> float:
    """Ferrari–Canny ε (L1): distance from the origin to the nearest facet of the wrench hull; 0 if outside."""
    return hull_quality(wrenches)[0]


def may_be_force_closure(wrench_sets: np.ndarray, check_rank: bool = True) -> np.ndarray:
    """Vectorized necessary condition for stacks of wrench sets (B, K, 6): each ±e_i has a wrench
    strictly on its positive side (else e_i or −e_i separates the set from the origin) and, with
    ``check_rank``, the set has rank 6. False means certainly not force closure."""
    w = np.asarray(wrench_sets, dtype=float)
    ok = (w > 0).any(axis=1).all(axis=1) & (w < 0).any(axis=1).all(axis=1)
    if check_rank and ok.any():
        sv = np.linalg.svd(w[ok], compute_uv=False)
        ok[np.flatnonzero(ok)] = sv[:, -1] > RANK_TOLERANCE * sv[:, 0]
    return ok


def separated_from_origin(wrench_sets: np.ndarray, iterations: int = 12) -> np.ndarray:
    """(G,) True where a hyperplane provably separates the origin from a wrench set (G, K, 6).

    A few Frank–Wolfe (Gilbert) steps toward the point of conv(W) nearest the origin; when every
    wrench has x·w > 0 for the current iterate x, x is a separating direction, so the set is not
    force closure. Never True for a force-closure set (it only reports explicit separations).
    """
    w = wrench_sets
    g = len(w)
    rows = np.arange(g)
    x = w.mean(axis=1)
    separated = np.zeros(g, dtype=bool)
    for _ in range(iterations):
        dots = np.einsum("gkd,gd->gk", w, x)
        j = np.argmin(dots, axis=1)
        separated |= dots[rows, j] > 1e-12
        v = w[rows, j] - x
        vv = np.einsum("gd,gd->g", v, v)
        t = np.clip(-np.einsum("gd,gd->g", x, v) / np.maximum(vv, 1e-300), 0.0, 1.0)
        x = x + t[:, None] * v
    dots = np.einsum("gkd,gd->gk", w, x)
    return separated | (dots.min(axis=1) > 1e-12)


def _unit(v: np.ndarray) -> np.ndarray:
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    if not (norm > 0).all():
        raise ValueError("zero-length normal")
    return v / norm
