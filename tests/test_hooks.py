"""Every hook is tested and documented (as datasette does), and each hook is exercised for real."""

from __future__ import annotations

import re

import numpy as np
import pytest
from conftest import REPO

from gbc_framework import CommandContext, HandModel, NoParams, StagePlugin, Subcommand, hookimpl, hookspecs
from gbc_framework.config import build_config
from gbc_framework.errors import StageError
from gbc_framework.manager import PluginManager
from gbc_framework.pipeline import Pipeline
from gbc_framework.records import ApproachPath, ClosureResult, GraspCheck, HandGrasp, Segmentation, Selection
from gbc_framework.stages import Segmenter

HOOK_NAMES = sorted(n for n in dir(hookspecs) if n.startswith("gbc_") and callable(getattr(hookspecs, n)))


def test_hook_list_is_complete():
    assert len(HOOK_NAMES) == 15


@pytest.mark.parametrize("name", HOOK_NAMES)
def test_every_hook_has_a_test(name):
    assert f"test_hook_{name}" in globals(), f"no test_hook_{name} in tests/test_hooks.py"


@pytest.mark.parametrize("name", HOOK_NAMES)
def test_every_hook_is_documented(name):
    docs = (REPO / "docs" / "hooks.md").read_text()
    assert re.search(rf"^### `{name}\(", docs, re.M), f"{name} missing from docs/hooks.md"
    assert getattr(hookspecs, name).__doc__, f"{name} has no docstring"


def _pipeline(plugin, stages=None, **params):
    pm = PluginManager(autoload=False, plugins=[plugin])
    data = {"stages": {"closure": {"plugin": "sampling", "params": {"max_seconds": 5, "stop_after": 3}}}}
    data["stages"].update(stages or {})
    return Pipeline(build_config(data, pm), pm)


# ---------------------------------------------------------------- providers


class HalvesSegmenter:
    def __init__(self, params):
        pass

    def segment(self, obj, ctx):
        x = obj.mesh.triangles_center[:, 0]
        return Segmentation((x > np.median(x)).astype(int), method="halves")


class Providers:
    @hookimpl
    def gbc_segmenters(self):
        yield StagePlugin("halves", HalvesSegmenter, NoParams, "left/right halves")


def test_hook_gbc_segmenters(mug):
    result = _pipeline(Providers(), {"segmenter": {"plugin": "halves"}}).run(mug)
    assert result.segmentation.method == "halves" and len(result.parts) == 2
    assert isinstance(HalvesSegmenter(None), Segmenter)


class SpherePrims:
    @hookimpl
    def gbc_primitives(self):
        from gbc_framework.records import Primitive

        class Fitter:
            def __init__(self, params):
                pass

            def fit(self, obj, parts, ctx):
                return [
                    Primitive(p.label, "sphere", np.full(3, p.extents[0] / 2), np.eye(4), method="test") for p in parts
                ]

        yield StagePlugin("spheres", Fitter, NoParams)


def test_hook_gbc_primitives(mug):
    result = _pipeline(SpherePrims(), {"primitives": {"plugin": "spheres"}}).run(mug)
    assert {p.kind for p in result.primitives} == {"sphere"} and len(result.primitives) == len(result.parts)


class LastSelector:
    @hookimpl
    def gbc_selectors(self):
        class Sel:
            def __init__(self, params):
                pass

            def select(self, obj, parts, primitives, ctx):
                return Selection(parts[-1].label, {p.label: float(p.label) for p in parts}, method="last")

        yield StagePlugin("last", Sel, NoParams)


def test_hook_gbc_selectors(two_boxes_path):
    from gbc_framework.meshio import load_object

    result = _pipeline(LastSelector(), {"segmenter": {"plugin": "components"}, "selector": {"plugin": "last"}}).run(
        load_object(two_boxes_path, bodies="all")
    )
    assert result.selection.method == "last" and result.selection.part_label == 1


class NoGraspClosure:
    @hookimpl
    def gbc_closures(self):
        class Planner:
            def __init__(self, params):
                pass

            def plan(self, obj, part, primitive, ctx):
                return ClosureResult((), method="never", reason="refuses on principle")

        yield StagePlugin("never", Planner, NoParams)


def test_hook_gbc_closures(mug):
    result = _pipeline(NoGraspClosure(), {"closure": {"plugin": "never"}}).run(mug)
    assert not result.closure.found and result.closure.reason == "refuses on principle"
    assert not result.success


