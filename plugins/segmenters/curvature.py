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
4. Fit check (``fit_merge`` > 0; 0 turns it off): adjacent parts that one superellipsoid fits
   nearly as well as each of them are merged (:mod:`.fit_merge`): a noisy scan's long shaft cut by
   ripples becomes one part (Princeton Rand error 0.132 without it, 0.119 with it, at about three
   times the segmentation time: benchmarks/RESULTS.md).
5. A mesh that comes out as one part is segmented again after Taubin smoothing (``smoothed_retry``):
   scanner noise bends every edge, so a thin tool's creases no longer stand out and everything
   merges; smoothed, its handle comes apart again. Kept only when that finds parts.

All thresholds are dimensionless (curvature × object radius, areas as fractions), so the defaults
hold from a 600-vertex CAD spoon to a 200k-vertex scan.
"""

from __future__ import annotations

import numpy as np
import trimesh
from pydantic import Field
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from gbc_framework import PluginParams, StagePlugin, hookimpl
from gbc_framework.records import ObjectModel, Segmentation
from gbc_framework.stages import RunContext
from gbc_framework.surface import segmentation_surface

from .curvature_fields import curvature_fields, object_radius
from .fit_merge import merge_by_fit
from .regions import connected_labels, mask_components, merge_regions

GAUSSIAN_ROUNDING = 1e-6
"""Ring Gaussian curvatures × R² within this of 0 are 0: on flat and cylindrical faces the sign of
what is left (about 1e-9) is rounding, and turning the mesh would flip it."""


class CurvatureParams(PluginParams):
    ring_radius: float = Field(0.1, gt=0.0, le=0.5)
    """neighbourhood radius for curvature, as a fraction of the object's radius"""
    rings: int = Field(0, ge=0, le=64)
    """k of the k-ring; 0 chooses it from ring_radius (scale-aware)"""
    max_rings: int = Field(12, ge=1, le=64)
    """upper bound on k of the k-ring"""
    seed_threshold: float = Field(1.0, gt=0.0, le=100.0)
    """faces scoring below this (concaveness × radius) can seed a part"""
    background: float = Field(0.0, ge=0.0, le=1.0)
    """fraction of the wide-ring concaveness subtracted (smooth concave walls are not creases)"""
    saddle_gaussian: float = Field(0.0, ge=0.0, le=1000.0)
    """a vertex is saddle-shaped when its ring Gaussian curvature × R² is below minus this"""
    saddle_weight: float = Field(0.05, ge=0.0, le=1.0)
    """weight of concaveness where the Gaussian curvature is not negative"""
    crease_cost: float = Field(10.0, ge=0.0, le=1000.0)
    """extra path cost per unit score when growing regions across a crease"""
    merge_threshold: float = Field(1.5, ge=0.0, le=100.0)
    """adjacent parts whose boundary scores less than this on average are merged"""
    level_weight: float = Field(1.0, ge=0.0, le=10.0)
    """how much a region's own mean score discounts the strength of its boundaries"""
    min_part_fraction: float = Field(0.02, ge=0.0, lt=0.5)
    """parts with less than this fraction of the area join a neighbour"""
    min_part_span: float = Field(0.1, ge=0.0, le=10.0)
    """...unless they are thin handles: their principal bounding box's diagonal at least this fraction of the object's,
    their area at least a tenth of min_part_fraction..."""
    small_part_crease: float = Field(6.0, ge=0.0, le=1000.0)
    """...and their boundary at least this strong (as merge_threshold)"""
    resample_edge: float = Field(0.05, ge=0.0, le=1.0)
    """edges longer than this fraction of the object's radius are split before segmenting (labels go back to the input
    faces); 0 disables"""
    max_resampled_faces: int = Field(300_000, ge=1000)
    """upper bound on the resampled copy's faces"""
    fit_merge: float = Field(0.03, ge=0.0, le=1.0)
    """adjacent parts whose union one superellipsoid fits within this mean distance (fraction of the object's
    radius)...; 0 disables the fit check"""
    fit_merge_ratio: float = Field(2.5, ge=1.0, le=100.0)
    """...and within this many times the parts' own mean distance are merged"""
    min_seed_fraction: float = Field(0.003, ge=0.0, lt=0.5)
    """smallest seed region, as a fraction of the area"""
    smoothed_retry: int = Field(10, ge=0, le=200)
    """when the mesh comes out as one part, segment it again after this many Taubin smoothing passes (noise that
    bends every edge hides the creases) and keep that if it finds parts; 0 disables"""


