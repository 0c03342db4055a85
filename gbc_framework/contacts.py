"""Contact candidates on a part's surface and exact evaluation of a contact set (shared by closure plugins)."""

from __future__ import annotations

from typing import Mapping

import numpy as np
from pydantic import Field

from .records import ContactGrasp, ObjectModel, Part
from .registration import PluginParams
from .wrench import contact_wrenches, force_closure, friction_cone_edges, hull_quality


class ClosureParams(PluginParams):
    """Parameters shared by contact-level closure planners."""

    fingers: int = Field(4, ge=2, le=10)
    """number of contacts n"""
    mu: float = Field(0.5, gt=0.0, le=5.0)
    """Coulomb friction coefficient"""
    cone_edges: int = Field(8, ge=3, le=64)
    """edges m of each linearized friction cone"""
    candidates: int = Field(2000, ge=10, le=1_000_000)
    """surface points sampled on the part"""
    keep: int = Field(5, ge=1, le=1000)
    """number of best grasps returned, ranked by ε"""
    stop_after: int = Field(20, ge=0)
    """stop once this many force-closure grasps are found (0: use the whole budget)"""
    min_separation: float = Field(0.05, ge=0.0, lt=1.0)
    """minimum distance between two contacts, as a fraction of the part's size"""
    max_iterations: int = Field(5000, ge=1)
    """budget: contact sets drawn"""
    max_seconds: float = Field(10.0, gt=0.0)
    """budget: wall time (s)"""


def unusable_part(obj: ObjectModel, part: Part) -> str | None:
    """Why no contact can be placed on a part (no area, degenerate), or None when it is usable."""
    area = float(obj.mesh.area_faces[part.face_ids].sum())
    if not area > 0:
        return f"part {part.label} has zero surface area ({len(part.face_ids)} degenerate faces)"
    if not obj.mesh.area_faces[obj.seen_faces(part.face_ids)].sum() > 0:
        return f"part {part.label} lies wholly on the unseen back of a partial point cloud"
    return None


def sample_surface(
    obj: ObjectModel, part: Part, count: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``count`` area-uniform points on the part's faces, seen ones only (a point cloud's unseen back
    is no place for a contact): (points, outward normals, face ids)."""
    faces = obj.seen_faces(part.face_ids)
    areas = obj.mesh.area_faces[faces]
    total = areas.sum()
    if not total > 0:
        raise ValueError(f"part {part.label} has zero surface area")
    chosen = faces[rng.choice(len(faces), size=count, p=areas / total)]
    tri = obj.mesh.triangles[chosen]
    u, v = rng.random((2, count))
    flip = u + v > 1.0
    u[flip], v[flip] = 1.0 - u[flip], 1.0 - v[flip]
    points = tri[:, 0] + u[:, None] * (tri[:, 1] - tri[:, 0]) + v[:, None] * (tri[:, 2] - tri[:, 0])
    normals = obj.mesh.face_normals[chosen]
    return points, normals, chosen


def evaluate_contacts(
    obj: ObjectModel,
    points: np.ndarray,
    normals: np.ndarray,
    mu: float,
    edges: int,
    method: str,
    quality: Mapping[str, float] | None = None,
) -> ContactGrasp:
    """Build a ContactGrasp whose verdict and ε come from the exact test, whatever proposed it."""
    cones = friction_cone_edges(normals, mu, edges)
    wrenches = contact_wrenches(points, cones, obj.center_of_mass, obj.torque_scale).reshape(-1, 6)
    closed = force_closure(wrenches)
    figures = dict(quality or {})
    eps, volume = hull_quality(wrenches) if closed else (0.0, 0.0)
    figures["epsilon"] = eps
    figures["volume"] = volume
    return ContactGrasp(
        points=points,
        normals=normals,
        mu=float(mu),
        cone_edges=cones,
        force_closure=bool(closed),
        epsilon=float(eps),
        quality=figures,
        method=method,
    )


def draw_index_sets(rng: np.random.Generator, count: int, batch: int, n: int) -> np.ndarray:
    """``batch`` sets of ``n`` distinct indices in [0, count)."""
    sets = rng.integers(0, count, size=(batch, n))
    for _ in range(8):
        s = np.sort(sets, axis=1)
        dup = (np.diff(s, axis=1) == 0).any(axis=1)
        if not dup.any():
            break
        sets[dup] = rng.integers(0, count, size=(int(dup.sum()), n))
    return sets


def well_separated(pts: np.ndarray, min_gap: float) -> np.ndarray:
    """(B,) True where all contacts of a set are at least ``min_gap`` apart (and distinct)."""
    d = np.linalg.norm(pts[:, :, None, :] - pts[:, None, :, :], axis=-1)
    n = pts.shape[1]
    d[:, np.arange(n), np.arange(n)] = np.inf
    return d.min(axis=(1, 2)) > max(min_gap, 1e-12)
