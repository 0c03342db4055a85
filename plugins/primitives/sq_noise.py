"""Noise of a scanned point set, estimated from local planes, and smoothing of noisy subsets before a fit."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree


def local_planes(query: np.ndarray, cloud: np.ndarray, tree: cKDTree, k: int) -> tuple[np.ndarray, np.ndarray]:
    """For each query point: the normal of the plane through its k nearest cloud points and the
    point's signed offset from that plane."""
    _, nb = tree.query(query, k=min(k, len(cloud)))
    nbr = cloud[nb]  # (Q, k, 3)
    mean = nbr.mean(axis=1)
    centred = nbr - mean[:, None, :]
    cov = np.einsum("nki,nkj->nij", centred, centred)
    normal = np.linalg.eigh(cov)[1][:, :, 0]
    return normal, np.einsum("ni,ni->n", query - mean, normal)


def estimate_noise(sub: np.ndarray, cloud: np.ndarray, tree: cKDTree, k: int = 20) -> float:
    """Scanner noise σ (units of the bbox diagonal): median over the query points of the residual
    RMS of a local quadric fit to their k nearest neighbours. A quadric absorbs the surface's own
    curvature, so sparse clean samples of a curved part do not look noisy."""
    k = min(k, len(cloud))
    _, nb = tree.query(sub, k=k)
    nbr = cloud[nb]
    centred = nbr - nbr.mean(axis=1, keepdims=True)
    frames = np.linalg.eigh(np.einsum("nki,nkj->nij", centred, centred))[1]  # columns: normal first
    local = np.einsum("nki,nij->nkj", centred, frames)
    h, u, v = local[..., 0], local[..., 1], local[..., 2]
    design = np.stack([u * u, u * v, v * v, u, v, np.ones_like(u)], axis=-1)  # (Q, k, 6)
    gram = np.einsum("nki,nkj->nij", design, design) + 1e-12 * np.eye(6)
    coef = np.linalg.solve(gram, np.einsum("nki,nk->ni", design, h)[..., None])[..., 0]
    resid = h - np.einsum("nki,ni->nk", design, coef)
    rms = np.sqrt((resid**2).sum(axis=1) / max(k - 6, 1))
    return float(np.median(rms))


def denoise_subset(cloud: np.ndarray, pick, tree: cKDTree, k: int = 32) -> np.ndarray:
    """Denoise the fit points only: each is projected on the plane of its k nearest cloud points."""
    sub = cloud[pick]
    normal, offset = local_planes(sub, cloud, tree, k)
    return sub - offset[:, None] * normal
