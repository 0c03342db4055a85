"""Segmenter ``curvature``: parts split at deep concavities (the minima rule), after Chen & Georganas.

1. Fields: multi-ring concaveness and Gaussian curvature (``curvature_fields``); the boundary score
   of a vertex is its concaveness where the ring's Gaussian curvature is negative (a saddle-shaped
   concave crease, as where a handle meets a body) and a fraction of it elsewhere (the inside of a
   bowl is concave everywhere but is not a boundary).
2. Boundary closing: seed regions are the connected sets of faces with a low score; every other
   face joins the seed nearest to it in a concavity-weighted geodesic metric (multi-source
   Dijkstra on the face graph): paths that cross a concave crease pay for it, so the partition
   lines fall on the creases and always enclose each part, even where a crease has a gap.
3. Clean-up: adjacent regions whose shared boundary is weak on average are merged, regions below a
   fraction of the area join the neighbour they share most boundary with, and every label is one
   connected set of faces.

All thresholds are dimensionless (curvature × object radius, areas as fractions), so the defaults
hold from a 600-vertex CAD spoon to a 200k-vertex scan.
"""
from __future__ import annotations

import numpy as np
import trimesh
from pydantic import Field
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components, dijkstra

from gbc_framework import PluginParams, StagePlugin, hookimpl
from gbc_framework.records import ObjectModel, Segmentation
from gbc_framework.stages import RunContext

from .curvature_fields import curvature_fields, object_radius


class CurvatureParams(PluginParams):
    ring_radius: float = Field(0.1, gt=0.0, le=0.5, description="neighbourhood radius for curvature, as a fraction of the object's radius")
    max_rings: int = Field(12, ge=1, le=64, description="upper bound on k of the k-ring")
    seed_threshold: float = Field(1.0, gt=0.0, le=100.0, description="faces scoring below this (concaveness × radius) can seed a part")
    background: float = Field(0.0, ge=0.0, le=1.0, description="fraction of the wide-ring concaveness subtracted (smooth concave walls are not creases)")
    saddle_gaussian: float = Field(0.0, ge=0.0, le=1000.0, description="a vertex is saddle-shaped when its ring Gaussian curvature × R² is below minus this")
    saddle_weight: float = Field(0.05, ge=0.0, le=1.0, description="weight of concaveness where the Gaussian curvature is not negative")
    crease_cost: float = Field(10.0, ge=0.0, le=1000.0, description="extra path cost per unit score when growing regions across a crease")
    merge_threshold: float = Field(1.5, ge=0.0, le=100.0, description="adjacent parts whose boundary scores less than this on average are merged")
    level_weight: float = Field(1.0, ge=0.0, le=10.0, description="how much a region's own mean score discounts the strength of its boundaries")
    min_part_fraction: float = Field(0.02, ge=0.0, lt=0.5, description="parts with less than this fraction of the area join a neighbour")
    resample_edge: float = Field(0.05, ge=0.0, le=1.0, description="edges longer than this fraction of the object's radius are split before segmenting (labels go back to the input faces); 0 disables")
    max_resampled_faces: int = Field(300_000, ge=1000, description="upper bound on the resampled copy's faces")
    min_seed_fraction: float = Field(0.003, ge=0.0, lt=0.5, description="smallest seed region, as a fraction of the area")


class CurvatureSegmenter:
    """Concavity-based segmentation; one connected region per label."""

    def __init__(self, params: CurvatureParams):
        self.params = params

    def segment(self, obj: ObjectModel, ctx: RunContext) -> Segmentation:
        labels, info = segment_resampled(obj.mesh, self.params)
        return Segmentation(labels, method="curvature", info=info)


def segment_resampled(mesh, prm: "CurvatureParams") -> tuple[np.ndarray, dict]:
    """Segment a copy whose long edges are split (coarse CAD meshes, skinny triangles), then give
    every input face the label covering most of its area; dense meshes are segmented as they are."""
    radius = object_radius(mesh)
    max_edge = prm.resample_edge * radius
    if prm.resample_edge <= 0 or float(mesh.edges_unique_length.max()) <= max_edge:
        return segment_mesh(mesh, prm)
    # keep the copy bounded: about max_resampled_faces faces at most
    estimate = float((mesh.area_faces / (0.433 * max_edge**2)).clip(min=1).sum())
    if estimate > prm.max_resampled_faces:
        max_edge *= np.sqrt(estimate / prm.max_resampled_faces)
    vertices, faces, origin = trimesh.remesh.subdivide_to_size(mesh.vertices, mesh.faces, max_edge=max_edge, return_index=True)
    fine = trimesh.Trimesh(vertices, faces, process=False)
    fine.merge_vertices()
    fine_labels, info = segment_mesh(fine, prm)
    k = int(fine_labels.max()) + 1
    votes = np.bincount(origin * k + fine_labels, weights=fine.area_faces, minlength=len(mesh.faces) * k).reshape(len(mesh.faces), k)
    labels = _connected(mesh, votes.argmax(axis=1))
    info.update(resampled_faces=int(len(faces)), parts=int(labels.max()) + 1)
    return labels, info


def boundary_score(mesh, prm: CurvatureParams) -> tuple[np.ndarray, dict]:
    fields = curvature_fields(mesh, prm.ring_radius, prm.max_rings)
    weight = np.where(fields.gaussian < -prm.saddle_gaussian, 1.0, prm.saddle_weight)
    crease = np.maximum(fields.concave - prm.background * fields.concave_wide, 0.0)
    return crease * weight, {"rings": fields.rings}


