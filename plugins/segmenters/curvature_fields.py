"""Multi-ring curvature fields of a triangle mesh (vectorized, sparse): the inputs of the
``curvature`` segmenter.

* Concaveness: each edge whose dihedral angle is concave contributes ½·length·angle to both of its
  vertices (the integrated concave bending, a discrete mean-curvature measure restricted to the
  concave side).
* Gaussian curvature: the angle deficit 2π − Σ angles at each interior vertex (integrated K).
* Both are integrated over a k-ring (k sparse products with the vertex adjacency plus identity,
  a walk-weighted ring) and divided by the ring's area, so they are densities: concaveness in 1/m,
  Gaussian curvature in 1/m². Scaled by the object's radius R they are dimensionless, so the same
  thresholds apply to a coarse CAD spoon and a dense scan.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh
from scipy.sparse import coo_matrix, csr_matrix, identity


@dataclass(frozen=True)
class CurvatureFields:
    """Per-vertex fields and the mesh figures used to compute them."""

    concave: np.ndarray  # ring concaveness density × R (dimensionless, ≥ 0)
    concave_wide: np.ndarray  # the same over a ring ``wide`` times larger (the smooth background level)
    gaussian: np.ndarray  # ring Gaussian curvature density × R² (dimensionless)
    rings: int  # k of the k-ring used
    radius: float  # R: area-weighted mean distance of faces from the area centroid (m)


def object_radius(mesh: trimesh.Trimesh) -> float:
    areas = mesh.area_faces
    centers = mesh.triangles_center
    centroid = (centers * areas[:, None]).sum(axis=0) / areas.sum()
    return float((np.linalg.norm(centers - centroid, axis=1) * areas).sum() / areas.sum())


def vertex_adjacency(mesh: trimesh.Trimesh) -> csr_matrix:
    edges = mesh.edges_unique
    n = len(mesh.vertices)
    ones = np.ones(len(edges))
    return coo_matrix(
        (np.r_[ones, ones], (np.r_[edges[:, 0], edges[:, 1]], np.r_[edges[:, 1], edges[:, 0]])), shape=(n, n)
    ).tocsr()


def ring_count(mesh: trimesh.Trimesh, ring_radius: float, max_rings: int) -> int:
    """k such that a k-ring reaches about ``ring_radius`` × R from its vertex."""
    mean_edge = float(mesh.edges_unique_length.mean())
    return int(np.clip(round(ring_radius * object_radius(mesh) / max(mean_edge, 1e-12)), 1, max_rings))


def ring_integrate(adjacency: csr_matrix, values: np.ndarray, rings: int) -> np.ndarray:
    """Σ over a walk-weighted k-ring: (A + I)^k · values, as k sparse products."""
    op = (adjacency + identity(adjacency.shape[0], format="csr")).tocsr()
    out = values
    for _ in range(rings):
        out = op @ out
    return out


def curvature_fields(
    mesh: trimesh.Trimesh, ring_radius: float = 0.05, max_rings: int = 12, wide: int = 3, rings: int = 0
) -> CurvatureFields:
    """Concaveness and Gaussian curvature densities over k-ring neighbourhoods; k = ``rings``, or
    (0) the k whose ring reaches ``ring_radius`` × the object's radius, at most ``max_rings``."""
    n = len(mesh.vertices)
    radius = object_radius(mesh)
    rings = rings or ring_count(mesh, ring_radius, max_rings)
    adjacency = vertex_adjacency(mesh)

    angles = mesh.face_adjacency_angles
    concave_edge = ~mesh.face_adjacency_convex
    edge_vertices = mesh.face_adjacency_edges
    lengths = np.linalg.norm(mesh.vertices[edge_vertices[:, 0]] - mesh.vertices[edge_vertices[:, 1]], axis=1)
    bend = np.where(concave_edge, 0.5 * lengths * angles, 0.0)
    concave = np.bincount(edge_vertices[:, 0], bend, n) + np.bincount(edge_vertices[:, 1], bend, n)

    defects = np.array(mesh.vertex_defects, dtype=float)
    boundary = np.zeros(n, dtype=bool)
    single = np.bincount(mesh.edges_unique_inverse, minlength=len(mesh.edges_unique)) == 1
    boundary[mesh.edges_unique[single].ravel()] = True  # open boundary: the deficit is not curvature there
    defects[boundary] = 0.0

    vertex_area = np.bincount(mesh.faces.ravel(), np.repeat(mesh.area_faces / 3.0, 3), n)
    area = np.maximum(ring_integrate(adjacency, vertex_area, rings), 1e-300)
    concave_ring = ring_integrate(adjacency, concave, rings)
    concave_density = concave_ring / area
    gaussian_density = ring_integrate(adjacency, defects, rings) / area
    extra = (wide - 1) * rings
    wide_density = ring_integrate(adjacency, concave_ring, extra) / np.maximum(
        ring_integrate(adjacency, area, extra), 1e-300
    )
    return CurvatureFields(concave_density * radius, wide_density * radius, gaussian_density * radius**2, rings, radius)
