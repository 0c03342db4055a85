"""The surface a segmenter should see: each face once, and faces joined across every shared edge.

CAD exports often repeat faces (a double-sided surface, the same triangle in two parts of the model
tree) and join pieces along edges that three or more faces share. trimesh's face adjacency keeps
only edges with exactly two faces, so on such a mesh every repeated face is an island and a
PartNet cup falls apart into 1,300 pieces; :class:`SurfaceMesh` joins them again.
"""

from __future__ import annotations

import numpy as np
import trimesh
from trimesh.caching import cache_decorator


def row_ids(rows: np.ndarray, base: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``np.unique(rows, axis=0, return_index=True, return_inverse=True)`` for rows of non-negative
    integers below ``base``, through one int64 key per row (the same lexicographic order, many times
    faster than unique over rows); the unique rows, first indices and the inverse."""
    rows = np.asarray(rows, dtype=np.int64)
    if float(base) ** rows.shape[1] >= 2.0**63:  # the key would overflow: the slow path
        uniq, first, inverse = np.unique(rows, axis=0, return_index=True, return_inverse=True)
        return uniq, first, inverse.reshape(-1)
    key = np.zeros(len(rows), dtype=np.int64)
    for column in rows.T:
        key = key * base + column
    _, first, inverse = np.unique(key, return_index=True, return_inverse=True)
    return rows[first], first, inverse.reshape(-1)


def edge_adjacency(faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pairs of faces that share an edge, non-manifold edges included (the faces around such an
    edge are chained in index order), and each pair's shared edge (vertex indices, sorted)."""
    faces = np.asarray(faces, dtype=np.int64)
    edges = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    owner = np.repeat(np.arange(len(faces)), 3)
    _, _, edge_id = row_ids(edges, int(faces.max(initial=0)) + 1)
    order = np.lexsort((owner, edge_id))
    same = edge_id[order][1:] == edge_id[order][:-1]
    first, second = order[:-1][same], order[1:][same]
    keep = owner[first] != owner[second]  # a face with a repeated vertex does not touch itself
    pairs = np.stack([owner[first][keep], owner[second][keep]], axis=1)
    return pairs, edges[first[keep]]


class SurfaceMesh(trimesh.Trimesh):
    """A trimesh whose ``face_adjacency`` (and everything derived from it) uses :func:`edge_adjacency`."""

    @cache_decorator
    def face_adjacency(self) -> np.ndarray:
        pairs, edges = edge_adjacency(self.faces)
        self._cache["face_adjacency_edges"] = edges
        return pairs


def segmentation_surface(mesh: trimesh.Trimesh) -> tuple[SurfaceMesh, np.ndarray]:
    """The mesh with every face kept once (its first occurrence, winding kept) as a
    :class:`SurfaceMesh`, and for each input face the index of its kept copy:
    ``labels_of_copy[copy_of]`` labels every input face."""
    faces = np.asarray(mesh.faces)
    _, first, inverse = row_ids(np.sort(faces, axis=1), int(faces.max(initial=0)) + 1)
    order = np.argsort(first)  # kept faces in file order
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return SurfaceMesh(mesh.vertices, faces[first[order]], process=False), rank[inverse.reshape(-1)]


def duplicate_face_count(mesh: trimesh.Trimesh) -> int:
    """Faces that repeat an earlier face (same three vertices, either winding)."""
    faces = np.asarray(mesh.faces)
    return int(len(faces) - len(row_ids(np.sort(faces, axis=1), int(faces.max(initial=0)) + 1)[1]))