class CurvatureSegmenter:
    """Concavity-based segmentation; one connected region per label."""

    def __init__(self, params: CurvatureParams):
        self.params = params

    def segment(self, obj: ObjectModel, ctx: RunContext) -> Segmentation:
        mesh, copy_of = segmentation_surface(obj.mesh)  # a repeated face takes its first copy's label
        labels, info = self.checked_labels(mesh)
        if labels.max() == 0 and self.params.smoothed_retry > 0:  # noise may hide every crease
            smoothed = type(mesh)(np.array(mesh.vertices, dtype=float), mesh.faces, process=False)
            trimesh.smoothing.filter_taubin(smoothed, iterations=self.params.smoothed_retry)
            again, again_info = self.checked_labels(smoothed)
            if again.max() > 0:
                labels, info = again, dict(again_info, smoothed_passes=self.params.smoothed_retry)
        if len(mesh.faces) != len(obj.mesh.faces):
            info.update(duplicate_faces=int(len(obj.mesh.faces) - len(mesh.faces)))
        return Segmentation(labels[copy_of], method="curvature", info=info)

    def checked_labels(self, mesh) -> tuple[np.ndarray, dict]:
        """Labels of the mesh's faces after the concavity segmentation and the fit check."""
        labels, info = segment_resampled(mesh, self.params)
        if self.params.fit_merge > 0 and labels.max() > 0:
            tolerance = self.params.fit_merge * object_radius(mesh)
            labels, merges = merge_by_fit(
                mesh, labels, tolerance, self.params.fit_merge_ratio, kept_fraction=self.params.min_part_fraction
            )
            info.update(fit_merges=merges, parts=int(labels.max()) + 1)
        return labels, info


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
    vertices, faces, origin = trimesh.remesh.subdivide_to_size(
        mesh.vertices, mesh.faces, max_edge=max_edge, return_index=True
    )
    fine = type(mesh)(vertices, faces, process=False)  # the same face graph as the input's
    fine.merge_vertices()
    fine_labels, info = segment_mesh(fine, prm)
    k = int(fine_labels.max()) + 1
    votes = np.bincount(origin * k + fine_labels, weights=fine.area_faces, minlength=len(mesh.faces) * k).reshape(
        len(mesh.faces), k
    )
    shares = np.round(votes / np.maximum(votes.sum(axis=1, keepdims=True), 1e-300), 6)  # a tie is a tie in any frame
    labels = connected_labels(mesh, shares.argmax(axis=1))
    info.update(resampled_faces=int(len(faces)), parts=int(labels.max()) + 1)
    return labels, info


def boundary_score(mesh, prm: CurvatureParams) -> tuple[np.ndarray, dict]:
    fields = curvature_fields(mesh, prm.ring_radius, prm.max_rings, rings=prm.rings)
    weight = np.where(fields.gaussian < -max(prm.saddle_gaussian, GAUSSIAN_ROUNDING), 1.0, prm.saddle_weight)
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
    comp = mask_components(mesh, low)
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
    w = coo_matrix(
        (np.r_[cost, cost], (np.r_[adj[:, 0], adj[:, 1]], np.r_[adj[:, 1], adj[:, 0]])), shape=(n_faces, n_faces)
    ).tocsr()
    sources = np.flatnonzero(seed_ok)
    dist, _, source = dijkstra(w, directed=False, indices=sources, min_only=True, return_predecessors=True)
    reached = source >= 0
    labels[reached] = labels[source[reached]]
    if (~reached).any():  # pieces without a seed of their own: their own components
        labels[~reached] = labels.max() + 1 + mask_components(mesh, ~reached)[~reached]
    labels = connected_labels(mesh, labels)
    labels = merge_regions(
        mesh,
        labels,
        edge_score,
        prm.min_part_fraction,
        prm.merge_threshold,
        score_f,
        prm.level_weight,
        prm.min_part_span,
        prm.small_part_crease,
    )
    info.update(seeds=int(seed_label.max() + 1), parts=int(labels.max() + 1))
    return labels, info


@hookimpl
def gbc_segmenters():
    yield StagePlugin(
        "curvature",
        CurvatureSegmenter,
        CurvatureParams,
        "parts split at deep concavities (multi-ring concaveness and Gaussian curvature, minima rule)",
    )
