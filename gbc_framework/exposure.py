"""How much of a part a hand can reach from outside: the fraction of rays leaving the part's surface
(along the normal and tilted 45° around it) that escape the object. The inside of a cup or a mug
scores low: nobody grasps a container by its inner wall, though segmenters often make it a part."""
from __future__ import annotations

from typing import Sequence

import numpy as np

from .records import ObjectModel, Part
from .wrench import tangent_frames

TILT = np.radians(45.0)


def exposures(obj: ObjectModel, parts: Sequence[Part], rng: np.random.Generator, rays_per_part: int = 48) -> np.ndarray:
    """(len(parts),) fraction in [0, 1] of escaping rays per part; all parts' rays in one query."""
    mesh = obj.mesh
    area = mesh.area_faces
    origins, directions, owner = [], [], []
    for k, part in enumerate(parts):
        faces = np.asarray(part.face_ids)
        weight = area[faces]
        if len(faces) == 0 or weight.sum() <= 0:
            continue
        pick = rng.choice(faces, size=min(rays_per_part, len(faces)), p=weight / weight.sum())
        n = mesh.face_normals[pick]
        a, b = tangent_frames(n)
        for d in (n, *(np.cos(TILT) * n + np.sin(TILT) * u for u in (a, -a, b, -b))):
            origins.append(mesh.triangles_center[pick] + d * 1e-5 * mesh.scale)
            directions.append(d)
            owner.append(np.full(len(pick), k))
    out = np.ones(len(parts))
    if not origins:
        return out
    owner = np.concatenate(owner)
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):  # rays parallel to a box side (trimesh's broad phase)
        hit = mesh.ray.intersects_any(np.concatenate(origins), np.concatenate(directions))
    counts = np.bincount(owner, minlength=len(parts))
    escaped = np.bincount(owner, weights=(~hit).astype(float), minlength=len(parts))
    has = counts > 0
    out[has] = escaped[has] / counts[has]
    return out
