"""Hand placer ``rlg``: put a real hand on the chosen part with the paper's Random-Loop-Generator scheme.

1. Palm poses around the part: the hand's approach direction turned toward the part's centre from
   many directions and rolls, each moved in along its approach direction until the palm is about to
   touch the object (conservative advancement with coal distances); and poses anchored by the Prop-1
   finger (its pad on a part point at a sampled posture, rolled about the normal), which a finger
   with a small workspace (a 3-DOF thumb) needs on thin parts. The two kinds are ranked apart and
   taken in turn: by the part points in every finger's sphere (less the rest of the object), then by
   the sampled reach (voxel grids of position and pad direction; a pose where a finger reaches
   nothing is dropped), poses where the last finger cannot push against the others coming last.
2. Per pose, every finger's reachable workspace is a sphere (from batched FK); fingers 1..n−1 get
   random contacts in sphere ∩ part, their pad spheres kept apart; their wrench bases are ranked by
   basis volume and the n-th finger is placed by Proposition 1 among the part points in its own
   sphere (the exact LP takes over only if ``exact_fallback`` and Prop. 1 certifies none).
3. The loops are closed by one batched IK over every DOF plus a small wrist correction (pads on the
   contacts, pad normals against the surface normals); then pad angles, coal collisions (object,
   support plane, finger against finger) and the exact force-closure test with ε decide.

The budget is ``max_seconds`` / ``max_poses``; a failed placement says why (counts per cause).
"""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import replace

import numpy as np
import trimesh

from gbc_framework import StagePlugin, hookimpl
from gbc_framework.contacts import sample_surface, unusable_part
from gbc_framework.errors import ConfigError
from gbc_framework.hands.collision import HandCollider
from gbc_framework.hands.ik import HandIK
from gbc_framework.hands.loading import resolve_hand
from gbc_framework.hands.reach_cache import cached_hand_reach
from gbc_framework.records import ClosureResult, HandGrasp, ObjectModel, Part
from gbc_framework.stages import RunContext
from gbc_framework.wrench import (
    contact_wrenches,
    friction_cone_edges,
    soft_contact_wrenches,
)

from .palm_poses import PalmPoses, in_spheres, interleave
from .rlg_params import RlgParams, check_hand
from .rlg_pose import BoundHand, PartSample, try_pose


