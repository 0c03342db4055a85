"""Segmentation metrics of the Princeton Segmentation Benchmark (Chen, Golovinskiy & Funkhouser 2009).

All lower-is-better, as defined in the benchmark (see ``shared/data/psb/README.md``): Rand index
error (over faces), cut discrepancy, global/local consistency errors (area-based GCE/LCE and
face-count GCEf/LCEf), Hamming distance with missing and false-alarm rates (area-based). Before
scoring, every label is split into its connected components, as the benchmark does.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations
from typing import Iterable, Mapping, Sequence

import numpy as np
import trimesh
from scipy.sparse import coo_matrix, csr_matrix
from scipy.sparse.csgraph import dijkstra

from .parts import connected_labels

METRICS = ("CD", "RI", "GCEf", "LCEf", "GCE", "LCE", "HD", "Rm", "Rf")


@dataclass(frozen=True)
class MeshGeometry:
    """What the metrics need of a mesh, computed once: face adjacency, areas, edge graph, scale."""

    face_count: int
    areas: np.ndarray
    face_adjacency: np.ndarray  # (E, 2) faces sharing an edge
    adjacency_edges: np.ndarray  # (E, 2) the vertices of that shared edge
    edge_graph: csr_matrix  # vertex graph weighted by edge length
    radius: float  # area-weighted mean distance of face centroids from the area-weighted centroid

    @classmethod
    def of(cls, mesh: trimesh.Trimesh) -> "MeshGeometry":
        areas = np.asarray(mesh.area_faces, dtype=float)
        centers = mesh.triangles_center
        centroid = (centers * areas[:, None]).sum(axis=0) / areas.sum()
        radius = float((np.linalg.norm(centers - centroid, axis=1) * areas).sum() / areas.sum())
        edges = mesh.edges_unique
        lengths = mesh.edges_unique_length
        n = len(mesh.vertices)
        graph = coo_matrix(
            (np.r_[lengths, lengths], (np.r_[edges[:, 0], edges[:, 1]], np.r_[edges[:, 1], edges[:, 0]])), shape=(n, n)
        ).tocsr()
        return cls(
            len(mesh.faces),
            areas,
            np.asarray(mesh.face_adjacency),
            np.asarray(mesh.face_adjacency_edges),
            graph,
            radius,
        )


def split_components(labels: np.ndarray, geom: MeshGeometry) -> np.ndarray:
    """Relabel so every label is one connected set of faces (0..k−1)."""
    return connected_labels(geom.face_adjacency, geom.face_count, labels)


def _contingency(
    s1: np.ndarray, s2: np.ndarray, weights: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Dense overlap table n_ij (count or weight), with the inverse maps of both labelings."""
    u1, i1 = np.unique(s1, return_inverse=True)
    u2, i2 = np.unique(s2, return_inverse=True)
    table = np.zeros((len(u1), len(u2)))
    np.add.at(table, (i1, i2), 1.0 if weights is None else weights)
    return table, i1, i2


def rand_index_error(s1: np.ndarray, s2: np.ndarray) -> float:
    table, _, _ = _contingency(s1, s2)
    n = table.sum()

    def c2(x):
        return (x * (x - 1.0) / 2.0).sum()

    return float((c2(table.sum(axis=1)) + c2(table.sum(axis=0)) - 2.0 * c2(table)) / (n * (n - 1.0) / 2.0))


def consistency_errors(s1: np.ndarray, s2: np.ndarray, weights: np.ndarray | None) -> tuple[float, float]:
    """(GCE, LCE); segment sizes measured with ``weights`` (face areas) or face counts (None)."""
    table, i1, i2 = _contingency(s1, s2, weights)
    size1, size2 = table.sum(axis=1), table.sum(axis=0)
    inter = table[i1, i2]
    e12 = (size1[i1] - inter) / np.maximum(size1[i1], 1e-300)
    e21 = (size2[i2] - inter) / np.maximum(size2[i2], 1e-300)
    n = len(s1)
    return float(min(e12.sum(), e21.sum()) / n), float(np.minimum(e12, e21).sum() / n)


