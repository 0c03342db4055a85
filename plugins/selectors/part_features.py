"""Per-part features for the ``ranker`` selector (version PART_FEATURE_VERSION): what a part is, how
big it is against a hand, where it sits on the object and how it is attached.

Sizes are absolute (a hand's scale does not change with the object's), the rest are ratios: area
and volume shares, the class probabilities of the fit (:func:`.class_uncertainty.class_distribution`),
exposure to the outside, the paper's pairwise MLP's score of the part, distance from the centre of
mass, the part's position in the largest other part's superquadric (outside it, like a handle, or
inside, like a rim), and its attachment: how many separate contact patches it shares with the rest
(a loop handle meets its body twice, a spout, lid or knob once) and how long those are against the
part's size. A patch is a stretch of shared boundary, or, between separate surfaces of one mesh (a
CAD handle piercing its body), where they touch (:mod:`.proximity_contacts`).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from gbc_framework.records import PRIMITIVE_KINDS, ObjectModel, Part, Primitive
from gbc_framework.surface import edge_adjacency

from .class_uncertainty import class_distribution
from .features import axial_position, radial_position
from .proximity_contacts import proximity_contacts

PART_FEATURE_VERSION = 3
HAND_WIDTH = 0.08
"""A palm's width (m): lengths are measured against it."""
FINGER_GRIP = 0.02
"""A comfortable half-thickness (m) of a grasped handle: thicknesses are measured against it."""
PATCH_SHARE = 0.1
"""A contact patch counts when its boundary is at least this share of the part's boundary."""
NAMES = (
    "log_area_share",
    "largest",
    "log_volume_share",
    "log_length",
    "log_width",
    "log_thickness",
    "log_elongation",
    "log_flatness",
    *(f"p_{k}" for k in PRIMITIVE_KINDS),
    "exposure",
    "com_distance",
    "radial_in_largest",
    "axial_in_largest",
    "patches",
    "loop",
    "log_boundary",
    "neighbours",
    "fit_error",
    "pair_score",
    "grip_distance",
)
PART_FEATURES = len(NAMES)


def part_boundaries(obj: ObjectModel, face_labels: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The edges between different parts: the labels on either side, (E, 2) each, and the edges."""
    adj, edges = edge_adjacency(obj.mesh.faces)  # CAD meshes join pieces along non-manifold edges too
    la, lb = face_labels[adj[:, 0]], face_labels[adj[:, 1]]
    cut = la != lb
    return la[cut], lb[cut], edges[cut]


def edge_patches(vertices: np.ndarray, boundaries: tuple, label: int) -> tuple[np.ndarray, np.ndarray, float]:
    """Each stretch of boundary (:func:`part_boundaries`) that part ``label`` shares with other
    parts: its length and main neighbour, and the boundary's whole length."""
    la, lb, edges = boundaries
    mine = (la == label) | (lb == label)
    if not mine.any():
        return np.zeros(0), np.zeros(0, dtype=np.int64), 0.0
    e = edges[mine]
    ln = np.linalg.norm(vertices[e[:, 0]] - vertices[e[:, 1]], axis=1)
    other = np.where(la[mine] == label, lb[mine], la[mine])
    n_vertices = len(vertices)
    graph = coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n_vertices, n_vertices))
    _, comp = connected_components(graph, directed=False)
    patch = np.unique(comp[e[:, 0]], return_inverse=True)[1].reshape(-1)
    main = np.array([np.bincount(other[patch == k], ln[patch == k]).argmax() for k in range(int(patch.max()) + 1)])
    return np.bincount(patch, ln), main.astype(np.int64), float(ln.sum())


def attachment(
    obj: ObjectModel, face_labels: np.ndarray, labels: Sequence[int], contacts: Sequence[tuple[int, int, float]] = ()
) -> np.ndarray:
    """(len(labels), 4): contact patches (boundaries of at least PATCH_SHARE of the part's), log of
    boundary length / √area (0 for a part with no boundary), neighbouring parts, and whether the
    part is a loop: two or more patches with one larger neighbour (a handle, not its body).
    ``contacts`` (label, neighbour, length) add patches that share no edge (:mod:`.proximity_contacts`)."""
    areas = np.bincount(face_labels, obj.mesh.area_faces, minlength=int(face_labels.max()) + 1)
    boundaries = part_boundaries(obj, face_labels)
    la, lb, _ = boundaries
    vertices = np.asarray(obj.mesh.vertices)
    out = np.zeros((len(labels), 4))
    for row, label in enumerate(labels):
        length, other, total = edge_patches(vertices, boundaries, label)
        mine = [(n, ln) for part, n, ln in contacts if part == label]
        if mine:
            length = np.concatenate([length, [ln for _, ln in mine]])
            other = np.concatenate([other, np.array([n for n, _ in mine], dtype=np.int64)])
            total += float(sum(ln for _, ln in mine))
        if not len(length):
            continue
        neighbours = {int(x) for x in np.concatenate([lb[la == label], la[lb == label], other])}
        counted = length >= PATCH_SHARE * total
        # a loop meets one larger neighbour twice or more
        values, counts = np.unique(other[counted], return_counts=True)
        loop = bool(((counts >= 2) & (areas[values] > areas[label])).any())
        out[row] = (
            float(counted.sum()),
            np.log(total / np.sqrt(max(areas[label], 1e-12))),
            float(len(neighbours)),
            float(loop),
        )
    return out


