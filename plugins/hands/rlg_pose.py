"""One palm pose of the ``rlg`` placer: contacts in every finger's reach, the last finger placed by
Proposition 1 (or the exact test), the loops closed by IK, and the candidates checked for pad
angles, collisions and force closure."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from typing import Any

import numpy as np

from gbc_framework.hands.collision import HandCollider
from gbc_framework.hands.ik import HandIK
from gbc_framework.hands.urdf_model import UrdfHand
from gbc_framework.hands.workspace import ReachMap
from gbc_framework.records import FingerContact
from gbc_framework.stages import RunContext
from gbc_framework.wrench import force_closure, hull_quality, may_be_force_closure, separated_from_origin
from gbc_plugins.closure.wrench_basis import BETA_TOLERANCE, basis_inverses, cone_margins

from .rlg_params import RlgParams


@dataclass(frozen=True)
class BoundHand:
    """What the placer resolves once, when the pipeline is built: the hand, its fingers by name, an IK
    solver per set of contact fingers, and every finger's sampled reach."""

    params: RlgParams
    hand: UrdfHand
    finger: dict[str, Any]
    iks: dict[tuple[str, ...], HandIK]
    maps: dict[str, ReachMap]


@dataclass(frozen=True)
class PartSample:
    """The chosen part as every palm pose sees it: sampled points and normals, their wrenches (the
    contact model's, and unit point-contact ones for Prop. 1), the collider, and the counters of
    rejections by cause and of colliding links."""

    points: np.ndarray
    normals: np.ndarray
    edge_w: np.ndarray
    unit_w: np.ndarray
    collider: HandCollider
    causes: Counter
    hits: Counter


def try_pose(
    bound: BoundHand,
    sample: PartSample,
    order: list[str],
    wrist: np.ndarray,
    inside: np.ndarray,
    targets_all: np.ndarray,
    gap: float,
    ctx: RunContext,
) -> dict[str, Any] | None:
    """A hand grasp's fields at this palm pose (``wrist``), or None with the cause counted.
    ``inside`` (n, N): part points in each contact finger's workspace sphere; ``targets_all``
    (n, N, 3): the pad centre per finger and point; ``gap``: the least distance between pad centres."""
    points, normals, edge_w, unit_w = sample.points, sample.normals, sample.edge_w, sample.unit_w
    collider, causes, hits = sample.collider, sample.causes, sample.hits
    p = bound.params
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
        finger = bound.finger[name]
        # a finger with fewer than 3 DOFs reaches a surface only with the wrist's help: a wider net, IK decides
        tol = p.reach_tolerance if len(bound.hand.finger_dofs(name)) >= 3 else p.low_dof_tolerance
        ok, best = bound.maps[name].feasible(local_t, local_d, tol, np.radians(finger.pad_angle))
        r, best = r[ok], best[ok]
        if len(r) == 0:
            causes[f"no part point in the {name}'s sampled reach"] += 1
            return None
        if len(r) > p.per_finger:
            keep = rng.choice(len(r), size=p.per_finger, replace=False)
            r, best = r[keep], best[keep]
        clear = collider.proximal_clear(
            name, bound.maps[name].q[best], wrist
        )  # the finger's other links, at the seed posture, must clear the object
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
    pads = (
        points + gap / 2.0 * normals
    )  # pad-sphere centres (the largest pad): kept ``gap`` apart, so pads on opposite sides of a
    # thin stem may be close in contact points
    sets = draw_sets(reach[: n - 1], pads, gap, p.sets, rng)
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
        apart = (
            np.linalg.norm(pads[last][None, :, None] - pads[sets[rank]][:, None], axis=3).min(axis=2) > gap
        )  # (T, N)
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
    q0 = np.tile(bound.hand.open_q, (b, 1))  # fingers not in contact stay open
    for i, name in enumerate(order):  # start each finger from its nearest reachable sample
        dofs = bound.hand.finger_dofs(name)
        q0[:, dofs] = bound.maps[name].q[seeds[i, contacts[:, i]]][:, dofs]
    result = bound.iks[tuple(order)].solve(
        np.tile(wrist, (b, 1, 1)), q0, targets, directions, iterations=p.ik_iterations
    )
    pad_limit = np.radians([bound.finger[name].pad_angle for name in order])
    reached = (result.error < p.ik_tolerance).all(axis=1)
    aligned = (result.angle <= pad_limit[None]).all(axis=1)
    causes["IK does not reach the contacts"] += int((~reached).sum())
    causes["contact outside a pad"] += int((reached & ~aligned).sum())
    for i in np.flatnonzero(reached & aligned):
        idx = contacts[i]
        touch = {name: points[j] for name, j in zip(order, idx)}
        check = collider.check(
            result.q[i], result.wrist[i], touch, p.contact_allowance, p.contact_depth, first_hit=True
        )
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
        fcs = tuple(
            FingerContact(name, bound.finger[name].tip_link, points[j], normals[j]) for name, j in zip(order, idx)
        )
        return dict(
            hand=bound.params.hand,
            success=True,
            wrist_pose=result.wrist[i],
            joints=bound.hand.joint_values(result.q[i]),
            contacts=fcs,
            force_closure=True,
            epsilon=float(eps),
            clearance=check.clearance,
            method=f"rlg+{chosen[i][2]}",
            dofs=tuple(float(v) for v in result.q[i]),
            pad_angles={name: float(np.degrees(a)) for name, a in zip(order, result.angle[i])},
            base_link=bound.hand.desc.palm_link,
            open_joints=bound.hand.joint_values(bound.hand.open_q),
            approach_direction=tuple(float(v) for v in bound.hand.desc.approach_direction),
        )
    return None


def draw_sets(
    reach: list[np.ndarray], points: np.ndarray, gap: float, count: int, rng: np.random.Generator, tries: int = 16
) -> np.ndarray:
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