def hamming(s1: np.ndarray, s2: np.ndarray, areas: np.ndarray) -> tuple[float, float, float]:
    """(HD, Rm, Rf), area based."""
    table, _, _ = _contingency(s1, s2, areas)
    total = table.sum()
    d12 = (table.sum(axis=0) - table.max(axis=0)).sum()  # D(S1 ⇒ S2): over segments of S2
    d21 = (table.sum(axis=1) - table.max(axis=1)).sum()
    rm, rf = d12 / total, d21 / total
    return float((rm + rf) / 2.0), float(rm), float(rf)


def cut_vertices(labels: np.ndarray, geom: MeshGeometry) -> np.ndarray:
    """Endpoints of the edges whose two faces carry different labels."""
    a, b = geom.face_adjacency[:, 0], geom.face_adjacency[:, 1]
    return np.unique(geom.adjacency_edges[labels[a] != labels[b]])


def cut_discrepancy(s1: np.ndarray, s2: np.ndarray, geom: MeshGeometry) -> float | None:
    """Mean edge-path distance between the two cut sets, / the mesh radius; None without cuts."""
    c1, c2 = cut_vertices(s1, geom), cut_vertices(s2, geom)
    if len(c1) == 0 or len(c2) == 0:
        return None
    d_to_2 = dijkstra(geom.edge_graph, directed=False, indices=c2, min_only=True)
    d_to_1 = dijkstra(geom.edge_graph, directed=False, indices=c1, min_only=True)
    return float((d_to_2[c1].sum() + d_to_1[c2].sum()) / (len(c1) + len(c2)) / geom.radius)


def compare(s1: np.ndarray, s2: np.ndarray, geom: MeshGeometry, split: bool = True) -> dict[str, float | None]:
    """All metrics of segmentation ``s1`` (evaluated) against ``s2`` (reference)."""
    if split:
        s1, s2 = split_components(s1, geom), split_components(s2, geom)
    gce, lce = consistency_errors(s1, s2, geom.areas)
    gcef, lcef = consistency_errors(s1, s2, None)
    hd, rm, rf = hamming(s1, s2, geom.areas)
    return {
        "CD": cut_discrepancy(s1, s2, geom),
        "RI": rand_index_error(s1, s2),
        "GCEf": gcef,
        "LCEf": lcef,
        "GCE": gce,
        "LCE": lce,
        "HD": hd,
        "Rm": rm,
        "Rf": rf,
    }


def average(rows: Iterable[Mapping[str, float | None]]) -> dict[str, float | None]:
    """Mean of each metric over rows, skipping undefined (None) values."""
    rows = list(rows)
    out: dict[str, float | None] = {}
    for m in METRICS:
        vals = [r[m] for r in rows if r.get(m) is not None]
        out[m] = float(np.mean(vals)) if vals else None
    return out


def score_against_humans(
    labels: np.ndarray, humans: Sequence[np.ndarray], geom: MeshGeometry
) -> dict[str, float | None]:
    """A segmentation scored against every human segmentation of the mesh, averaged."""
    s1 = split_components(labels, geom)
    refs = [split_components(h, geom) for h in humans]
    return average(compare(s1, h, geom, split=False) for h in refs)


def human_leave_one_out(humans: Sequence[np.ndarray], geom: MeshGeometry) -> dict[str, float | None]:
    """Every human segmentation against every other, averaged over both orders of each pair.

    Every metric but Rm and Rf is symmetric, and Rm(a, b) = Rf(b, a), so each unordered pair is
    compared once and contributes its mean missing/false-alarm rate to both."""
    refs = [split_components(h, geom) for h in humans]
    rows = []
    for i, j in combinations(range(len(refs)), 2):
        row = compare(refs[i], refs[j], geom, split=False)
        row["Rm"] = row["Rf"] = 0.5 * (row["Rm"] + row["Rf"])
        rows.append(row)
    return average(rows)
