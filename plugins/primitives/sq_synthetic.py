"""Random superquadric parts of each of the 7 classes, with noise and partial views, for tests and
benchmarks of the fitter (ground truth known by construction)."""

from __future__ import annotations

import numpy as np

from gbc_framework.records import PRIMITIVE_KINDS
from gbc_framework.superquadric import ALPHA, E1, E2, KX, KY, K, R, T, sample_model_surface

BASE = {"box": (0.1, 0.3, 0.1, 0.3), "cylinder": (0.1, 0.3, 0.85, 1.0), "sphere": (0.85, 1.0, 0.85, 1.0)}


def random_model(kind: str, rng: np.random.Generator) -> np.ndarray:
    """Parameters (15,) of a random model of class ``kind`` (metres)."""
    if kind not in PRIMITIVE_KINDS:
        raise ValueError(f"unknown kind {kind!r}")
    deform, _, base = kind.rpartition("_")
    e1lo, e1hi, e2lo, e2hi = BASE[base]
    p = np.zeros(15)
    p[E1] = rng.uniform(e1lo, e1hi)
    p[E2] = rng.uniform(e2lo, e2hi)
    if base == "cylinder":
        r = rng.uniform(0.01, 0.04)
        p[0] = r
        p[1] = r * rng.uniform(0.85, 1.0)
        p[2] = rng.uniform(0.015, 0.1)
    elif base == "sphere":
        p[:3] = rng.uniform(0.015, 0.06, 3)
    else:
        p[:3] = rng.uniform(0.01, 0.06, 3)
    if deform:
        p[2] = max(p[2], 2.0 * max(p[0], p[1]), 0.03)  # an elongated part, so the deformation shows
    if deform == "tapered":
        mag = rng.uniform(0.4, 0.8) * rng.choice([-1.0, 1.0])
        p[KX] = mag
        p[KY] = mag if base == "cylinder" else mag * rng.uniform(0.5, 1.0)
    elif deform == "bent":
        angle = rng.uniform(0.5, 1.2)  # k·a3: half the total bend angle (rad)
        p[K] = angle / p[2]
        p[ALPHA] = rng.uniform(-np.pi, np.pi)
        p[0] = min(p[0], 0.6 / p[K])
        p[1] = min(p[1], 0.6 / p[K])
    p[T] = rng.uniform(-0.2, 0.2, 3)
    axis = rng.normal(size=3)
    p[R] = axis / np.linalg.norm(axis) * rng.uniform(0, np.pi)
    return p


def synthetic_points(
    p: np.ndarray, count: int, rng: np.random.Generator, noise: float = 0.0, visible: float = 1.0
) -> np.ndarray:
    """Surface points of model ``p``: Gaussian noise of σ = ``noise`` × bbox diagonal, and a
    partial view keeping the fraction ``visible`` of the points on one side of a random plane."""
    n_draw = int(np.ceil(count / visible)) if visible < 1.0 else count
    pts, _ = sample_model_surface(p, n_draw, rng)
    if visible < 1.0:
        d = rng.normal(size=3)
        order = np.argsort(-(pts @ d))
        pts = pts[order[:count]]
    if noise > 0:
        diag = np.linalg.norm(pts.max(axis=0) - pts.min(axis=0))
        pts = pts + rng.normal(scale=noise * diag, size=pts.shape)
    return pts
