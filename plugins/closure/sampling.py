"""Closure ``sampling``: random n-contact sets on the chosen part, kept when the exact test says
force closure, ranked by ε (the ablation baseline every faster method is compared with).

Sets are drawn in batches; a vectorized necessary condition (``wrench.may_be_force_closure``)
and a few Frank–Wolfe steps that look for a separating hyperplane (``wrench.separated_from_origin``)
discard most non-closure sets before the exact LP runs on the survivors. The search is bounded by
iterations and seconds.
"""

from __future__ import annotations

import time

import numpy as np

from gbc_framework import StagePlugin, contacts, hookimpl
from gbc_framework.records import ClosureResult, ObjectModel, Part, Primitive
from gbc_framework.stages import RunContext
from gbc_framework.wrench import contact_wrenches, friction_cone_edges, may_be_force_closure, separated_from_origin

BATCH = 256


class SamplingClosure:
    """Random contact sets + exact force-closure test."""

    def __init__(self, params: contacts.ClosureParams):
        self.params = params

    def plan(self, obj: ObjectModel, part: Part, primitive: Primitive | None, ctx: RunContext) -> ClosureResult:
        prm = self.params
        problem = contacts.unusable_part(obj, part)
        if problem:
            return ClosureResult((), method="sampling", reason=f"no force-closure grasp: {problem}")
        n, m = prm.fingers, prm.cone_edges
        start = time.perf_counter()
        points, normals, _ = contacts.sample_surface(obj, part, prm.candidates, ctx.rng)
        cones = friction_cone_edges(normals, prm.mu, m)  # (N, m, 3)
        wrenches = contact_wrenches(points, cones, obj.center_of_mass, obj.torque_scale)  # (N, m, 6)
        size = float(np.linalg.norm(part.extents)) or obj.diagonal
        min_gap = prm.min_separation * size
        found = []
        drawn = exact_tests = 0
        while drawn < prm.max_iterations and time.perf_counter() - start < prm.max_seconds:
            b = min(BATCH, prm.max_iterations - drawn)
            drawn += b
            sets = contacts.draw_index_sets(ctx.rng, len(points), b, n)
            candidate_sets = wrenches[sets].reshape(b, n * m, 6)
            keep = contacts.well_separated(points[sets], min_gap) & may_be_force_closure(candidate_sets)
            keep[keep] = ~separated_from_origin(candidate_sets[keep])
            for idx in sets[keep]:
                exact_tests += 1
                grasp = contacts.evaluate_contacts(obj, points[idx], normals[idx], prm.mu, m, "sampling")
                if grasp.force_closure:
                    found.append(grasp)
                if (prm.stop_after and len(found) >= prm.stop_after) or time.perf_counter() - start >= prm.max_seconds:
                    break
            if prm.stop_after and len(found) >= prm.stop_after:
                break
        found.sort(key=lambda g: -g.epsilon)
        stats = {
            "sets_drawn": drawn,
            "exact_tests": exact_tests,
            "force_closure_found": len(found),
            "seconds": time.perf_counter() - start,
        }
        reason = (
            ""
            if found
            else f"no force-closure {n}-finger grasp found in {drawn} random sets (budget: {prm.max_iterations} "
            f"sets, {prm.max_seconds} s)"
        )
        return ClosureResult(tuple(found[: prm.keep]), method="sampling", reason=reason, stats=stats)


@hookimpl
def gbc_closures():
    yield StagePlugin(
        "sampling",
        SamplingClosure,
        contacts.ClosureParams,
        "random contact sets kept when the exact LP test says force closure (baseline)",
    )
