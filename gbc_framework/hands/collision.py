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

    @classmethod
    def of(cls, mesh: trimesh.Trimesh) -> "ObjectCollider":
        """The collider of this mesh, shared by the stages of one run (the hand stage and the approach
        of each grasp): the last one built is reused while the mesh is the same object with the same
        content (trimesh's content hash, so a mesh edited in place gets a new BVH)."""
        key = (id(mesh), hash(mesh))
        if _LAST_OBJECT[0] != key:
            _LAST_OBJECT[:] = [key, cls(mesh)]
        return _LAST_OBJECT[1]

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
        self._dres = coal.DistanceResult()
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


_LAST_OBJECT: list = [None, None]
"""(key, collider) of the last object built: a BVH of a 100k-face scan takes 0.2 s to build."""


@dataclass(frozen=True)
class HandCheck:
    """A whole-hand check at one configuration: which shapes hit the object (or the support plane),
    which pairs of links of different fingers hit each other, and the clearance of the free links."""

    object_hits: tuple[str, ...]
    self_hits: tuple[tuple[str, str], ...]
    clearance: float

    @property
    def free(self) -> bool:
        return not self.object_hits and not self.self_hits

    def reason(self) -> str:
        if self.object_hits:
            return f"links hit the object: {', '.join(sorted(set(self.object_hits)))}"
        if self.self_hits:
            return f"links hit each other: {', '.join(f'{a}/{b}' for a, b in self.self_hits)}"
        return ""


