"""The pipeline end to end on generated objects, with the baseline plugins."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from plugin_factory import provider

from gbc_framework import NoParams, StagePlugin, hookimpl
from gbc_framework.config import build_config
from gbc_framework.contacts import sample_surface
from gbc_framework.errors import PluginError, StageError
from gbc_framework.manager import PluginManager
from gbc_framework.meshio import load_object
from gbc_framework.pipeline import Pipeline
from gbc_framework.records import ApproachPath, ClosureResult, ContactGrasp, HandGrasp, Segmentation
from gbc_framework.wrench import force_closure, grasp_wrenches

FAST = {"closure": {"plugin": "sampling", "params": {"stop_after": 5, "max_seconds": 5}}}


def _run(obj, stages=None, seed=0, plugins=()):
    pm = PluginManager(autoload=False, plugins=plugins)
    return Pipeline(build_config({"seed": seed, "stages": {**FAST, **(stages or {})}}, pm), pm).run(obj)


def test_default_pipeline_finds_an_exactly_verified_grasp_on_the_mug(mug):
    result = _run(mug)
    best = result.closure.best
    assert result.success and best.force_closure and best.fingers == 4
    w = grasp_wrenches(best.points, best.normals, best.mu, best.cone_edge_count, mug.center_of_mass, mug.torque_scale)
    assert force_closure(w)
    assert best.epsilon > 0
    # contacts lie on the surface and normals point outward
    closest, dist, tri = mug.mesh.nearest.on_surface(best.points)
    assert dist.max() < 1e-9
    np.testing.assert_allclose(best.normals, mug.mesh.face_normals[tri], atol=1e-9)
    assert result.segmentation.face_labels.shape == (mug.face_count,)
    assert set(result.timings) >= {"segmenter", "primitives", "selector", "closure", "hand", "approach", "total"}
    assert result.provenance.seed == 0 and result.provenance.config["stages"]["closure"]["plugin"] == "sampling"


def test_runs_are_deterministic_for_a_seed(mug):
    a, b, c = _run(mug, seed=4), _run(mug, seed=4), _run(mug, seed=5)
    np.testing.assert_array_equal(a.closure.best.points, b.closure.best.points)
    assert not np.array_equal(a.closure.best.points, c.closure.best.points)


def test_a_stage_run_alone_with_the_pipelines_context_sees_what_run_gives_it(mug):
    from gbc_framework.parts import parts_from_segmentation

    pm = PluginManager(autoload=False)
    pipeline = Pipeline(build_config({"seed": 7, "stages": FAST}, pm), pm)
    whole = pipeline.run(mug)
    parts = parts_from_segmentation(mug, pipeline.segment(mug))
    prims = pipeline.plugins["primitives"].fit(mug, parts, pipeline.context("primitives"))
    np.testing.assert_array_equal([p.parameters() for p in prims], [p.parameters() for p in whole.primitives])
    assert (
        pipeline.plugins["selector"].select(mug, parts, prims, pipeline.context("selector")).part_label
        == whole.selection.part_label
    )
    other = Pipeline(build_config({"seed": 8, "stages": FAST}, pm), pm)
    assert not np.array_equal(pipeline.context("primitives").rng.random(4), other.context("primitives").rng.random(4))


def test_grasps_are_ranked_by_epsilon(mug):
    result = _run(mug)
    eps = [g.epsilon for g in result.closure.grasps]
    assert eps == sorted(eps, reverse=True) and len(eps) == 5


def test_components_and_largest_pick_the_bigger_box(two_boxes_path):
    obj = load_object(two_boxes_path, bodies="all")
    result = _run(obj, {"segmenter": {"plugin": "components"}, "selector": {"plugin": "largest"}})
    assert len(result.parts) == 2
    big = max(result.parts, key=lambda p: p.area)
    assert result.selection.part_label == big.label
    # every contact is on the chosen part
    chosen = obj.mesh.triangles_center[big.face_ids]
    assert (result.closure.best.points[:, 0] < 0.1).all() and chosen[:, 0].max() < 0.1


def test_two_fingers_cannot_reach_closure_and_say_why(mug):
    result = _run(mug, {"closure": {"plugin": "sampling", "params": {"fingers": 2, "max_iterations": 300}}})
    assert not result.closure.found and not result.success
    assert "no force-closure 2-finger grasp" in result.closure.reason


def test_budget_in_seconds_is_respected(mug):
    result = _run(
        mug, {"closure": {"plugin": "sampling", "params": {"fingers": 2, "max_iterations": 10**9, "max_seconds": 0.3}}}
    )
    assert result.closure.stats["seconds"] < 1.5


def _two_contacts_claimed_closed(obj, part, rng):
    pts, nrm, _ = sample_surface(obj, part, 2, rng)
    return [ContactGrasp(pts, nrm, 0.5, np.zeros((2, 8, 3)), force_closure=True, epsilon=1.0, method="liar")]


def test_a_false_force_closure_claim_is_corrected(mug):
    result = _run(mug, {"closure": {"plugin": "liar"}}, plugins=[_closure_plugin("liar", _two_contacts_claimed_closed)])
    assert not result.closure.found and result.closure.best.epsilon == 0.0
    assert any("which the exact test fails; verdict corrected" in w for w in result.warnings)


class Hollow:
    @hookimpl
    def gbc_segmenters(self):
        class NotASegmenter:
            def __init__(self, params):
                pass

        yield StagePlugin("hollow", NotASegmenter, NoParams)


def test_wrong_label_count_is_a_stage_error(mug):
    faces = len(mug.mesh.faces)  # the loaded mesh's own count, whatever the boolean library made of it
    with pytest.raises(StageError, match=rf"stage segmenter \(plugin 'short'\).*3 labels for {faces} faces"):
        short = provider("segmenter", "short", lambda obj, ctx: Segmentation(np.zeros(3, dtype=int), "short"))
        _run(mug, {"segmenter": {"plugin": "short"}}, plugins=[short])


def test_plugin_without_the_stage_method_is_rejected_when_built(mug):
    with pytest.raises(PluginError, match="does not implement Segmenter"):
        _run(mug, {"segmenter": {"plugin": "hollow"}}, plugins=[Hollow()])


def test_labels_are_renumbered_in_order_of_appearance(mug):
    def sparse(obj, ctx):
        return Segmentation(np.where(obj.mesh.triangles_center[:, 2] > 0, 7, 3), "sparse")

    result = _run(mug, {"segmenter": {"plugin": "sparse"}}, plugins=[provider("segmenter", "sparse", sparse)])
    assert sorted(np.unique(result.segmentation.face_labels)) == [0, 1]
    assert [p.label for p in result.parts] == [0, 1]


class RefusingClosure:
    """The real sampling closure, except on the first part it is asked for (a part no grasp fits)."""

    @hookimpl
    def gbc_closures(self):
        from gbc_framework.contacts import ClosureParams
        from gbc_plugins.closure.sampling import SamplingClosure

        class Refusing:
            def __init__(self, params):
                self.inner, self.asked = SamplingClosure(ClosureParams(stop_after=5, max_seconds=5)), []

            def plan(self, obj, part, primitive, ctx):
                self.asked.append(part.label)
                if len(self.asked) == 1:
                    return ClosureResult((), "refusing", reason="refused on purpose")
                return self.inner.plan(obj, part, primitive, ctx)

        yield StagePlugin("refusing", Refusing, NoParams)


def test_a_part_without_a_grasp_falls_back_to_the_next_ranked_part(mug):
    stages = {"closure": {"plugin": "refusing"}, "selector": {"plugin": "largest"}}
    result = _run(mug, stages, plugins=[RefusingClosure()])
    ranked = result.selection.ranked()
    assert len(ranked) >= 2 and ranked[0] == result.selection.part_label
    assert result.success and result.grasped_part == ranked[1] == result.selected_part.label
    assert result.passed_over == ({"part": ranked[0], "reason": "closure: refused on purpose"},)
    assert any("passed over" in w for w in result.warnings)
    contacts = result.closure.best.points
    _, _, tri = mug.mesh.nearest.on_surface(contacts)
    assert set(result.segmentation.face_labels[tri]) == {ranked[1]}  # the grasp is on the part reported

    from gbc_framework.output import result_dict

    out = result_dict(result, "segmentation.seg")["selection"]
    assert (
        out["grasped_part"] == ranked[1]
        and out["passed_over"][0]["part"] == ranked[0]
        and out["ranking"] == list(ranked)
    )


def test_one_fallback_part_means_the_first_choice_only(mug):
    pm = PluginManager(autoload=False, plugins=[RefusingClosure()])
    cfg = build_config(
        {"fallback_parts": 1, "stages": {"closure": {"plugin": "refusing"}, "selector": {"plugin": "largest"}}}, pm
    )
    result = Pipeline(cfg, pm).run(mug)
    assert not result.success and result.grasped_part == result.selection.part_label and result.passed_over == ()
    assert result.closure.reason == "refused on purpose" and cfg.as_dict()["fallback_parts"] == 1


def test_a_ranking_that_names_unknown_parts_is_a_stage_error(mug):
    from gbc_framework.records import Selection

    def bad_ranking(obj, parts, prims, ctx):
        return Selection(parts[0].label, {}, "bad", ranking=(parts[0].label, 99))

    with pytest.raises(StageError, match=r"selector.*ranked part\(s\) \[99\]"):
        _run(mug, {"selector": {"plugin": "bad-ranking"}}, plugins=[provider("selector", "bad-ranking", bad_ranking)])


def _closure_plugin(name: str, make):
    """A closure plugin whose plan() returns ``make(obj, part, rng)``: ContactGrasps claimed as it likes."""

    return provider(
        "closure", name, lambda obj, part, primitive, ctx: ClosureResult(tuple(make(obj, part, ctx.rng)), name)
    )


def _claimed(points, normals, fc=True, eps=0.9):
    return ContactGrasp(
        points, normals, 0.5, np.zeros((len(points), 8, 3)), force_closure=fc, epsilon=eps, method="claimed"
    )


def test_contacts_off_the_object_are_a_stage_error_naming_the_plugin(mug):
    def far(obj, part, rng):
        pts, nrm, _ = sample_surface(obj, part, 4, rng)
        return [_claimed(pts + [10.0, 0.0, 0.0], nrm)]

    with pytest.raises(
        StageError, match=r"stage closure \(plugin 'far'\).*contact \d is (9.9|10)\d* m from the object's surface"
    ):
        _run(mug, {"closure": {"plugin": "far"}}, plugins=[_closure_plugin("far", far)])


def test_inward_normals_are_a_stage_error(mug):
    def inward(obj, part, rng):
        pts, nrm, _ = sample_surface(obj, part, 4, rng)
        return [_claimed(pts, -nrm)]

    with pytest.raises(StageError, match=r"plugin 'inward'.*normals must point out of the object"):
        _run(mug, {"closure": {"plugin": "inward"}}, plugins=[_closure_plugin("inward", inward)])


def test_a_claimed_epsilon_is_recomputed(mug):
    from gbc_framework.contacts import evaluate_contacts

    def boastful(obj, part, rng):
        grasps = []
        while not grasps:  # contacts on the surface that really are in force closure, claimed with ε 0.9
            pts, nrm, _ = sample_surface(obj, part, 4, rng)
            if evaluate_contacts(obj, pts, nrm, 0.5, 8, "x").force_closure:
                grasps.append(_claimed(pts, nrm))
        return grasps

    result = _run(mug, {"closure": {"plugin": "boastful"}}, plugins=[_closure_plugin("boastful", boastful)])
    best = result.closure.best
    exact = evaluate_contacts(mug, np.asarray(best.points), np.asarray(best.normals), 0.5, 8, "x")
    assert best.force_closure and best.epsilon == pytest.approx(exact.epsilon) and best.epsilon < 0.9
    assert any("claimed ε 0.9" in w and "corrected" in w for w in result.warnings)


def _exit(obj, ctx):
    raise SystemExit(0)


def test_a_stage_that_calls_sys_exit_is_a_stage_error(mug):
    with pytest.raises(StageError, match=r"stage segmenter \(plugin 'exits'\) failed: SystemExit"):
        _run(mug, {"segmenter": {"plugin": "exits"}}, plugins=[provider("segmenter", "exits", _exit)])


def _hand_with_alternatives(alternatives):
    def place(obj, part, closure, ctx):
        wrists = [np.eye(4) for _ in range(3)]
        for i, w in enumerate(wrists):
            w[0, 3] = 0.3 + 0.1 * i
        best, *rest = [HandGrasp("toy", True, w, {"j": float(i)}, epsilon=0.1) for i, w in enumerate(wrists)]
        return replace(best, alternatives=alternatives(rest))

    return provider("hand", "toy", place)


def _approach_to_far_wrists(obj, grasp, ctx):
    """Finds a path only to wrists beyond x = 0.35."""
    found = bool(grasp is not None and grasp.wrist_pose[0, 3] > 0.35)
    return ApproachPath(found, np.repeat(grasp.wrist_pose[None], 2, axis=0), "toy", reason="" if found else "blocked")


def test_a_hand_grasp_whose_approach_fails_ranks_after_those_whose_approach_is_found(mug):
    plugins = [_hand_with_alternatives(tuple), provider("approach", "far", _approach_to_far_wrists)]
    result = _run(mug, {"hand": {"plugin": "toy"}, "approach": {"plugin": "far"}}, plugins=plugins)
    assert result.success and [p.hand.joints["j"] for p in result.hand_grasps] == [1.0, 2.0, 0.0]
    assert result.hand is result.hand_grasps[0].hand and result.approach.found
    assert [p.ready for p in result.hand_grasps] == [True, True, False]
    assert all(p.hand.alternatives == () for p in result.hand_grasps)

    from gbc_framework.output import result_dict

    listed = result_dict(result)["hand_grasps"]
    assert [g["rank"] for g in listed] == [1, 2, 3] and [g["approach"]["found"] for g in listed] == [True, True, False]
    assert "alternatives" not in result_dict(result)["hand"]


@pytest.mark.parametrize(
    "alternatives, message",
    [
        (lambda rest: ("not a grasp",), "alternative 0 of the hand grasp is not a successful HandGrasp"),
        (lambda rest: (replace(rest[0], success=False),), "alternative 0 of the hand grasp is not a successful"),
    ],
)
def test_bad_alternative_hand_grasps_are_a_stage_error_naming_the_plugin(mug, alternatives, message):
    with pytest.raises(StageError, match=rf"stage hand \(plugin 'toy'\).*{message}"):
        _run(mug, {"hand": {"plugin": "toy"}}, plugins=[_hand_with_alternatives(alternatives)])
