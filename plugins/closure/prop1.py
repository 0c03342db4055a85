"""Closure ``prop1``: n-finger force-closure grasps by the paper's Proposition 1, vectorized.

1. Candidate contacts on the chosen part (area-uniform samples, or the part's vertices) and their
   cone-edge wrenches, computed once.
2. The first n−1 contacts: many random, well-separated sets are drawn and ranked by the volume
   |det B| of their greedy wrench basis (the paper's criterion: a wide basis leaves more room for
   the n-th finger); ``placement: random`` skips the ranking, for ablation.
3. Every candidate is tested as the n-th contact against the precomputed B⁻¹ (all its cone edges,
   and with ``variant: extended`` also edge pairs and several bases), stopping early once enough
   are certified.
4. Certified grasps are re-checked with the exact LP test and ranked by ε.

Prop-1 needs n−1 ≥ 3 non-aligned contacts, so for n = 2 or 3 the plugin says it does not apply and
falls back to exact-test sampling.
"""

from __future__ import annotations

import time
from typing import Literal

import numpy as np
from pydantic import Field

from gbc_framework import StagePlugin, hookimpl
from gbc_framework.contacts import (
    ClosureParams,
    draw_index_sets,
    evaluate_contacts,
    sample_surface,
    unusable_part,
    well_separated,
)
from gbc_framework.records import ClosureResult, ObjectModel, Part, Primitive
from gbc_framework.stages import RunContext
from gbc_framework.wrench import contact_wrenches, friction_cone_edges

from .sampling import SamplingClosure
from .wrench_basis import basis_inverses, scan_candidates

RELATIVE_MIN_VOLUME = 1e-6
"""(n−1)-sets whose basis volume is below this fraction of the round's best are treated as aligned."""


class Prop1Params(ClosureParams):
    variant: Literal["paper", "extended"] = "extended"
    """paper: one greedy basis, single cone edges; extended: several bases and edge pairs (still sound)"""
    bases: int = Field(4, ge=1, le=32)
    """bases per (n−1)-set in the extended variant"""
    placement: Literal["basis_volume", "random"] = "basis_volume"
    """how the first n−1 contacts are chosen"""
    first_sets: int = Field(64, ge=1, le=100_000)
    """(n−1)-sets drawn per round"""
    sets_tried: int = Field(4, ge=1, le=1000)
    """best sets of a round tested against all candidates"""
    candidate_source: Literal["samples", "vertices"] = "samples"
    """area-uniform samples or the part's vertices"""


