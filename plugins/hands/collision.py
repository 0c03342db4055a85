"""Collision checks of hand links against the object with coal (BVH of the object's triangles).

coal's BVH checks test surfaces only, so a link wholly inside the object is not reported by them:
every box is also tested for containment (its centre inside the closed surface, via trimesh).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh


@dataclass(frozen=True)
class LinkCheck:
    """Per box: colliding (surface contact or inside) and the distance to the object (m, 0 if touching)."""

    names: tuple[str, ...]
    colliding: np.ndarray
    distance: np.ndarray

    @property
    def any(self) -> bool:
        return bool(self.colliding.any())


class ObjectCollider:
    """The object as a coal BVH, built once; boxes are checked against it."""

    def __init__(self, mesh: trimesh.Trimesh):
        import coal

        self._coal = coal
        self.mesh = mesh
        self.bvh = coal.BVHModelOBBRSS()
        self.bvh.beginModel(len(mesh.faces), len(mesh.vertices))
        self.bvh.addVertices(np.asarray(mesh.vertices, dtype=np.float64))
        self.bvh.addTriangles(np.asarray(mesh.faces, dtype=np.int32))
        self.bvh.endModel()
        self._identity = coal.Transform3s()
        self._creq = coal.CollisionRequest()
        self._dreq = coal.DistanceRequest()
        self.watertight = bool(mesh.is_watertight)

    def check_boxes(self, names, half_extents: np.ndarray, poses: np.ndarray) -> LinkCheck:
        """Boxes (half extents (k, 3), world poses (k, 4, 4)) against the object."""
        coal = self._coal
        k = len(poses)
        colliding = np.zeros(k, dtype=bool)
        distance = np.zeros(k)
        for i in range(k):  # one call per link, never per candidate point
            box = coal.Box(*(2.0 * np.asarray(half_extents[i], dtype=float)))
            t = coal.Transform3s(np.asarray(poses[i][:3, :3], dtype=float), np.asarray(poses[i][:3, 3], dtype=float))
            cres, dres = coal.CollisionResult(), coal.DistanceResult()
            colliding[i] = coal.collide(box, t, self.bvh, self._identity, self._creq, cres) > 0
            coal.distance(box, t, self.bvh, self._identity, self._dreq, dres)
            distance[i] = max(dres.min_distance, 0.0)
        if self.watertight:
            inside = self.mesh.contains(np.asarray(poses)[:, :3, 3])
            colliding |= inside
            distance[inside] = 0.0
        return LinkCheck(tuple(names), colliding, distance)
