"""Palm poses for the ``rlg`` placer and their ranking.

Two kinds: poses *facing* the part (the approach direction turned toward the part's centre from many
directions and rolls, moved in by conservative advancement until the palm nearly touches the object)
and poses *anchored* by the Prop-1 finger (its pad on a part point at a sampled posture, rolled about
the surface normal). Ranking: part points in every finger's workspace sphere less the rest of the
object in them, then the sampled reach (voxel grids), poses where the last finger cannot push against
the others last, the best re-ranked by the exact sampled reach (k-d trees).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from gbc_framework.hands.collision import HandCollider
from gbc_framework.wrench import tangent_frames

RANK_POINTS = 512
"""Part (and other-part) points on which palm poses are ranked by the finger spheres ..."""
GRID_POINTS = 192
"""... and the part points on which they are ranked by the sampled reach (voxel grids)."""
OPPOSITION = 0.3
"""Cosine: the last finger must be able to push at most ~73° off the others' mean inward normal."""


def in_spheres(points: np.ndarray, centres: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """(K, n, N) whether point j of finger f (``points`` (n, N, 3)) lies in that finger's sphere at pose k
    (``centres`` (K, n, 3), ``radii`` (n,)); squared distances through one batched product."""
    cross = np.matmul(
        np.ascontiguousarray(centres.transpose(1, 0, 2)), np.ascontiguousarray(points.transpose(0, 2, 1))
    ).transpose(1, 0, 2)
    d2 = (centres**2).sum(axis=2)[:, :, None] + (points**2).sum(axis=2)[None] - 2.0 * cross
    return d2 < (radii**2)[None, :, None]


def interleave(a: list, b: list) -> list:
    """a[0], b[0], a[1], b[1], ... then the rest of the longer list."""
    out = [x for pair in zip(a, b) for x in pair]
    return out + a[len(b) :] + b[len(a) :]


def rotations_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rotation matrices (K, 3, 3) taking each unit vector ``a[k]`` to ``b[k]`` (the shortest turn)."""
    axis = np.cross(a, b)
    sin = np.linalg.norm(axis, axis=1)
    cos = np.einsum("kj,kj->k", a, b)
    perp, _ = tangent_frames(a)  # any axis perpendicular to a, for the antiparallel case
    axis = np.where((sin < 1e-9)[:, None], perp, axis / np.maximum(sin, 1e-12)[:, None])
    return Rotation.from_rotvec(axis * np.arctan2(sin, cos)[:, None]).as_matrix()


def fibonacci_directions(count: int) -> np.ndarray:
    """``count`` nearly uniform unit directions."""
    i = np.arange(count) + 0.5
    phi = np.arccos(1.0 - 2.0 * i / count)
    theta = np.pi * (1.0 + 5.0**0.5) * i
    return np.stack([np.cos(theta) * np.sin(phi), np.sin(theta) * np.sin(phi), np.cos(phi)], axis=1)


class PalmPoses:
    """Palm-pose generation and ranking for one hand (resolved once, at ``bind``)."""

    def __init__(
        self, hand, params, workspaces, maps, meeting: dict[tuple[str, ...], np.ndarray], orders: list[list[str]]
    ):
        self.hand = hand
        self.params = params
        self.workspaces = workspaces
        self.maps = maps
        self.meeting = meeting  # where each finger set's tips close
        self.centres = [
            np.asarray(hand.desc.approach_point, float),
            self.meeting[tuple(orders[0])],
        ]  # put on the part's centre
        self.finger = {f.name: f for f in hand.fingers}

    def facing(self, collider: HandCollider, centre: np.ndarray, size: float, rng: np.random.Generator) -> np.ndarray:
        """Wrist poses (K, 4, 4) facing ``centre`` from many directions, moved in until the palm nearly touches."""
        p = self.params
        hand = self.hand
        toward = -fibonacci_directions(p.directions)  # the hand moves along these
        base = rotations_between(
            np.broadcast_to(hand.desc.approach_direction / np.linalg.norm(hand.desc.approach_direction), toward.shape),
            toward,
        )
        rolls = np.linspace(0.0, 2 * np.pi, p.rolls, endpoint=False) + rng.uniform(0, 2 * np.pi / p.rolls)
        poses = []
        start = size + 0.3  # well outside the object
        for d, r0, roll, point in (
            (d, r0, roll, point) for d, r0 in zip(toward, base) for roll in rolls for point in self.centres
        ):
            rot = Rotation.from_rotvec(roll * d).as_matrix() @ r0
            pose = np.eye(4)
            pose[:3, :3] = rot
            s = start
            for _ in range(30):  # conservative advancement along d
                pose[:3, 3] = centre - s * d - rot @ point
                gap = collider.palm_gap(pose)
                if gap <= p.palm_margin + 1e-4 or s <= 0.0:
                    break
                s = max(0.0, s - (gap - p.palm_margin))
            if gap < 0.0:
                continue
            for back in p.standoffs:  # touching, and backed off for fingertip grasps
                moved = pose.copy()
                moved[:3, 3] = centre - (s + back) * d - rot @ point
                poses.append(moved)
        return np.array(poses).reshape(-1, 4, 4)

    def anchored(
        self, order, collider: HandCollider, points: np.ndarray, normals: np.ndarray, rng: np.random.Generator
    ) -> np.ndarray:
        """Wrist poses (K, 4, 4) that put the Prop-1 finger's pad on a part point: a sampled posture of
        that finger whose pad faces the other fingers' meeting point, its pad normal turned against the
        surface normal, rolled about it; poses whose palm cuts into the object are dropped. A finger with
        a small workspace (a 3-DOF thumb) reaches the part from these even when no pose facing the part's
        centre gives it a point."""
        p = self.params
        if p.anchored <= 0:
            return np.zeros((0, 4, 4))
        reach = self.maps[order[-1]]
        meet = self.meeting[tuple(order)]
        toward = meet - reach.positions
        facing = np.einsum(
            "sj,sj->s", reach.normals, toward / np.maximum(np.linalg.norm(toward, axis=1, keepdims=True), 1e-12)
        )
        pool = np.flatnonzero(facing > np.cos(np.radians(30.0)))
        if len(pool) == 0:
            pool = np.argsort(-facing)[:64]
        rolls = min(p.rolls, p.anchored)
        count = max(1, p.anchored // rolls)
        at = rng.choice(len(points), size=count, replace=len(points) < count)
        sample = rng.choice(pool, size=count)
        want = np.repeat(-normals[at], rolls, axis=0)  # pad normal in the world: against the surface normal
        align = rotations_between(np.repeat(reach.normals[sample], rolls, axis=0), want)
        roll = (np.tile(np.arange(rolls) / rolls, count) + rng.uniform(0, 1.0 / rolls, count * rolls)) * 2 * np.pi
        rot = Rotation.from_rotvec(want * roll[:, None]).as_matrix() @ align
        pad_at = np.repeat(points[at] + self.finger[order[-1]].pad_radius * normals[at], rolls, axis=0)
        poses = np.tile(np.eye(4), (len(rot), 1, 1))
        poses[:, :3, :3] = rot
        poses[:, :3, 3] = pad_at - np.einsum("kij,kj->ki", rot, np.repeat(reach.positions[sample], rolls, axis=0))
        keep = np.array([not collider.palm_hits(pose) for pose in poses], dtype=bool)  # coal has no batched collide
        return poses[keep]

    def rank(self, order, poses, targets_all, normals, rest, ctx) -> np.ndarray:
        """Poses that put every finger's sphere on the part, best first: sphere counts less the rest of the
        object in them (on subsamples), the best re-ranked by the sampled reach."""
        p = self.params
        ws = self.workspaces
        if len(poses) == 0:
            return np.zeros(0, dtype=np.int64)
        index = [ws.fingers.index(f) for f in order]
        centres = np.einsum("kij,fj->kfi", poses[:, :3, :3], ws.centres[index]) + poses[:, None, :3, 3]  # (K, n, 3)
        count = targets_all.shape[1]
        pick = ctx.rng.choice(count, size=min(count, RANK_POINTS), replace=False)
        # rank poses by how well every finger's sphere covers the part (min over fingers of the count) ...
        score = in_spheres(targets_all[:, pick], centres, ws.radii[index]).sum(axis=2).min(axis=1)
        # ... less the rest of the object inside those spheres (fingers reaching there would hit it)
        crowd = np.zeros(len(poses))
        if len(rest):
            few = rest[ctx.rng.choice(len(rest), size=min(len(rest), RANK_POINTS), replace=False)]
            crowd = (
                in_spheres(np.broadcast_to(few, (len(order),) + few.shape), centres, ws.radii[index])
                .sum(axis=2)
                .max(axis=1)
            )
            crowd = crowd * len(rest) / len(few) * len(pick) / count  # on the same scale as ``score``
        ranked = np.flatnonzero(score > 0)
        if len(ranked) == 0:
            return ranked
        # then by the sampled reach (voxel grid: position and pad direction) of every finger on a subsample;
        # a pose where some finger reaches no point is dropped
        few = pick[:GRID_POINTS]
        n = len(order)
        reach = np.ones((len(ranked), n, len(few)), dtype=bool)
        graded = np.zeros(n, dtype=bool)
        rot, trans = poses[ranked, :3, :3], poses[ranked, :3, 3]
        local_d = np.einsum("kji,pj->kpi", rot, -normals[few])
        for i, name in enumerate(order):
            grid = self.maps[name].grid
            if grid is None or len(self.hand.finger_dofs(name)) < 3:  # few DOFs: the wrist correction widens the reach
                continue
            graded[i] = True
            local_t = np.einsum("kji,kpj->kpi", rot, targets_all[i, few][None] - trans[:, None])
            reach[:, i] = grid.reachable(local_t.reshape(-1, 3), local_d.reshape(-1, 3)).reshape(len(ranked), -1)
        counts = reach.sum(axis=2)  # (K, n)
        good = (
            counts[:, graded].min(axis=1) * len(pick) / max(len(few), 1)
            if graded.any()
            else score[ranked].astype(float)
        )
        keep = good > 0
        ranked, good, reach, counts = ranked[keep], good[keep], reach[keep], counts[keep]
        # opposition: some point the last finger reaches must push against the others' mean surface normal
        # (fingers on one side only cannot be force closure); poses without it go to the end
        opposed = np.ones(len(ranked), dtype=bool)
        if graded[-1] and graded[:-1].any() and len(ranked):
            means = (
                np.einsum("kip,pj->kij", reach[:, :-1].astype(float), normals[few])
                / np.maximum(counts[:, :-1], 1)[..., None]
            )
            mean = means[:, graded[:-1]].sum(axis=1)
            mean /= np.maximum(np.linalg.norm(mean, axis=1, keepdims=True), 1e-12)
            push = -np.einsum("pj,kj->kp", normals[few], mean)  # (K, points): the last finger's push along −mean
            opposed = np.where(reach[:, -1], push, -1.0).max(axis=1) > OPPOSITION
        key = -(good - p.crowd_weight * crowd[ranked]) + ctx.rng.random(len(ranked)) * 0.5
        ranked = ranked[np.lexsort((key, ~opposed))]
        # the best of them re-ranked by the sampled reach itself (position and pad direction) on a subsample
        top = ranked[: p.rerank]
        if len(top) > 1:
            points = targets_all[0] - self.finger[order[0]].pad_radius * normals
            sub = ctx.rng.choice(len(points), size=min(256, len(points)), replace=False)
            reach_count = np.zeros((len(top), len(order)))
            rot = poses[top][:, :3, :3]
            for i, name in enumerate(order):
                finger = self.finger[name]
                tol = p.reach_tolerance if len(self.hand.finger_dofs(name)) >= 3 else p.low_dof_tolerance
                local_t = np.einsum("kji,kpj->kpi", rot, targets_all[i, sub][None] - poses[top][:, None, :3, 3])
                local_d = np.einsum("kji,pj->kpi", rot, -normals[sub])
                ok, _ = self.maps[name].feasible(
                    local_t.reshape(-1, 3), local_d.reshape(-1, 3), tol, np.radians(finger.pad_angle)
                )
                reach_count[:, i] = ok.reshape(len(top), -1).sum(axis=1)
            good = reach_count.min(axis=1) - p.crowd_weight * crowd[top] * len(sub) / len(pick)
            top = top[np.argsort(-good + ctx.rng.random(len(top)) * 0.5)]
            ranked = np.concatenate([top, ranked[p.rerank :]])
        return ranked
