"""Contacts between parts on separate surfaces of one mesh, counted by the ranker's attachment
features (:mod:`.part_features`): CAD and PartNet models attach a handle or a bail by touching or
piercing the body, with no shared edge, so edge-based attachment sees none.

The surface is sampled at random (seeded), about eight samples per CONTACT_GAP square; samples of
two different surfaces closer than CONTACT_GAP are in contact. A part's contact samples split into
patches by adjacency, and a patch's length is the perimeter of its outline (the convex hull in its
own plane), comparable with a shared boundary's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import ConvexHull, QhullError, cKDTree

from gbc_framework.parts import connected_labels
from gbc_framework.surface import edge_adjacency

CONTACT_GAP = 0.002
"""Surfaces closer than this (m) touch: a gap a finger cannot tell from a joint."""
MAX_SAMPLES = 200_000
"""Two samples per spacing² with a spacing of CONTACT_GAP / 2, widened so that the whole surface
takes at most twice this many."""


@dataclass(frozen=True)
class ContactPatch:
    """One patch where a part touches another part of a separate surface."""

    label: int
    neighbour: int
    length: float
    """Perimeter (m) of the patch's outline."""


def outline_length(points: np.ndarray, spacing: float) -> float:
    """Perimeter of the convex hull of ``points`` in their best-fitting plane (two spacings at least)."""
    centred = points - points.mean(axis=0)
    if len(points) < 2:
        return 2.0 * spacing
    flat = centred @ np.linalg.svd(centred, full_matrices=False)[2][:2].T
    if len(points) >= 3:
        try:
            return max(float(ConvexHull(flat).area), 2.0 * spacing)
        except QhullError:  # collinear samples: a line's outline is twice its length
            pass
    return max(2.0 * float(np.ptp(flat[:, 0])), 2.0 * spacing)


def contact_length(points: np.ndarray, gap: np.ndarray, spacing: float) -> float:
    """The length of the line where two surfaces meet, from the samples of one of them within
    CONTACT_GAP of the other (``gap``: each one's distance): a band of samples around that line
    widens its outline by up to the band's width, so the outlines at CONTACT_GAP and at half of it
    are extrapolated to a zero gap (exact for a band of even width, and for a flush face)."""
    full = outline_length(points, spacing)
    close = gap <= CONTACT_GAP / 2.0
    if close.sum() < 3:
        return full
    half = min(outline_length(points[close], spacing), full)
    return max(2.0 * half - full, half / 2.0, 2.0 * spacing)


def pairs_across_surfaces(points: np.ndarray, surface: np.ndarray) -> np.ndarray:
    """(P, 2) indices of samples closer than CONTACT_GAP that lie on different surfaces (``surface``:
    each sample's), found surface against surface where their bounding boxes come that close."""
    members = [np.flatnonzero(surface == k) for k in range(int(surface.max()) + 1)]
    members = [m for m in members if len(m)]
    trees = [cKDTree(points[m]) for m in members]
    lo = np.array([points[m].min(axis=0) for m in members]) - CONTACT_GAP
    hi = np.array([points[m].max(axis=0) for m in members])
    found = [np.zeros((0, 2), dtype=np.int64)]
    for a in range(len(members)):
        near = np.flatnonzero(np.all((lo[a + 1 :] <= hi[a]) & (hi[a + 1 :] >= lo[a]), axis=1)) + a + 1
        for b in near:
            close = trees[a].sparse_distance_matrix(trees[b], CONTACT_GAP, output_type="ndarray")
            found.append(np.stack([members[a][close["i"]], members[b][close["j"]]], axis=1))
    return np.concatenate(found)


def proximity_patches(mesh: trimesh.Trimesh, face_labels: np.ndarray) -> list[ContactPatch]:
    """Every patch where a part touches another part of a separate surface (none on a one-surface mesh)."""
    faces = np.asarray(mesh.faces)
    component = connected_labels(edge_adjacency(faces)[0], len(faces), np.zeros(len(faces)))
    if component.max(initial=0) == 0:
        return []
    spacing = max(CONTACT_GAP / 2.0, float(np.sqrt(mesh.area / MAX_SAMPLES)))
    points, face = trimesh.sample.sample_surface(mesh, int(2 * mesh.area / spacing**2) + 2, seed=0)
    comp, label = component[face], np.asarray(face_labels)[face]
    across = pairs_across_surfaces(points, comp)
    across = across[label[across[:, 0]] != label[across[:, 1]]]
    if len(across) == 0:
        return []
    sample = np.concatenate([across[:, 0], across[:, 1]])
    partner = label[np.concatenate([across[:, 1], across[:, 0]])]
    gap = np.full(len(points), np.inf)
    np.minimum.at(gap, sample, np.tile(np.linalg.norm(points[across[:, 0]] - points[across[:, 1]], axis=1), 2))
    patches = []
    for part in np.unique(label[sample]):
        mine = label[sample] == part
        touching = np.unique(sample[mine])
        local = cKDTree(points[touching]).query_pairs(2.5 * spacing, output_type="ndarray")
        n = len(touching)
        graph = coo_matrix((np.ones(len(local)), (local[:, 0], local[:, 1])), shape=(n, n))
        _, patch = connected_components(graph, directed=False)
        their = partner[mine]
        owner = np.searchsorted(touching, sample[mine])
        for k in range(int(patch.max()) + 1):
            members = patch == k
            neighbour = np.bincount(their[members[owner]]).argmax()
            length = contact_length(points[touching[members]], gap[touching[members]], spacing)
            patches.append(ContactPatch(int(part), int(neighbour), length))
    return patches


def proximity_contacts(mesh: trimesh.Trimesh, face_labels: np.ndarray) -> list[tuple[int, int, float]]:
    """(part label, neighbour, length) of every patch of :func:`proximity_patches`: the extra
    contacts :func:`.part_features.attachment` counts."""
    return [(p.label, p.neighbour, p.length) for p in proximity_patches(mesh, face_labels)]