class HandCollider:
    """coal checks of one hand's collision shapes against one object (BVH built once), an optional
    support plane (z ≥ height in the object frame), and between links of different fingers.

    A fingertip in contact touches the object by design: its distal shapes may touch the object only
    within ``allowance`` of the finger's contact point and ``max_depth`` deep (coal's contact points
    and penetration depths are checked), and its pad sphere must not sink in by more than 20 % of its
    radius. Every shape's centre must lie outside
    a watertight object (BVH checks see surfaces only)."""

    def __init__(self, hand, mesh: trimesh.Trimesh, support_height: float | None = None):
        import coal

        self._coal = coal
        self.hand = hand
        self.object = ObjectCollider.of(mesh)
        self.plane = (
            None if support_height is None else coal.Halfspace(np.array([0.0, 0.0, 1.0]), float(support_height))
        )
        self._identity = coal.Transform3s()
        self._quick = coal.CollisionRequest()
        self._detailed = coal.CollisionRequest()
        self._detailed.num_max_contacts = 64
        self._dreq = coal.DistanceRequest()
        self._dres = coal.DistanceResult()
        owner = {}
        depth = {}
        for f, links in hand.finger_links.items():
            for k, link in enumerate(reversed(links)):  # palm side first
                owner[link], depth[link] = f, k
        self.owner = [owner.get(s.link, "palm") for s in hand.shapes]
        self._palm = [i for i, s in enumerate(hand.shapes) if s.link == hand.desc.palm_link]
        distal: dict[str, set[str]] = {}
        with_shapes = {s.link for s in hand.shapes}
        for f in (
            hand.fingers
        ):  # the two links nearest the tip that carry geometry (e.g. the pad sphere and the last phalanx)
            distal[f.name] = set([link for link in hand.finger_links[f.name] if link in with_shapes][:2])
        self.distal = distal
        shapes = hand.shapes
        pairs = []
        for a in range(len(shapes)):
            for b in range(a + 1, len(shapes)):
                oa, ob = self.owner[a], self.owner[b]
                if oa == ob:
                    continue
                if "palm" in (oa, ob):  # a finger's first two links sit on the palm
                    link = shapes[b].link if oa == "palm" else shapes[a].link
                    if depth.get(link, 0) < 2:
                        continue
                pairs.append((a, b))
        self.pairs = pairs
        self.centres_local = (
            np.stack([s.local[:3, :3] @ s.centre + s.local[:3, 3] for s in shapes]) if shapes else np.zeros((0, 3))
        )

    def _transform(self, pose: np.ndarray):
        return self._coal.Transform3s(
            np.ascontiguousarray(pose[:3, :3], dtype=float), np.ascontiguousarray(pose[:3, 3], dtype=float)
        )

    def _inside(self, poses: np.ndarray) -> np.ndarray:
        if not self.object.watertight:
            return np.zeros(len(poses), dtype=bool)
        local = np.array([s.centre for s in self.hand.shapes])
        if len(poses) != len(local):  # a subset of the shapes: their own centres are not tracked, use the origins
            return self.object.mesh.contains(poses[:, :3, 3])
        centres = np.einsum("sij,sj->si", poses[:, :3, :3], local) + poses[:, :3, 3]
        return self.object.mesh.contains(centres)

    def posture(self, q: np.ndarray) -> np.ndarray:
        """Palm-frame poses (S, 4, 4) of every shape at DOF vector ``q`` (one FK pass, reused by ``valid``)."""
        return self.hand.shape_poses(q, np.eye(4))

    def palm_gap(self, wrist: np.ndarray) -> float:
        """Smallest distance (m) between the palm's shapes at ``wrist`` and the object (negative: inside)."""
        coal = self._coal
        gap = np.inf
        for i in self._palm:
            shape = self.hand.shapes[i]
            self._dres.clear()
            coal.distance(
                shape.geometry,
                self._transform(wrist @ shape.local),
                self.object.bvh,
                self._identity,
                self._dreq,
                self._dres,
            )
            gap = min(gap, self._dres.min_distance)
        return float(gap)

    def palm_hits(self, wrist: np.ndarray) -> bool:
        """The palm's shapes at ``wrist`` touch the object surface."""
        coal = self._coal
        res = coal.CollisionResult()
        for i in self._palm:
            shape = self.hand.shapes[i]
            res.clear()
            if coal.collide(
                shape.geometry, self._transform(wrist @ shape.local), self.object.bvh, self._identity, self._quick, res
            ):
                return True
        return False

    def proximal_clear(self, finger: str, q: np.ndarray, wrist: np.ndarray) -> np.ndarray:
        """(B,) True where the finger's links other than its distal ones (which touch by design) are
        clear of the object surface, for DOF vectors q (B, dofs): a quick filter before IK."""
        coal = self._coal
        q = np.atleast_2d(q)
        idx = [
            i
            for i, owner in enumerate(self.owner)
            if owner == finger and self.hand.shapes[i].link not in self.distal.get(finger, ())
        ]
        ok = np.ones(len(q), dtype=bool)
        if not idx:
            return ok
        links = self.hand.link_poses(q)
        res = coal.CollisionResult()
        for i in idx:
            shape = self.hand.shapes[i]
            world = wrist[None] @ links[shape.link] @ shape.local  # (B, 4, 4)
            for b in np.flatnonzero(ok):
                res.clear()
                if coal.collide(
                    shape.geometry, self._transform(world[b]), self.object.bvh, self._identity, self._quick, res
                ):
                    ok[b] = False
        return ok

    def finger_free(self, q: np.ndarray, wrist: np.ndarray, finger: str) -> bool:
        """The shapes of one finger touch neither the object nor the support plane (nor are inside it)."""
        coal = self._coal
        poses = self.hand.shape_poses(q, wrist)
        res = coal.CollisionResult()
        mine = [i for i, owner in enumerate(self.owner) if owner == finger]
        for i in mine:
            t = self._transform(poses[i])
            for other in (self.object.bvh, self.plane):
                if other is None:
                    continue
                res.clear()
                if coal.collide(self.hand.shapes[i].geometry, t, other, self._identity, self._quick, res):
                    return False
        return not (self._inside(poses[mine]).any() if mine else False)

    def valid(
        self, q: np.ndarray, wrist: np.ndarray, posture: np.ndarray | None = None, containment: bool = True
    ) -> bool:
        """Quick verdict: no shape touches the object, the plane or another finger. ``posture`` (from
        :meth:`posture`) skips the FK; ``containment=False`` skips the inside test, for states of a
        motion checked densely from a valid start (a shape cannot get inside without crossing the surface)."""
        coal = self._coal
        poses = wrist @ posture if posture is not None else self.hand.shape_poses(q, wrist)
        res = coal.CollisionResult()
        for s, pose in zip(self.hand.shapes, poses):
            t = self._transform(pose)
            res.clear()
            if coal.collide(s.geometry, t, self.object.bvh, self._identity, self._quick, res):
                return False
            if self.plane is not None:
                res.clear()
                if coal.collide(s.geometry, t, self.plane, self._identity, self._quick, res):
                    return False
        if containment and self._inside(poses).any():
            return False
        return not self._self_hits(poses, first_only=True)

    def _self_hits(self, poses: np.ndarray, first_only: bool = False) -> list[tuple[str, str]]:
        coal = self._coal
        shapes = self.hand.shapes
        res = coal.CollisionResult()
        hits = []
        ts = [None] * len(shapes)
        for a, b in self.pairs:
            sa, sb = shapes[a], shapes[b]
            if np.linalg.norm(poses[a][:3, 3] - poses[b][:3, 3]) > sa.radius + sb.radius:
                continue
            ts[a] = ts[a] or self._transform(poses[a])
            ts[b] = ts[b] or self._transform(poses[b])
            res.clear()
            if coal.collide(sa.geometry, ts[a], sb.geometry, ts[b], self._quick, res):
                hits.append((sa.link, sb.link))
                if first_only:
                    break
        return hits

    def check(
        self,
        q: np.ndarray,
        wrist: np.ndarray,
        contacts: dict[str, np.ndarray] | None = None,
        allowance: float = 0.025,
        max_depth: float = 0.003,
        first_hit: bool = False,
    ) -> HandCheck:
        """Full check of one configuration; ``contacts`` maps a finger in contact to its contact point.
        A contacting finger's distal links may touch the object within ``allowance`` of its contact and
        no deeper than ``max_depth`` (coal's contact points and penetration depths). ``first_hit``
        returns at the first collision (a quick rejection); the clearance is computed only for a free hand."""
        coal = self._coal
        contacts = contacts or {}
        poses = self.hand.shape_poses(q, wrist)
        hits: list[str] = []
        res = coal.CollisionResult()
        transforms = [self._transform(pose) for pose in poses]

        def done() -> bool:
            return first_hit and bool(hits)

        free_shapes = []
        for i, s in enumerate(self.hand.shapes):  # surfaces first: the cheapest and most common rejection
            finger = self.owner[i]
            touching = finger in contacts and s.link in self.distal.get(finger, ())
            res.clear()
            if coal.collide(
                s.geometry,
                transforms[i],
                self.object.bvh,
                self._identity,
                self._detailed if touching else self._quick,
                res,
            ):
                if not touching:
                    hits.append(s.link)
                else:
                    touch = [res.getContact(k) for k in range(res.numContacts())]
                    far = max((np.linalg.norm(c.pos - contacts[finger]) for c in touch), default=0.0)
                    deep = max((-c.penetration_depth for c in touch), default=0.0)
                    if far > allowance or deep > max_depth:
                        hits.append(s.link)
            elif not touching:
                free_shapes.append(i)
            if self.plane is not None:
                res.clear()
                if coal.collide(s.geometry, transforms[i], self.plane, self._identity, self._quick, res):
                    hits.append(s.link)
            if done():
                return HandCheck(tuple(hits), (), float("nan"))
        if contacts:
            centres, _ = self.hand.pad_frames(q[None] if np.ndim(q) == 1 else q)
            for f, c in zip(self.hand.fingers, centres[0]):
                if f.name not in contacts:
                    continue
                world = wrist[:3, :3] @ c + wrist[:3, 3]
                res.clear()
                sunk = coal.collide(
                    coal.Sphere(0.8 * f.pad_radius),
                    coal.Transform3s(np.eye(3), world),
                    self.object.bvh,
                    self._identity,
                    self._quick,
                    res,
                )
                if sunk or (self.object.watertight and self.object.mesh.contains(world[None])[0]):
                    hits.append(f"{f.name} pad")
                if done():
                    return HandCheck(tuple(hits), (), float("nan"))
        self_hits = tuple(self._self_hits(poses, first_only=first_hit))
        if first_hit and self_hits:
            return HandCheck(tuple(hits), self_hits, float("nan"))
        inside = self._inside(poses)
        hits += [self.hand.shapes[i].link for i in np.flatnonzero(inside)]
        clearance = np.inf
        if not hits and not self_hits:
            dres = coal.DistanceResult()
            for i in free_shapes:
                dres.clear()
                coal.distance(
                    self.hand.shapes[i].geometry, transforms[i], self.object.bvh, self._identity, self._dreq, dres
                )
                clearance = min(clearance, max(dres.min_distance, 0.0))
        return HandCheck(tuple(hits), self_hits, float(clearance))
