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
from pathlib import Path
from collections import Counter

import numpy as np
import trimesh
from pydantic import Field

from gbc_framework import PluginParams, StagePlugin, hookimpl
from gbc_framework.contacts import sample_surface, unusable_part
from gbc_framework.errors import ConfigError
from gbc_framework.records import ClosureResult, FingerContact, HandGrasp, ObjectModel, Part
from gbc_framework.stages import RunContext
from gbc_framework.wrench import (contact_wrenches, force_closure, friction_cone_edges, hull_quality, may_be_force_closure,
                                  separated_from_origin, soft_contact_wrenches)
from gbc_plugins.closure.wrench_basis import BETA_TOLERANCE, basis_inverses, cone_margins

from gbc_framework.hands.collision import HandCollider
from gbc_framework.hands.loading import is_description_path, resolve_hand
from gbc_framework.hands.ik import HandIK
from .palm_poses import PalmPoses, in_spheres, interleave
from gbc_framework.hands.workspace import finger_workspaces, reach_maps


class RlgParams(PluginParams):
    hand: str = Field("dlr", description="a registered hand (see `gbc plugins`) or the path of a hand description YAML")
    fingers: int = Field(0, ge=0, le=10, description="fingers in contact (0: every finger of the hand)")
    mu: float = Field(0.5, gt=0.0, le=5.0, description="Coulomb friction coefficient")
    cone_edges: int = Field(8, ge=3, le=64, description="edges of each linearized friction cone")
    samples: int = Field(3000, ge=100, le=200_000, description="surface points sampled on the part")
    directions: int = Field(24, ge=1, le=500, description="approach directions tried around the part")
    rolls: int = Field(8, ge=1, le=72, description="rolls of the hand about each approach direction")
    standoffs: tuple[float, ...] = Field((0.0, 0.02), description="each palm pose moved in until the palm nearly touches is also tried backed off by these distances (m)")
    anchored: int = Field(384, ge=0, le=100_000, description="more palm poses anchored on the part by the Prop-1 finger: its pad on a part point, "
                          "facing the surface, at a sampled posture facing the other fingers, rolled about the normal (0: off)")
    per_finger: int = Field(64, ge=1, le=100_000, description="reachable contact candidates kept per finger and palm pose")
    sets: int = Field(96, ge=1, le=10_000, description="random contact sets of fingers 1..n-1 per palm pose")
    closures: int = Field(12, ge=1, le=1000, description="certified grasps per palm pose passed to IK")
    last_candidates: int = Field(256, ge=1, le=100_000, description="part points tried for the n-th finger per palm pose")
    crowd_weight: float = Field(1.0, ge=0.0, description="palm poses are ranked by part points in the finger spheres minus this × other-part points")
    rerank: int = Field(96, ge=0, le=10_000, description="best palm poses (by the spheres) re-ranked by the sampled reach")
    max_poses: int = Field(80, ge=1, description="budget: palm poses tried with every finger (each fallback: fallback_share of it); deterministic")
    fallback_share: float = Field(0.5, gt=0.0, le=10.0, description="each fallback with one finger fewer gets this share of max_poses")
    max_seconds: float = Field(30.0, gt=0.0, description="guard: wall time (s) after which the search stops whatever the pose budget")
    ik_iterations: int = Field(60, ge=1, le=1000, description="IK iterations per batch")
    reach_tolerance: float = Field(0.003, gt=0.0, description="a contact's pad centre must lie this close to a sampled reachable one (m)")
    low_dof_tolerance: float = Field(0.03, gt=0.0, description="the same for fingers with fewer than 3 DOFs (the wrist correction closes the gap)")
    ik_tolerance: float = Field(1e-3, gt=0.0, description="pad centre to target distance accepted (m)")
    contact_allowance: float = Field(0.025, gt=0.0, description="a pad's link may touch the object this close to its contact (m)")
    contact_depth: float = Field(0.003, ge=0.0, description="... and this deep at most (m)")
    palm_margin: float = Field(0.005, ge=0.0, description="palm stops this far from the object while moving in (m)")
    support_height: float | None = Field(None, description="a support plane z = height under the object (object frame), or none")
    fewer_fingers: bool = Field(True, description="if no placement uses every finger, try again with one finger fewer, down to 3 (free fingers kept open and clear)")
    torsion: float = Field(0.0, ge=0.0, le=0.1, description="soft-finger torsional friction (m: torsional moment per unit normal force); 0 = point contacts")
    adaptive_roles: bool = Field(False, description="per palm pose, the finger reaching the most part points is placed by Prop. 1 (default: the thumb, as in the paper)")
    exact_fallback: bool = Field(True, description="test the n-th finger with the exact LP when Prop. 1 certifies no candidate")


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
            raise ConfigError("stages.hand.params", [f"fingers: hand {self.hand.name!r} has {len(self.hand.fingers)} fingers, {n} asked"])
        names = [f.name for f in self.hand.fingers]
        last = "thumb" if "thumb" in names[:n] else names[n - 1]  # the opposing finger closes the grasp
        self.order = [x for x in names[:n] if x != last] + [last]
        self.orders = [self.order]
        while self.params.fewer_fingers and len(self.orders[-1]) > 3:  # fallbacks: one finger fewer each (the last non-thumb one stays open)
            self.orders.append(self.orders[-1][:-2] + self.orders[-1][-1:])
        self.iks = {tuple(o): HandIK(self.hand, o) for o in self.orders}
        self.workspaces = finger_workspaces(self.hand)
        self.maps = reach_maps(self.hand)
        self.palm_poses = PalmPoses(self.hand, self.params, self.workspaces, self.maps, self.orders)

    # ------------------------------------------------------------------ helpers

    def _failure(self, reason: str, stats: dict | None = None) -> HandGrasp:
        return HandGrasp(hand=self.params.hand, success=False, wrist_pose=np.eye(4), joints={}, reason=reason, method="rlg", stats=stats or {})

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
            return self._failure(f"not graspable by {self.hand.name}: {len(self.order)} point contacts with friction cannot be force closure in 3-D "
                                 "(nothing resists torsion about the line between them): set the rlg parameter torsion > 0 for soft-finger pads")
        points, normals, _ = sample_surface(obj, part, p.samples, ctx.rng)
        extents = np.sort(trimesh.bounds.oriented_bounds(points)[1])  # the tightest box: its thinnest side must fit
        ws = self.workspaces
        if extents[0] > ws.aperture:
            return self._failure(f"not graspable by {self.hand.name}: part {extents[0]:.3f} m > max aperture {ws.aperture:.3f} m")
        if extents[-1] < 2.0 * ws.pad_radius:
            return self._failure(f"not graspable by {self.hand.name}: part {extents[-1]:.4f} m < pad size {2 * ws.pad_radius:.4f} m")
        collider = HandCollider(self.hand, obj.mesh, p.support_height)
        if not collider.object.watertight:
            ctx.warn("the object is not watertight: hand links are checked against its surface only (a link wholly inside is not detected)")
        centre = points.mean(axis=0)
        poses = self.palm_poses.facing(collider, centre, float(extents[-1]), ctx.rng)
        if len(poses) == 0:
            return self._failure(f"no palm pose of {self.hand.name} clears the object", {"seconds": time.perf_counter() - start})
        others = np.setdiff1d(np.arange(len(obj.mesh.faces)), part.face_ids)
        rest = np.zeros((0, 3))
        if len(others) and obj.mesh.area_faces[others].sum() > 0:
            area = obj.mesh.area_faces
            count = int(min(p.samples, p.samples * area[others].sum() / max(area[part.face_ids].sum(), 1e-12)))
            if count > 0:
                rest = obj.mesh.triangles_center[others[ctx.rng.choice(len(others), size=count, p=area[others] / area[others].sum())]]
        cones = friction_cone_edges(normals, p.mu, p.cone_edges)
        point_w = contact_wrenches(points, cones, obj.center_of_mass, obj.torque_scale)  # (N, m, 6)
        unit_w = point_w / np.linalg.norm(point_w, axis=2, keepdims=True)  # Prop. 1 on point contacts: sound for soft ones too
        edge_w = soft_contact_wrenches(points, normals, cones, obj.center_of_mass, obj.torque_scale, p.torsion) if p.torsion > 0 else point_w
        causes: Counter = Counter()
        hits: Counter = Counter()  # colliding links, reported in stats
        tried = 0
        deadline = start + p.max_seconds  # a guard: the pose budgets below keep results independent of the machine's load
        spare = 0  # poses an attempt did not use (its ranked list was shorter) go to the next one
        for attempt, order in enumerate(self.orders):
            budget = spare + (p.max_poses if attempt == 0 else max(1, int(p.max_poses * p.fallback_share)))  # the full hand first, then each fallback
            grasp, n_tried = self._search(order, obj, poses, points, normals, rest, edge_w, unit_w, cones, collider, causes, hits, deadline, ctx, budget)
            tried += n_tried
            spare = budget - n_tried
            if grasp is not None:
                model = f"soft finger, torsion {p.torsion:g} m" if p.torsion > 0 else "point contact with friction"
                return HandGrasp(**{**grasp, "stats": {**self._stats(poses, tried, start, causes, hits), "fingers_in_contact": len(order),
                                                       "contact_model": model, "mu": p.mu}})
        summary = ", ".join(f"{v}× {c}" for c, v in causes.most_common() if v) or "no palm pose puts every finger's workspace on the part"
        fingers = " or ".join(str(len(o)) for o in self.orders)
        return self._failure(f"no collision-free force-closure placement of {self.hand.name} ({fingers} fingers) in {tried} palm poses ({summary})",
                             self._stats(poses, tried, start, causes, hits))

    def _search(self, order, obj, poses, points, normals, rest, edge_w, unit_w, cones, collider, causes, hits, deadline, ctx, budget):
        """Palm poses in ranked order for one set of contact fingers until a grasp or the deadline: the
        poses facing the part and the poses anchored by the Prop-1 finger are ranked apart and taken in turn."""
        radius = np.array([self.finger[name].pad_radius for name in order])
        targets_all = points[None, :, :] + radius[:, None, None] * normals[None]  # pad centre per finger and point (n, N, 3)
        anchored = self.palm_poses.anchored(order, collider, points, normals, ctx.rng)
        queue = interleave([poses[k] for k in self.palm_poses.rank(order, poses, targets_all, normals, rest, ctx)[:budget]],
                            [anchored[k] for k in self.palm_poses.rank(order, anchored, targets_all, normals, rest, ctx)[:budget]])
        ws = self.workspaces
        index = [ws.fingers.index(f) for f in order]
        gap = 2.0 * radius.max() + 0.001  # two pad spheres side by side, measured between their centres
        tried = 0
        for wrist in queue[:budget]:
            if time.perf_counter() > deadline:
                causes["time budget"] += 1
                break
            tried += 1
            centres = wrist[:3, :3] @ ws.centres[index].T + wrist[:3, 3:4]
            inside = in_spheres(targets_all, centres.T[None], ws.radii[index])[0]  # (n, N)
            grasp = self._try_pose(order, obj, wrist, inside, points, normals, targets_all, edge_w, unit_w, cones, gap, collider, causes, hits, ctx)
            if grasp is not None:
                return grasp, tried
        return None, tried

    def _stats(self, poses, tried, start, causes, hits) -> dict:
        return {"poses": int(len(poses)), "poses_tried": tried, "seconds": time.perf_counter() - start,
                **{f"rejected: {c}": v for c, v in causes.items() if v}, "colliding links": dict(hits.most_common(8))}

    def _try_pose(self, order, obj, wrist, inside, points, normals, targets_all, edge_w, unit_w, cones, gap, collider, causes, hits, ctx):
        p = self.params
        rng = ctx.rng
        n = len(order)
        reach = [np.flatnonzero(inside[i]) for i in range(n)]
        if any(len(r) == 0 for r in reach):
            causes["a finger's workspace misses the part"] += 1
            return None
        # sphere ∩ part, refined by the sampled reachable set (position and pad direction)
        rot, trans = wrist[:3, :3], wrist[:3, 3]
        seeds = np.full((n, len(points)), -1)
        for i, name in enumerate(order):
            r = reach[i]
            local_t = (targets_all[i, r] - trans) @ rot
            local_d = -normals[r] @ rot
            finger = self.finger[name]
            # a finger with fewer than 3 DOFs reaches a surface only with the wrist's help: a wider net, IK decides
            tol = p.reach_tolerance if len(self.hand.finger_dofs(name)) >= 3 else p.low_dof_tolerance
            ok, best = self.maps[name].feasible(local_t, local_d, tol, np.radians(finger.pad_angle))
            r, best = r[ok], best[ok]
            if len(r) == 0:
                causes[f"no part point in the {name}'s sampled reach"] += 1
                return None
            if len(r) > p.per_finger:
                keep = rng.choice(len(r), size=p.per_finger, replace=False)
                r, best = r[keep], best[keep]
            clear = collider.proximal_clear(name, self.maps[name].q[best], wrist)  # the finger's other links, at the seed posture, must clear the object
            r, best = r[clear], best[clear]
            if len(r) == 0:
                causes[f"the {name}'s links hit the object at every reachable point"] += 1
                return None
            reach[i] = r
            seeds[i, r] = best
        # the finger with the fewest reachable points is placed first, the one with the most closes the
        # grasp by Prop. 1 (its choice is the widest); ``roles`` lists finger positions in that order
        roles = np.argsort([len(r) for r in reach], kind="stable") if p.adaptive_roles else np.arange(n)
        reach = [reach[r] for r in roles]
        # fingers 1..n-1: random contacts in sphere ∩ part, each apart from the fingers already placed
        pads = points + gap / 2.0 * normals  # pad-sphere centres (the largest pad): kept ``gap`` apart, so pads on opposite sides of a thin stem may be close in contact points
        sets = _draw_sets(reach[: n - 1], pads, gap, p.sets, rng)
        if len(sets) == 0:
            causes["contacts of fingers 1..n-1 too close"] += 1
            return None
        last = reach[n - 1]
        if len(last) > p.last_candidates:
            last = rng.choice(last, size=p.last_candidates, replace=False)
        chosen = []
        if n >= 4:  # two contacts' wrenches span 5 dimensions only: Prop. 1 needs n − 1 ≥ 3 contacts for a 6-D basis
            inverses, volumes = basis_inverses(unit_w[sets].reshape(len(sets), -1, 6), 2)
            rank = np.argsort(-volumes.max(axis=1))  # the paper's basis-volume quality
            rank = rank[volumes[rank].max(axis=1) > 0][: p.closures * 2]
            # the n-th finger by Proposition 1, every ranked set against every candidate at once
            beta = np.einsum("tbij,nmj->tbnmi", inverses[rank], unit_w[last])  # (T, bases, N, m, 6)
            apart = np.linalg.norm(pads[last][None, :, None] - pads[sets[rank]][:, None], axis=3).min(axis=2) > gap  # (T, N)
            margin = np.where(apart, cone_margins(beta, False).max(axis=1), -np.inf)
            if not (margin > BETA_TOLERANCE).any():
                margin = np.where(apart, cone_margins(beta, True).max(axis=1), -np.inf)  # edge pairs: still sound
            for t in np.argsort(-margin.max(axis=1)):
                if margin[t].max() > BETA_TOLERANCE and len(chosen) < p.closures:
                    chosen.append((sets[rank[t]], int(last[np.argmax(margin[t])]), "prop1"))
        else:
            rank = np.arange(len(sets))
            apart = np.linalg.norm(pads[last][None, :, None] - pads[sets][:, None], axis=3).min(axis=2) > gap
        if not chosen and (p.exact_fallback or n <= 3):
            # the exact test: every (set, candidate) pair at once through vectorized necessary
            # conditions and a separating-hyperplane search, then the LP on the survivors
            top = rank[: 8 if n <= 3 else 4]
            tt, cc = np.nonzero(apart[: len(top)])
            if len(tt):
                idx = np.concatenate([sets[top][tt], last[cc][:, None]], axis=1)  # (G, n)
                w = edge_w[idx].reshape(len(idx), -1, 6)
                alive = may_be_force_closure(w) & ~separated_from_origin(w)
                survivors = np.flatnonzero(alive)
                for g in survivors[rng.permutation(len(survivors))][: p.closures * 3]:
                    if force_closure(w[g]):
                        chosen.append((idx[g, :-1], int(idx[g, -1]), "lp"))
                        if len(chosen) >= p.closures:
                            break
        if not chosen:
            causes["no force-closure contact for the last finger"] += 1
            return None
        by_role = np.array([np.append(s, c) for s, c, _ in chosen])  # (B, n) in role order
        contacts = np.empty_like(by_role)
        contacts[:, roles] = by_role  # back to the fingers' order
        b = len(contacts)
        targets = targets_all[np.arange(n)[None, :], contacts]  # (B, n, 3)
        directions = -normals[contacts]
        q0 = np.tile(self.hand.open_q, (b, 1))  # fingers not in contact stay open
        for i, name in enumerate(order):  # start each finger from its nearest reachable sample
            dofs = self.hand.finger_dofs(name)
            q0[:, dofs] = self.maps[name].q[seeds[i, contacts[:, i]]][:, dofs]
        result = self.iks[tuple(order)].solve(np.tile(wrist, (b, 1, 1)), q0, targets, directions, iterations=p.ik_iterations)
        pad_limit = np.radians([self.finger[name].pad_angle for name in order])
        reached = (result.error < p.ik_tolerance).all(axis=1)
        aligned = (result.angle <= pad_limit[None]).all(axis=1)
        causes["IK does not reach the contacts"] += int((~reached).sum())
        causes["contact outside a pad"] += int((reached & ~aligned).sum())
        for i in np.flatnonzero(reached & aligned):
            idx = contacts[i]
            touch = {name: points[j] for name, j in zip(order, idx)}
            check = collider.check(result.q[i], result.wrist[i], touch, p.contact_allowance, p.contact_depth, first_hit=True)
            if not check.free:
                causes["collision"] += 1
                for link in check.object_hits:
                    hits[link] += 1
                for a, b in check.self_hits:
                    hits[f"{a}/{b}"] += 1
                continue
            wrenches = edge_w[idx].reshape(-1, 6)  # the real contacts, in the chosen contact model
            closed = force_closure(wrenches)
            if not closed:
                causes["exact test rejects"] += 1
                continue
            eps, _ = hull_quality(wrenches)
            fcs = tuple(FingerContact(name, self.finger[name].tip_link, points[j], normals[j])
                        for name, j in zip(order, idx))
            return dict(hand=self.params.hand, success=True, wrist_pose=result.wrist[i], joints=self.hand.joint_values(result.q[i]),
                        contacts=fcs, force_closure=True, epsilon=float(eps), clearance=check.clearance,
                        method=f"rlg+{chosen[i][2]}", dofs=tuple(float(v) for v in result.q[i]),
                        pad_angles={name: float(np.degrees(a)) for name, a in zip(order, result.angle[i])})
        return None