class RlgPlacer:
    """RLG hand placement (see the module docstring)."""

    def __init__(self, params: RlgParams):
        self.params = params
        self.hand = None

    def bind(self, manager) -> None:
        """Resolve the hand once, when the pipeline is built (an unknown hand fails here)."""
        self.hand = resolve_hand(self.params.hand, manager)
        self.finger = {f.name: f for f in self.hand.fingers}
        n = self.params.fingers or len(self.hand.fingers)
        if n > len(self.hand.fingers):
            raise ConfigError(
                "stages.hand.params",
                [f"fingers: hand {self.hand.name!r} has {len(self.hand.fingers)} fingers, {n} asked"],
            )
        names = [f.name for f in self.hand.fingers]
        last = "thumb" if "thumb" in names[:n] else names[n - 1]  # the opposing finger closes the grasp
        self.order = [x for x in names[:n] if x != last] + [last]
        self.orders = [self.order]
        while (
            self.params.fewer_fingers and len(self.orders[-1]) > 3
        ):  # fallbacks: one finger fewer each (the last non-thumb one stays open)
            self.orders.append(self.orders[-1][:-2] + self.orders[-1][-1:])
        self.iks = {tuple(o): HandIK(self.hand, o) for o in self.orders}
        reach = cached_hand_reach(self.hand, self.orders)
        self.workspaces, self.maps = reach.workspaces, reach.maps
        self.palm_poses = PalmPoses(self.hand, self.params, self.workspaces, self.maps, reach.meeting, self.orders)
        self.bound = BoundHand(self.params, self.hand, self.finger, self.iks, self.maps)

    # ------------------------------------------------------------------ helpers

    def _failure(self, reason: str, stats: dict | None = None) -> HandGrasp:
        return HandGrasp(
            hand=self.params.hand,
            success=False,
            wrist_pose=np.eye(4),
            joints={},
            reason=reason,
            method="rlg",
            stats=stats or {},
        )

    # ------------------------------------------------------------------ the stage

    def place(self, obj: ObjectModel, part: Part, closure: ClosureResult, ctx: RunContext) -> HandGrasp:
        if self.hand is None:
            raise RuntimeError("rlg placer used before bind(manager): build it through gbc_framework.Pipeline")
        p = self.params
        start = time.perf_counter()
        why = unusable_part(obj, part)
        if why:
            return self._failure(f"not graspable by {self.hand.name}: {why}")
        if len(self.order) < 3 and p.torsion <= 0:
            return self._failure(
                f"not graspable by {self.hand.name}: {len(self.order)} point contacts with friction cannot be force "
                "closure in 3-D "
                "(nothing resists torsion about the line between them): set the rlg parameter torsion > 0 for "
                "soft-finger pads"
            )
        points, normals, _ = sample_surface(obj, part, p.samples, ctx.rng)
        extents = np.sort(trimesh.bounds.oriented_bounds(points)[1])  # the tightest box: its thinnest side must fit
        ws = self.workspaces
        if extents[0] > ws.aperture:
            return self._failure(
                f"not graspable by {self.hand.name}: part {extents[0]:.3f} m > max aperture {ws.aperture:.3f} m"
            )
        if extents[-1] < 2.0 * ws.pad_radius:
            return self._failure(
                f"not graspable by {self.hand.name}: part {extents[-1]:.4f} m < pad size {2 * ws.pad_radius:.4f} m"
            )
        collider = HandCollider(self.hand, obj.mesh, p.support_height)
        if not collider.object.watertight:
            ctx.warn(
                "the object is not watertight: hand links are checked against its surface only (a link wholly inside "
                "is not detected)"
            )
        centre = points.mean(axis=0)
        poses = self.palm_poses.facing(collider, centre, float(extents[-1]), ctx.rng)
        if len(poses) == 0:
            return self._failure(
                f"no palm pose of {self.hand.name} clears the object", {"seconds": time.perf_counter() - start}
            )
        others = np.setdiff1d(np.arange(len(obj.mesh.faces)), part.face_ids)
        rest = np.zeros((0, 3))
        if len(others) and obj.mesh.area_faces[others].sum() > 0:
            area = obj.mesh.area_faces
            count = int(min(p.samples, p.samples * area[others].sum() / max(area[part.face_ids].sum(), 1e-12)))
            if count > 0:
                rest = obj.mesh.triangles_center[
                    others[ctx.rng.choice(len(others), size=count, p=area[others] / area[others].sum())]
                ]
        cones = friction_cone_edges(normals, p.mu, p.cone_edges)
        point_w = contact_wrenches(points, cones, obj.center_of_mass, obj.torque_scale)  # (N, m, 6)
        unit_w = point_w / np.linalg.norm(
            point_w, axis=2, keepdims=True
        )  # Prop. 1 on point contacts: sound for soft ones too
        edge_w = (
            soft_contact_wrenches(points, normals, cones, obj.center_of_mass, obj.torque_scale, p.torsion)
            if p.torsion > 0
            else point_w
        )
        causes: Counter = Counter()
        hits: Counter = Counter()  # colliding links, reported in stats
        sample = PartSample(points, normals, edge_w, unit_w, collider, causes, hits)
        tried = 0
        deadline = (
            start + p.max_seconds
        )  # a guard: the pose budgets below keep results independent of the machine's load
        spare = 0  # poses an attempt did not use (its ranked list was shorter) go to the next one
        for attempt, order in enumerate(self.orders):
            budget = spare + (
                p.max_poses if attempt == 0 else max(1, int(p.max_poses * p.fallback_share))
            )  # the full hand first, then each fallback
            found, n_tried = self._search(order, sample, poses, rest, deadline, ctx, budget)
            tried += n_tried
            spare = budget - n_tried
            if found:
                model = f"soft finger, torsion {p.torsion:g} m" if p.torsion > 0 else "point contact with friction"
                stats = {
                    **self._stats(poses, tried, start, causes, hits),
                    "fingers_in_contact": len(order),
                    "contact_model": model,
                    "mu": p.mu,
                }
                best, *rest_grasps = [
                    HandGrasp(**grasp, stats=stats) for grasp in sorted(found, key=lambda g: -g["epsilon"])
                ]
                return replace(best, alternatives=tuple(rest_grasps))
        summary = (
            ", ".join(f"{v}× {c}" for c, v in causes.most_common() if v)
            or "no palm pose puts every finger's workspace on the part"
        )
        fingers = " or ".join(str(len(o)) for o in self.orders)
        return self._failure(
            f"no collision-free force-closure placement of {self.hand.name} ({fingers} fingers) in {tried} palm "
            f"poses ({summary})",
            self._stats(poses, tried, start, causes, hits),
        )

    def _search(self, order, sample: PartSample, poses, rest, deadline, ctx, budget) -> tuple[list[dict], int]:
        """Palm poses in ranked order for one set of contact fingers until ``grasps`` distinct grasps,
        the budget or the deadline: the poses facing the part and the poses anchored by the Prop-1 finger
        are ranked apart and taken in turn. Returns the grasps found and the poses tried."""
        points, normals, collider, causes = sample.points, sample.normals, sample.collider, sample.causes
        radius = np.array([self.finger[name].pad_radius for name in order])
        targets_all = (
            points[None, :, :] + radius[:, None, None] * normals[None]
        )  # pad centre per finger and point (n, N, 3)
        anchored = self.palm_poses.anchored(order, collider, points, normals, ctx.rng)
        queue = interleave(
            [poses[k] for k in self.palm_poses.rank(order, poses, targets_all, normals, rest, ctx)[:budget]],
            [anchored[k] for k in self.palm_poses.rank(order, anchored, targets_all, normals, rest, ctx)[:budget]],
        )
        ws = self.workspaces
        index = [ws.fingers.index(f) for f in order]
        gap = 2.0 * radius.max() + 0.001  # two pad spheres side by side, measured between their centres
        tried, found = 0, []
        for wrist in queue[:budget]:
            if time.perf_counter() > deadline:
                causes["time budget"] += 1
                break
            tried += 1
            centres = wrist[:3, :3] @ ws.centres[index].T + wrist[:3, 3:4]
            inside = in_spheres(targets_all, centres.T[None], ws.radii[index])[0]  # (n, N)
            grasp = try_pose(self.bound, sample, order, wrist, inside, targets_all, gap, ctx)
            if grasp is not None and self._distinct(grasp["wrist_pose"], found):
                found.append(grasp)
                if len(found) >= self.params.grasps:
                    break
        return found, tried

    def _distinct(self, wrist: np.ndarray, found: list[dict]) -> bool:
        """Whether ``wrist`` is at least the params' distance or angle away from every wrist found."""
        p = self.params
        for other in found:
            turn = np.clip((np.trace(wrist[:3, :3].T @ other["wrist_pose"][:3, :3]) - 1.0) / 2.0, -1.0, 1.0)
            near = np.linalg.norm(wrist[:3, 3] - other["wrist_pose"][:3, 3]) < p.distinct_distance
            if near and np.degrees(np.arccos(turn)) < p.distinct_angle:
                return False
        return True

    def _stats(self, poses, tried, start, causes, hits) -> dict:
        return {
            "poses": int(len(poses)),
            "poses_tried": tried,
            "seconds": time.perf_counter() - start,
            **{f"rejected: {c}": v for c, v in causes.items() if v},
            "colliding links": dict(hits.most_common(8)),
        }


@hookimpl
def gbc_hand_placers():
    yield StagePlugin(
        "rlg",
        RlgPlacer,
        RlgParams,
        "RLG placement of a real hand: workspace spheres, Prop-1 last finger, IK, coal collisions",
        check=check_hand,
    )