ATTACHMENT_NAMES = ("patches", "loop", "log_boundary", "neighbours")
"""The feature columns :func:`attachment_columns` fills, in that order (consecutive in NAMES)."""


def attachment_columns(attach: np.ndarray) -> np.ndarray:
    """The ranker's attachment columns (ATTACHMENT_NAMES) from :func:`attachment`'s output, the
    counts of patches and neighbours capped at 4."""
    return np.column_stack([np.minimum(attach[:, 0], 4.0), attach[:, 3], attach[:, 1], np.minimum(attach[:, 2], 4.0)])


def part_features(
    obj: ObjectModel,
    face_labels: np.ndarray,
    parts: Sequence[Part],
    primitives: Sequence[Primitive],
    exposure: np.ndarray,
    pair_score: np.ndarray,
) -> np.ndarray:
    """(len(parts), PART_FEATURES) features of an object's parts (in the order given); ``pair_score``
    is the paper's pairwise MLP's score of each part (:mod:`.mlp`, trained on the synthetic catalogue)."""
    by_label = {p.part_label: p for p in primitives}
    fits = [by_label.get(p.label) for p in parts]
    n = len(parts)
    area = np.array([p.area for p in parts], dtype=float)
    sizes = np.array(
        [
            np.asarray(f.sizes, dtype=float) if f is not None and f.kind != "unknown" else np.asarray(p.extents) / 2.0
            for p, f in zip(parts, fits)
        ]
    ).reshape(n, 3)
    s = np.sort(np.maximum(sizes, 1e-4), axis=1)[:, ::-1]
    volume = s.prod(axis=1)
    classes = np.zeros((n, len(PRIMITIVE_KINDS)))
    for row, f in enumerate(fits):
        if f is None or f.kind == "unknown":
            continue
        for kind, prob in class_distribution(f.kind, f.epsilon, f.margins):
            classes[row, PRIMITIVE_KINDS.index(kind)] += prob
    params = np.array(
        [f.parameters() if f is not None and f.kind != "unknown" else np.full(15, np.nan) for f in fits]
    ).reshape(n, 15)
    centroids = np.array([p.centroid for p in parts]).reshape(n, 3)
    order = np.argsort(-area, kind="stable")
    largest = np.zeros(n)
    largest[order[0]] = 1.0
    # each part's reference: the largest part, and for the largest part the second largest
    ref = np.full(n, order[0])
    if n > 1:
        ref[order[0]] = order[1]
    radial = radial_position(centroids, params[ref]) if n > 1 else np.zeros(n)
    axial = axial_position(centroids, params[ref]) if n > 1 else np.zeros(n)
    com = np.linalg.norm(centroids - obj.center_of_mass, axis=1) / max(obj.torque_scale, 1e-9)
    log_width = np.log(s[:, 1] / FINGER_GRIP)
    labels = np.asarray(face_labels)
    attach = attachment(obj, labels, [p.label for p in parts], proximity_contacts(obj.mesh, labels))
    fit_error = np.array([f.chamfer_rel if f is not None and np.isfinite(f.chamfer_rel) else 0.1 for f in fits])
    return np.column_stack(
        [
            np.log(area / area.sum()),
            largest,
            np.log(volume / volume.sum()),
            np.log(2 * s[:, 0] / HAND_WIDTH),
            log_width,
            np.log(s[:, 2] / FINGER_GRIP),
            np.log(s[:, 0] / s[:, 1]),
            np.log(s[:, 1] / s[:, 2]),
            classes,
            np.asarray(exposure, dtype=float),
            com,
            radial,
            axial,
            attachment_columns(attach),
            np.clip(fit_error, 0.0, 0.1) * 10.0,
            np.asarray(pair_score, dtype=float),
            np.abs(log_width),
        ]
    )
