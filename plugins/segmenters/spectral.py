"""Segmenter ``spectral``: spectral clustering of the face graph (a second family, for ablations).

Faces are nodes; neighbours are linked with an affinity that falls with their angular distance
(Katz & Tal's η(1 − cos θ), with concave edges weighted more than convex ones, so cuts prefer
concave creases). The smallest eigenvectors of the normalized Laplacian embed the faces (Ng, Jordan
& Weiss); the number of parts is the largest eigengap up to ``max_parts`` (or fixed); k-means
clusters the embedding. Labels are then split into connected regions and small regions absorbed.
"""

from __future__ import annotations

import numpy as np
from pydantic import Field
from scipy.sparse import coo_matrix, diags, identity
from scipy.sparse.linalg import eigsh

from gbc_framework import PluginParams, StagePlugin, hookimpl
from gbc_framework.records import ObjectModel, Segmentation
from gbc_framework.stages import RunContext
from gbc_framework.surface import segmentation_surface

from .regions import connected_labels, merge_regions


class SpectralParams(PluginParams):
    parts: int = Field(0, ge=0, le=50)
    """number of parts; 0 chooses it by the largest eigengap"""
    max_parts: int = Field(5, ge=2, le=50)
    """upper bound when the number of parts is chosen automatically"""
    convex_weight: float = Field(0.1, gt=0.0, le=1.0)
    """η of convex edges in the angular distance (concave edges: 1)"""
    patches: int = Field(3000, ge=100, le=100_000)
    """the face graph is coarsened to about this many nodes before the eigenproblem"""
    min_part_fraction: float = Field(0.02, ge=0.0, lt=0.5)
    """parts with less than this fraction of the area join a neighbour"""


class SpectralSegmenter:
    def __init__(self, params: SpectralParams):
        self.params = params

    def segment(self, obj: ObjectModel, ctx: RunContext) -> Segmentation:
        mesh, copy_of = segmentation_surface(obj.mesh)  # a repeated face takes its first copy's label
        labels, info = spectral_labels(mesh, self.params, ctx.rng)
        return Segmentation(labels[copy_of], method="spectral", info=info)


def spectral_labels(mesh, prm: SpectralParams, rng: np.random.Generator) -> tuple[np.ndarray, dict]:
    n = len(mesh.faces)
    if n < 4:
        return np.zeros(n, dtype=np.int64), {"parts": 1}
    adj = mesh.face_adjacency
    eta = np.where(mesh.face_adjacency_convex, prm.convex_weight, 1.0)
    dist = eta * (1.0 - np.cos(mesh.face_adjacency_angles))
    scale = max(float(dist.mean()), 1e-12)
    w = np.exp(-dist / scale)
    # coarsen: faces grouped by voxel and normal octant into about `patches` nodes, so the
    # eigenproblem stays small whatever the mesh size
    patch = _patches(mesh, prm.patches) if n > prm.patches else np.arange(n)
    m = int(patch.max()) + 1
    pa, pb = patch[adj[:, 0]], patch[adj[:, 1]]
    cross = pa != pb
    affinity = coo_matrix(
        (np.r_[w[cross], w[cross]], (np.r_[pa[cross], pb[cross]], np.r_[pb[cross], pa[cross]])), shape=(m, m)
    ).tocsr()
    degree = np.asarray(affinity.sum(axis=1)).ravel()
    inv_sqrt = diags(1.0 / np.sqrt(np.maximum(degree, 1e-12)))
    lap = identity(m, format="csr") - inv_sqrt @ affinity @ inv_sqrt
    k = min(prm.max_parts if prm.parts == 0 else prm.parts, m - 2) + 1
    v0 = rng.random(m)
    values, vectors = eigsh(lap.tocsc(), k=k, sigma=-1e-2, which="LM", v0=v0, tol=1e-6, maxiter=5000)
    order = np.argsort(values)
    values, vectors = values[order], vectors[:, order]
    parts = prm.parts or int(np.argmax(np.diff(values[: prm.max_parts + 1])[1:]) + 2)
    embed = vectors[:, :parts]
    embed = embed / np.maximum(np.linalg.norm(embed, axis=1, keepdims=True), 1e-12)
    from scipy.cluster.vq import kmeans2  # here: scipy.cluster costs 20 ms of every command's start-up

    _, patch_labels = kmeans2(embed, parts, minit="++", seed=int(rng.integers(2**31)))
    labels = patch_labels[patch]
    labels = connected_labels(mesh, labels.astype(np.int64))
    labels = merge_regions(mesh, labels, np.zeros(len(mesh.face_adjacency)), prm.min_part_fraction)
    return labels, {"parts": int(labels.max()) + 1, "eigenvalues": [float(x) for x in values]}


def _patches(mesh, target: int) -> np.ndarray:
    """Faces grouped by (voxel of the centroid, octant of the normal): about ``target`` groups."""
    centers = mesh.triangles_center
    size = np.sqrt(float(mesh.area) / target)
    cell = np.floor((centers - centers.min(axis=0)) / size).astype(np.int64)
    octant = (mesh.face_normals > 0).astype(np.int64) @ np.array([1, 2, 4])
    key = np.column_stack([cell, octant])
    return np.unique(key, axis=0, return_inverse=True)[1].ravel()


@hookimpl
def gbc_segmenters():
    yield StagePlugin(
        "spectral",
        SpectralSegmenter,
        SpectralParams,
        "spectral clustering of the face graph with concavity-aware affinities (ablation)",
    )
