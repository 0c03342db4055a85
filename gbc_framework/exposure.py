"""How much of a part a hand can reach from outside: the fraction of rays leaving the part's surface
(along the normal and tilted 45° around it) that escape the object. The inside of a cup or a mug
scores low: nobody grasps a container by its inner wall, though segmenters often make it a part.
On a surface that is not watertight a face's winding says nothing about its outside (CAD exports
are double-sided, or wound at random), so each sample point there escapes on the better side."""

from __future__ import annotations

from typing import Sequence

import numpy as np

from .parts import principal_extents, principal_frame
from .records import ObjectModel, Part
from .wrench import tangent_frames

TILT = np.radians(45.0)
RAYS_PER_POINT = 5
"""Along the normal and tilted by TILT towards ±t1, ±t2."""


def exposures(obj: ObjectModel, parts: Sequence[Part], rng: np.random.Generator, rays_per_part: int = 48) -> np.ndarray:
    """(len(parts),) fraction in [0, 1] of escaping rays per part; all parts' rays in one query."""
    mesh = obj.mesh
    area = mesh.area_faces
    centres = mesh.triangles_center
    frame = principal_frame(centres - centres.mean(axis=0))  # the tilts turn with the object, not with its file's axes
    offset = 1e-5 * float(np.linalg.norm(principal_extents(np.asarray(mesh.vertices))))
    sides = (1.0,) if obj.watertight else (1.0, -1.0)
    origins, directions, sampled = [], [], []  # sampled: (part index, sample points), in ray order
    for k, part in enumerate(parts):
        faces = np.asarray(part.face_ids)
        weight = area[faces]
        if len(faces) == 0 or weight.sum() <= 0:
            continue
        pick = rng.choice(faces, size=min(rays_per_part, len(faces)), p=weight / weight.sum())
        for side in sides:
            n = side * mesh.face_normals[pick]
            a, b = (t @ frame.T for t in tangent_frames(n @ frame))
            for d in (n, *(np.cos(TILT) * n + np.sin(TILT) * u for u in (a, -a, b, -b))):
                origins.append(centres[pick] + d * offset)
                directions.append(d)
        sampled.append((k, len(pick)))
    out = np.ones(len(parts))
    if not origins:
        return out
    with np.errstate(
        divide="ignore", over="ignore", invalid="ignore"
    ):  # rays parallel to a box side (trimesh's broad phase)
        escaped = ~mesh.ray.intersects_any(np.concatenate(origins), np.concatenate(directions))
    at = 0
    for k, points in sampled:  # per sample point, the side with more escaping rays counts
        rays = len(sides) * RAYS_PER_POINT * points
        per_side = escaped[at : at + rays].reshape(len(sides), RAYS_PER_POINT, points).sum(axis=1)
        out[k] = per_side.max(axis=0).sum() / (RAYS_PER_POINT * points)
        at += rays
    return out