def _draw_sets(reach: list[np.ndarray], points: np.ndarray, gap: float, count: int, rng: np.random.Generator, tries: int = 16) -> np.ndarray:
    """``count`` contact sets (index per finger), finger i drawn from ``reach[i]`` at least ``gap`` from
    the fingers before it (``tries`` draws per set and finger; sets with no valid draw are dropped)."""
    sets = np.empty((count, len(reach)), dtype=np.int64)
    sets[:, 0] = rng.choice(reach[0], size=count)
    ok = np.ones(count, dtype=bool)
    rows = np.arange(count)
    for i in range(1, len(reach)):
        cand = rng.choice(reach[i], size=(count, tries))
        near = np.linalg.norm(points[cand][:, :, None] - points[sets[:, :i]][:, None], axis=3).min(axis=2)  # (S, T)
        good = near > gap
        sets[:, i] = cand[rows, np.argmax(good, axis=1)]
        ok &= good.any(axis=1)
    return sets[ok]


def check_hand(params: RlgParams, manager) -> list[str]:
    """The hand must be registered, or a hand description file that exists (checked when the
    pipeline is validated, before any object is read)."""
    if is_description_path(params.hand):
        return [] if Path(params.hand).is_file() else [f"hand: hand description file {params.hand!r} not found"]
    hands = manager.hands()
    if params.hand in hands:
        count = hands[params.hand].spec.fingers
        return [f"fingers: hand {params.hand!r} has {count} fingers, {params.fingers} asked"] if count and params.fingers > count else []
    return [f"hand: unknown hand {params.hand!r}; choose one of: {', '.join(hands) or '(none installed)'}, or give a hand description YAML"]


@hookimpl
def gbc_hand_placers():
    yield StagePlugin("rlg", RlgPlacer, RlgParams, "RLG placement of a real hand: workspace spheres, Prop-1 last finger, IK, coal collisions",
                      check=check_hand)