class FixedHand:
    @hookimpl
    def gbc_hand_placers(self):
        class Placer:
            def __init__(self, params):
                pass

            def place(self, obj, part, closure, ctx):
                return HandGrasp("fixed", True, np.eye(4), {"j0": 0.1}, force_closure=closure.found, method="fixed")

        yield StagePlugin("fixed", Placer, NoParams)

    @hookimpl
    def gbc_approach_planners(self):
        class Straight:
            def __init__(self, params):
                pass

            def plan(self, obj, grasp, ctx):
                poses = np.repeat(grasp.wrist_pose[None], 3, axis=0).copy()
                poses[:, 2, 3] = [0.2, 0.1, 0.0]
                return ApproachPath(True, poses, planner="straight", length=0.2)

        yield StagePlugin("straight", Straight, NoParams)


def test_hook_gbc_hand_placers(mug):
    result = _pipeline(FixedHand(), {"hand": {"plugin": "fixed"}}).run(mug)
    assert result.hand.hand == "fixed" and result.hand.joints == {"j0": 0.1}


def test_hook_gbc_approach_planners(mug):
    result = _pipeline(FixedHand(), {"hand": {"plugin": "fixed"}, "approach": {"plugin": "straight"}}).run(mug)
    assert result.approach.found and result.approach.waypoints.shape == (3, 4, 4)
    assert result.success


class SlipCheck:
    """A checker that says a grasp holds when its ε is positive, and one that claims a hold it contradicts."""

    @hookimpl
    def gbc_grasp_checkers(self):
        class ByEpsilon:
            def __init__(self, params):
                pass

            def check(self, obj, plan, mu, ctx):
                holds = plan.hand.force_closure
                return GraspCheck(holds, "by-epsilon", 0.0 if holds else 0.5, 0.0, {"j": 1.0}, "" if holds else "no")

        class Contradicting:
            def __init__(self, params):
                pass

            def check(self, obj, plan, mu, ctx):
                return GraspCheck(True, "liar", float("nan"), 0.0, {}, "")

        yield StagePlugin("by-epsilon", ByEpsilon, NoParams)
        yield StagePlugin("liar", Contradicting, NoParams)


def test_hook_gbc_grasp_checkers(mug):
    pm_plugins = [FixedHand(), SlipCheck()]
    pm = PluginManager(autoload=False, plugins=pm_plugins)
    data = {"stages": {"closure": {"plugin": "sampling", "params": {"max_seconds": 5, "stop_after": 3}}}}
    data["stages"].update({"hand": {"plugin": "fixed"}, "check": {"plugin": "by-epsilon"}})
    result = Pipeline(build_config(data, pm), pm).run(mug)
    assert result.check is not None and result.check.method == "by-epsilon"
    assert result.hand_grasps[0].check is result.check
    assert result.success == result.check.success == result.closure.found
    data["stages"]["check"] = {"plugin": "liar"}  # a hold with a NaN slip is refused, naming the stage
    with pytest.raises(StageError, match="check.*liar.*slip"):
        Pipeline(build_config(data, pm), pm).run(mug)


class Hands:
    @hookimpl
    def gbc_hands(self):
        yield HandModel("toy-gripper", load=lambda: {"fingers": 2}, description="two fingers", fingers=2)


def test_hook_gbc_hands():
    pm = PluginManager(autoload=False, plugins=[Hands()])
    hand = pm.hand("toy-gripper")
    assert hand.spec.load() == {"fingers": 2}
    assert "toy-gripper" in {h["name"] for h in pm.describe()["hands"]}


class Commands:
    @hookimpl
    def gbc_subcommands(self):
        def arguments(p):
            p.add_argument("word")

        def run(args, ctx):
            ctx.warn([f"{len(ctx.manager.hands())} hands"])
            print(args.word.upper())
            return 3

        yield Subcommand("shout", run, arguments, "print a word in capitals")
        yield Subcommand("grasp", run, arguments, "a clash with a core command")