def segment_mesh(mesh, prm: CurvatureParams) -> tuple[np.ndarray, dict]:
    """Labels (one per face) and figures about the run."""
    n_faces = len(mesh.faces)
    score_v, info = boundary_score(mesh, prm)
    score_f = score_v[mesh.faces].mean(axis=1)
    adj = mesh.face_adjacency
    edge_score = score_v[mesh.face_adjacency_edges].mean(axis=1)
    areas = mesh.area_faces
    total_area = float(areas.sum())

    # seeds: connected low-score regions of a minimum size
    low = score_f < prm.seed_threshold
    keep = low[adj[:, 0]] & low[adj[:, 1]]
    graph = coo_matrix((np.ones(int(keep.sum())), (adj[keep, 0], adj[keep, 1])), shape=(n_faces, n_faces))
    _, comp = connected_components(graph, directed=False)
    comp_area = np.bincount(comp, areas)
    seed_ok = low & (comp_area[comp] >= prm.min_seed_fraction * total_area)
    if not seed_ok.any():
        return np.zeros(n_faces, dtype=np.int64), dict(info, parts=1, seeds=0)
    _, seed_label = np.unique(comp[seed_ok], return_inverse=True)
    labels = np.full(n_faces, -1, dtype=np.int64)
    labels[seed_ok] = seed_label

    # boundary closing: nearest seed in the concavity-weighted geodesic metric
    centers = mesh.triangles_center
    step = np.linalg.norm(centers[adj[:, 0]] - centers[adj[:, 1]], axis=1)
    cost = step * (1.0 + prm.crease_cost * edge_score) + 1e-12
    w = coo_matrix((np.r_[cost, cost], (np.r_[adj[:, 0], adj[:, 1]], np.r_[adj[:, 1], adj[:, 0]])), shape=(n_faces, n_faces)).tocsr()
    sources = np.flatnonzero(seed_ok)
    dist, _, source = dijkstra(w, directed=False, indices=sources, min_only=True, return_predecessors=True)
    reached = source >= 0
    labels[reached] = labels[source[reached]]
    if (~reached).any():  # pieces without a seed of their own: their own components
        labels[~reached] = labels.max() + 1 + _components(mesh, ~reached)[~reached]
    labels = _connected(mesh, labels)
    labels = merge_regions(mesh, labels, edge_score, areas, prm, score_f)
    info.update(seeds=int(seed_label.max() + 1), parts=int(labels.max() + 1))
    return labels, info


def _components(mesh, mask: np.ndarray) -> np.ndarray:
    adj = mesh.face_adjacency
    keep = mask[adj[:, 0]] & mask[adj[:, 1]]
    n = len(mesh.faces)
    graph = coo_matrix((np.ones(int(keep.sum())), (adj[keep, 0], adj[keep, 1])), shape=(n, n))
    return connected_components(graph, directed=False)[1]


def _connected(mesh, labels: np.ndarray) -> np.ndarray:
    """Split every label into connected components (relabelled 0..k−1)."""
    adj = mesh.face_adjacency
    same = labels[adj[:, 0]] == labels[adj[:, 1]]
    n = len(mesh.faces)
    graph = coo_matrix((np.ones(int(same.sum())), (adj[same, 0], adj[same, 1])), shape=(n, n))
    return connected_components(graph, directed=False)[1].astype(np.int64)


def merge_regions(mesh, labels: np.ndarray, edge_score: np.ndarray, areas: np.ndarray, prm: CurvatureParams, face_score: np.ndarray | None = None) -> np.ndarray:
    """Merge across weak boundaries, then absorb small regions; labels stay connected.

    A boundary's strength is its mean score minus the larger mean score of the two regions it
    separates: a cut through a uniformly concave wall (the inside of a cup) is weak, a crease
    between two smooth parts is strong."""
    adj = mesh.face_adjacency
    ev = mesh.face_adjacency_edges
    length = np.linalg.norm(mesh.vertices[ev[:, 0]] - mesh.vertices[ev[:, 1]], axis=1)
    total = float(areas.sum())
    labels = labels.copy()
    while True:
        k = int(labels.max()) + 1
        if k <= 1:
            break
        la, lb = labels[adj[:, 0]], labels[adj[:, 1]]
        cut = la != lb
        if not cut.any():
            break
        lo, hi = np.minimum(la[cut], lb[cut]), np.maximum(la[cut], lb[cut])
        key = lo * k + hi
        uniq, inv = np.unique(key, return_inverse=True)
        blen = np.bincount(inv, length[cut])
        strength = np.bincount(inv, length[cut] * edge_score[cut]) / np.maximum(blen, 1e-300)
        region_area = np.bincount(labels, areas, k)
        a, b = uniq // k, uniq % k
        if face_score is not None:
            level = np.bincount(labels, areas * face_score, k) / np.maximum(region_area, 1e-300)
            strength = strength - prm.level_weight * np.maximum(level[a], level[b])
        small = np.minimum(region_area[a], region_area[b]) < prm.min_part_fraction * total
        # weakest boundary first; a small region merges whatever its boundary
        priority = np.where(small, -1.0 - blen / blen.max(), strength)
        i = int(np.argmin(priority))
        if not (small[i] or strength[i] < prm.merge_threshold):
            break
        labels[labels == b[i]] = a[i]
        labels = np.unique(labels, return_inverse=True)[1].astype(np.int64)
    return labels


@hookimpl
def gbc_segmenters():
    yield StagePlugin("curvature", CurvatureSegmenter, CurvatureParams, "parts split at deep concavities (multi-ring concaveness and Gaussian curvature, minima rule)")