class Prop1Closure:
    """Proposition-1 search for n ≥ 4; exact-test sampling for n < 4."""

    def __init__(self, params: Prop1Params):
        self.params = params
        self._fallback = SamplingClosure(params)

    def plan(self, obj: ObjectModel, part: Part, primitive: Primitive | None, ctx: RunContext) -> ClosureResult:
        prm = self.params
        problem = unusable_part(obj, part)
        if problem:
            return ClosureResult((), method=f"prop1/{prm.variant}", reason=f"no force-closure grasp: {problem}")
        if prm.fingers < 4:
            result = self._fallback.plan(obj, part, primitive, ctx)
            note = (
                f"Prop-1 does not apply to {prm.fingers} fingers (it needs n-1 >= 3 non-aligned contacts); "
                "used exact-test sampling"
            )
            ctx.warn(note)
            stats = dict(result.stats, prop1_applied=False, note=note)
            return ClosureResult(result.grasps, method="prop1 (sampling fallback)", reason=result.reason, stats=stats)
        return self._search(obj, part, ctx)

    # ------------------------------------------------------------------

    def _candidates(self, obj: ObjectModel, part: Part, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        if self.params.candidate_source == "vertices":
            vids = np.unique(obj.mesh.faces[part.face_ids])
            return obj.mesh.vertices[vids], obj.mesh.vertex_normals[vids]
        points, normals, _ = sample_surface(obj, part, self.params.candidates, rng)
        return points, normals

    def _search(self, obj: ObjectModel, part: Part, ctx: RunContext) -> ClosureResult:
        prm = self.params
        n, m = prm.fingers, prm.cone_edges
        start = time.perf_counter()
        deadline = start + prm.max_seconds
        points, normals = self._candidates(obj, part, ctx.rng)
        count = len(points)
        if count < 2 * n:
            return _nothing(
                f"part {part.label} has only {count} candidate points; {n} fingers need at least {2 * n}", start
            )
        cones = friction_cone_edges(normals, prm.mu, m)
        edges = contact_wrenches(points, cones, obj.center_of_mass, obj.torque_scale)  # (N, m, 6)
        unit = edges / np.linalg.norm(edges, axis=-1, keepdims=True)
        precompute = time.perf_counter() - start
        size = float(np.linalg.norm(part.extents)) or obj.diagonal
        min_gap = max(prm.min_separation * size, 1e-12)
        n_bases = 1 if prm.variant == "paper" else prm.bases
        pairs = prm.variant == "extended"

        found = []
        stats = {
            "prop1_applied": True,
            "candidates": count,
            "precompute_seconds": precompute,
            "sets_drawn": 0,
            "sets_tested": 0,
            "candidate_tests": 0,
            "certified": 0,
            "exact_rejections": 0,
            "first_certified_seconds": None,
            "first_grasp_seconds": None,
        }
        aligned_only = True
        while stats["sets_drawn"] < prm.max_iterations and time.perf_counter() < deadline:
            draw = min(prm.first_sets, prm.max_iterations - stats["sets_drawn"])
            stats["sets_drawn"] += draw
            sets = draw_index_sets(ctx.rng, count, draw, n - 1)
            sets = sets[well_separated(points[sets], min_gap)]
            if len(sets) == 0:
                continue
            inverses, volumes = basis_inverses(edges[sets].reshape(len(sets), (n - 1) * m, 6), n_bases)
            best = volumes[:, 0]
            usable = best > RELATIVE_MIN_VOLUME * max(best.max(), 1e-300)
            usable &= best > 0
            if not usable.any():
                continue
            aligned_only = False
            order = np.flatnonzero(usable)
            order = order[np.argsort(-best[order])] if prm.placement == "basis_volume" else ctx.rng.permutation(order)
            # every set's cheap single-edge scan first; the edge-pair scan only when none succeeded
            scans: dict[int, np.ndarray] = {}
            for use_pairs in (False, True) if pairs else (False,):
                for s in order[: prm.sets_tried]:
                    if s not in scans:
                        stats["sets_tested"] += 1
                        near = (
                            np.linalg.norm(points[:, None, :] - points[sets[s]][None, :, :], axis=2).min(axis=1)
                            < min_gap
                        )
                        scans[s] = ctx.rng.permutation(np.flatnonzero(~near))
                    need = max(prm.keep, 1)
                    hits, margins, tested = scan_candidates(
                        inverses[s][volumes[s] > 0], unit, use_pairs, scans[s], need, single=not use_pairs
                    )
                    stats["candidate_tests"] += tested
                    stats["certified"] += len(hits)
                    if len(hits) and stats["first_certified_seconds"] is None:
                        stats["first_certified_seconds"] = time.perf_counter() - start
                    for h in hits[np.argsort(-margins)][:need]:
                        idx = np.append(sets[s], h)
                        grasp = evaluate_contacts(
                            obj,
                            points[idx],
                            normals[idx],
                            prm.mu,
                            m,
                            f"prop1/{prm.variant}",
                            {"basis_volume": float(volumes[s, 0])},
                        )
                        if grasp.force_closure:
                            found.append(grasp)
                            if stats["first_grasp_seconds"] is None:
                                stats["first_grasp_seconds"] = time.perf_counter() - start
                        else:  # impossible for a sound certificate: report loudly
                            stats["exact_rejections"] += 1
                            ctx.warn(
                                "a Prop-1 certified grasp failed the exact test (numerical edge case); it was dropped"
                            )
                    if (prm.stop_after and len(found) >= prm.stop_after) or time.perf_counter() >= deadline:
                        break
                if found or time.perf_counter() >= deadline:
                    break
            if prm.stop_after and len(found) >= prm.stop_after:
                break
        found.sort(key=lambda g: -g.epsilon)
        stats["seconds"] = time.perf_counter() - start
        stats["force_closure_found"] = len(found)
        reason = ""
        if not found:
            if aligned_only and stats["sets_drawn"]:
                reason = (
                    f"no force-closure grasp: every set of {n - 1} contacts on part {part.label} is aligned "
                    "(degenerate wrench basis)"
                )
            else:
                reason = (
                    f"no force-closure {n}-finger grasp certified by Prop-1 in {stats['sets_drawn']} sets "
                    f"(budget: {prm.max_iterations} sets, {prm.max_seconds} s)"
                )
        return ClosureResult(tuple(found[: prm.keep]), method=f"prop1/{prm.variant}", reason=reason, stats=stats)


def _nothing(reason: str, start: float) -> ClosureResult:
    return ClosureResult(
        (), method="prop1", reason=f"no force-closure grasp: {reason}", stats={"seconds": time.perf_counter() - start}
    )


@hookimpl
def gbc_closures():
    yield StagePlugin(
        "prop1",
        Prop1Closure,
        Prop1Params,
        "Proposition 1 of Sahbani & El-Khoury: wrench-basis test of the n-th finger, verified exactly",
    )