def test_hook_gbc_subcommands(capsys):
    from gbc_framework.cli import build_parser

    pm = PluginManager(autoload=False, plugins=[Commands()])
    assert set(pm.subcommands()) >= {"shout", "train-selector", "train-ranker", "example"}
    parser = build_parser(pm)
    assert "subcommand 'grasp' of" in capsys.readouterr().err  # refused: the core's name
    args = parser.parse_args(["shout", "hello"])
    assert args.run(args, CommandContext(pm, lambda lines: print(*lines))) == 3
    assert capsys.readouterr().out.split("\n")[:2] == [f"{len(pm.hands())} hands", "HELLO"]
    grasp = parser.parse_args(["grasp", "mesh.ply"])  # the core's grasp, not the plugin's
    assert grasp.run.__module__ == "gbc_framework.cli.run_commands" and grasp.meshes == ["mesh.ply"]


# ---------------------------------------------------------------- observers


class Recorder:
    def __init__(self):
        self.calls = []

    @hookimpl
    def gbc_before_pipeline(self, obj, config):
        self.calls.append(("before_pipeline", config["stages"]["segmenter"]["plugin"]))

    @hookimpl
    def gbc_after_pipeline(self, obj, result):
        self.calls.append(("after_pipeline", result.success))

    @hookimpl
    def gbc_on_pipeline_error(self, obj, error):
        self.calls.append(("on_pipeline_error", type(error).__name__))

    @hookimpl
    def gbc_before_stage(self, stage, plugin, obj):
        self.calls.append(("before_stage", stage, plugin))

    @hookimpl
    def gbc_after_stage(self, stage, plugin, obj, output, seconds):
        assert seconds >= 0
        self.calls.append(("after_stage", stage, type(output).__name__))

    @hookimpl
    def gbc_on_stage_error(self, stage, plugin, obj, error):
        self.calls.append(("on_stage_error", stage, str(error)))


class Exploding:
    @hookimpl
    def gbc_segmenters(self):
        class Boom:
            def __init__(self, params):
                pass

            def segment(self, obj, ctx):
                raise RuntimeError("curvature went negative")

        yield StagePlugin("boom", Boom, NoParams)


def _observed_run(mug):
    rec = Recorder()
    pm = PluginManager(autoload=False, plugins=[rec])
    Pipeline(build_config({"stages": {"closure": {"plugin": "sampling", "params": {"stop_after": 2}}}}, pm), pm).run(
        mug
    )
    return rec.calls


def test_hook_gbc_before_pipeline(mug):
    assert _observed_run(mug)[0] == ("before_pipeline", "curvature")


def test_hook_gbc_after_pipeline(mug):
    assert _observed_run(mug)[-1] == ("after_pipeline", True)


def test_hook_gbc_before_stage(mug):
    stages = [c[1] for c in _observed_run(mug) if c[0] == "before_stage"]
    assert stages == ["segmenter", "primitives", "selector", "closure", "hand", "approach"]


def test_hook_gbc_after_stage(mug):
    outputs = [c[2] for c in _observed_run(mug) if c[0] == "after_stage"]
    assert outputs == ["Segmentation", "tuple", "Selection", "ClosureResult", "NoneType", "NoneType"]


def _failing_run(mug):
    rec = Recorder()
    pm = PluginManager(autoload=False, plugins=[rec, Exploding()])
    pipeline = Pipeline(build_config({"stages": {"segmenter": {"plugin": "boom"}}}, pm), pm)
    with pytest.raises(StageError) as info:
        pipeline.run(mug)
    return rec.calls, info.value


def test_hook_gbc_on_stage_error(mug):
    calls, err = _failing_run(mug)
    assert ("on_stage_error", "segmenter", "curvature went negative") in calls
    assert err.stage == "segmenter" and err.plugin == "boom" and str(mug.source) in str(err)


def test_hook_gbc_on_pipeline_error(mug):
    calls, _ = _failing_run(mug)
    assert calls[-1] == ("on_pipeline_error", "StageError")
    assert not any(c[0] == "after_pipeline" for c in calls)


class BrokenObserver:
    @hookimpl
    def gbc_after_stage(self, stage, plugin, obj, output, seconds):
        raise ValueError("metrics server down")


def test_a_raising_observer_is_a_warning_not_a_failure(mug):
    pm = PluginManager(autoload=False, plugins=[BrokenObserver()])
    result = Pipeline(
        build_config({"stages": {"closure": {"plugin": "sampling", "params": {"stop_after": 2}}}}, pm), pm
    ).run(mug)
    assert result.success
    assert any("metrics server down" in w for w in result.warnings)
