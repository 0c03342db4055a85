"""Runs the stages in order on one object, timing each and calling the observer hooks.

Plugins are resolved and instantiated once, when the Pipeline is built; each stage is then a direct
method call. A stage that raises becomes a :class:`StageError` naming the object, stage and plugin.
"""

from __future__ import annotations

import platform
import sys
import time
from typing import Any, Callable, Iterable

import numpy as np

from .claims import checked_grasp_check, checked_hand_grasp, ranked_hand_grasps, verified_closure
from .config import PipelineConfig, StageChoice
from .errors import GBCError, PluginError, StageError
from .manager import PluginManager
from .parts import check_segmentation, parts_from_segmentation
from .records import (
    ApproachPath,
    ClosureResult,
    GraspCheck,
    GraspPlan,
    HandGrasp,
    ObjectModel,
    PipelineResult,
    PluginInfo,
    Primitive,
    Provenance,
    Segmentation,
    Selection,
)
from .stages import STAGE_INTERFACES, STAGES, RunContext, stage_context
from .version import DISTRIBUTION, __version__, installed_versions

PROVENANCE_PACKAGES = (
    DISTRIBUTION,
    "numpy",
    "scipy",
    "trimesh",
    "pluggy",
    "pydantic",
    "torch",
    "pytorch-kinematics",
    "coal",
    "ompl",
    "manifold3d",
    "rtree",
)


def build_stage_plugin(stage: str, choice: StageChoice, manager: PluginManager) -> Any:
    """A stage's plugin instance: made by its factory, bound to the registry (a hand model, say), and
    checked against the stage's interface; a failure names the stage and plugin."""
    try:
        instance = choice.plugin.spec.factory(choice.params)
    except GBCError:
        raise
    except (Exception, SystemExit) as exc:
        raise PluginError(
            f"{stage} plugin {choice.plugin.name!r} could not be created: {type(exc).__name__}: {exc}"
        ) from exc
    bind = getattr(instance, "bind", None)
    if callable(bind):  # optional: resolve what the plugin needs from the manager (hand models) once
        try:
            bind(manager)
        except GBCError:
            raise
        except (Exception, SystemExit) as exc:
            raise PluginError(
                f"{stage} plugin {choice.plugin.name!r} could not be set up: {type(exc).__name__}: {exc}"
            ) from exc
    if not isinstance(instance, STAGE_INTERFACES[stage]):
        raise PluginError(
            f"{stage} plugin {choice.plugin.name!r} ({choice.plugin.provider}) does not implement "
            f"{STAGE_INTERFACES[stage].__name__}"
        )
    return instance


class Pipeline:
    """A validated pipeline with its plugins instantiated, ready to run on any number of objects."""

    def __init__(self, config: PipelineConfig, manager: PluginManager):
        self.config = config
        self.manager = manager
        self.plugins: dict[str, Any] = {}
        self.setup_seconds: dict[str, float] = {}
        """Wall time each stage's plugin took to build and bind (a hand's model and reach maps)."""
        self._setup_reported = False
        for stage in STAGES:
            started = time.perf_counter()
            self.plugins[stage] = build_stage_plugin(stage, config.stages[stage], manager)
            self.setup_seconds[stage] = time.perf_counter() - started

    # ------------------------------------------------------------------ helpers

    def context(self, stage: str) -> RunContext:
        """A fresh context for one stage, seeded from (seed, stage): a stage run alone with it sees
        what it sees inside :meth:`run` (benchmarks that score one stage use it)."""
        return stage_context(self.config.seed, stage)

    def _run_stage(
        self,
        stage: str,
        obj: ObjectModel,
        call: Callable[[RunContext], Any],
        warnings: list[str],
        timings: dict[str, float],
    ) -> Any:
        name = self.config.stages[stage].plugin.name
        warnings.extend(self.manager.notify("gbc_before_stage", stage=stage, plugin=name, obj=obj))
        ctx = self.context(stage)
        start = time.perf_counter()
        try:
            output = call(ctx)
        except (Exception, SystemExit) as exc:  # a plugin that calls sys.exit fails its stage, not the run
            warnings.extend(self.manager.notify("gbc_on_stage_error", stage=stage, plugin=name, obj=obj, error=exc))
            raise StageError(str(obj.source), stage, name, exc) from exc
        seconds = time.perf_counter() - start
        timings[stage] = timings.get(stage, 0.0) + seconds  # stages repeated on fallback parts add up
        warnings.extend(ctx.warnings)
        warnings.extend(
            self.manager.notify("gbc_after_stage", stage=stage, plugin=name, obj=obj, output=output, seconds=seconds)
        )
        return output

    def provenance(self) -> Provenance:
        """Versions, the full config and the seed: enough to reproduce a run."""
        packages = installed_versions(PROVENANCE_PACKAGES)
        plugins = tuple(
            PluginInfo(stage, c.plugin.name, c.plugin.provider, c.plugin.version, c.params.model_dump(mode="json"))
            for stage, c in self.config.stages.items()
        )
        return Provenance(
            gbc_version=__version__,
            python=sys.version.split()[0],
            platform=platform.platform(),
            seed=self.config.seed,
            config=self.config.as_dict(),
            plugins=plugins,
            plugin_errors=tuple(e.as_dict() for e in self.manager.errors),
            packages=packages,
        )

    def _checked(
        self, obj: ObjectModel, plan: GraspPlan, mu: float, warnings: list[str], timings: dict[str, float]
    ) -> GraspPlan:
        """The plan with the check stage's verdict (a hand grasp that failed is not checked)."""
        if plan.hand is None or not plan.hand.success:
            return plan
        check = self._run_stage(
            "check",
            obj,
            lambda ctx: checked_grasp_check(
                _checked_type(self.plugins["check"].check(obj, plan, mu, ctx), GraspCheck, "check")
            ),
            warnings,
            timings,
        )
        return GraspPlan(plan.hand, plan.approach, check)

    # ------------------------------------------------------------------ running

    def segment(self, obj: ObjectModel) -> Segmentation:
        """Run the segmenter alone (what ``gbc segment`` does)."""
        warnings: list[str] = []
        timings: dict[str, float] = {}
        seg = self._run_stage(
            "segmenter",
            obj,
            lambda ctx: _checked_segmentation(obj, self.plugins["segmenter"].segment(obj, ctx)),
            warnings,
            timings,
        )
        return seg

    def run(self, obj: ObjectModel) -> PipelineResult:
        """Every stage on one object."""
        warnings: list[str] = list(obj.warnings)
        warnings.extend(self.manager.notify("gbc_before_pipeline", obj=obj, config=self.config.as_dict()))
        try:
            result = self._run(obj, warnings)
        except Exception as exc:
            self.manager.notify("gbc_on_pipeline_error", obj=obj, error=exc)
            raise
        extra = self.manager.notify("gbc_after_pipeline", obj=obj, result=result)
        if extra:
            result = _with_warnings(result, extra)
        return result

    def _run(self, obj: ObjectModel, warnings: list[str]) -> PipelineResult:
        timings: dict[str, float] = {}
        p = self.plugins
        seg = self._run_stage(
            "segmenter",
            obj,
            lambda ctx: _checked_segmentation(obj, p["segmenter"].segment(obj, ctx)),
            warnings,
            timings,
        )
        t0 = time.perf_counter()
        parts = parts_from_segmentation(obj, seg)
        timings["parts"] = time.perf_counter() - t0
        prims = self._run_stage(
            "primitives",
            obj,
            lambda ctx: _checked_primitives(parts, p["primitives"].fit(obj, parts, ctx)),
            warnings,
            timings,
        )
        sel = self._run_stage(
            "selector",
            obj,
            lambda ctx: _checked_selection(parts, p["selector"].select(obj, parts, prims, ctx)),
            warnings,
            timings,
        )
        attempts = []
        for label in sel.ranked()[: self.config.fallback_parts]:
            part = next(x for x in parts if x.label == label)
            prim = next((x for x in prims if x.part_label == part.label), None)
            closure = self._run_stage(
                "closure",
                obj,
                lambda ctx, part=part, prim=prim: verified_closure(obj, p["closure"].plan(obj, part, prim, ctx), ctx),
                warnings,
                timings,
            )
            placed = self._run_stage(
                "hand",
                obj,
                lambda ctx, part=part, closure=closure: checked_hand_grasp(
                    _checked_type(p["hand"].place(obj, part, closure, ctx), HandGrasp, "hand")
                ),
                warnings,
                timings,
            )
            hands = ranked_hand_grasps(placed)
            plans = [
                GraspPlan(
                    hand,
                    self._run_stage(
                        "approach",
                        obj,
                        lambda ctx, hand=hand: _checked_type(
                            p["approach"].plan(obj, hand, ctx), ApproachPath, "approach"
                        ),
                        warnings,
                        timings,
                    ),
                )
                for hand in hands or (None,)
            ]
            if closure.best is not None:
                plans = [self._checked(obj, plan, closure.best.mu, warnings, timings) for plan in plans]
            plans.sort(key=_plan_rank)  # stable: the plugin's order among equals
            plan = plans[0]
            found = tuple(plan for plan in plans if plan.hand is not None and plan.hand.success)
            attempts.append((label, closure, plan, found, _failure(closure, plan)))
            if not attempts[-1][-1]:
                break
        # the first part that worked; when none did, the selector's first choice
        label, closure, plan, hand_grasps, _ = next((a for a in attempts if not a[-1]), attempts[0])
        passed_over = tuple({"part": a[0], "reason": a[-1]} for a in attempts if a[0] != label)
        if label != sel.part_label:
            warnings.append(
                f"part {sel.part_label} passed over ({passed_over[0]['reason']}); grasped part {label}, "
                f"number {sel.ranked().index(label) + 1} of the selector's ranking"
            )
        if not self._setup_reported:  # the first object a pipeline runs pays for building its plugins
            timings["setup"] = float(sum(self.setup_seconds.values()))
            self._setup_reported = True
        timings["total"] = float(sum(timings.values()))
        return PipelineResult(
            object=obj,
            segmentation=seg,
            parts=parts,
            primitives=tuple(prims),
            selection=sel,
            grasped_part=label,
            passed_over=passed_over,
            closure=closure,
            hand=plan.hand,
            approach=plan.approach,
            check=plan.check,
            hand_grasps=hand_grasps,
            timings=timings,
            provenance=self.provenance(),
            warnings=tuple(warnings),
        )


def _with_warnings(result: PipelineResult, extra: Iterable[str]) -> PipelineResult:
    from dataclasses import replace

    return replace(result, warnings=tuple(result.warnings) + tuple(extra))


def _plan_rank(plan: GraspPlan) -> tuple[bool, float]:
    """Ready grasps first; among checked ones, the least slip first."""
    slip = plan.check.slip if plan.check is not None and np.isfinite(plan.check.slip) else 0.0
    return (plan.hand is not None and not plan.ready, slip)


def _failure(closure: ClosureResult, plan: GraspPlan) -> str:
    """Why a part's attempt gave no usable grasp ("" when it did)."""
    hand, approach, check = plan.hand, plan.approach, plan.check
    if not closure.found:
        return f"closure: {closure.reason or 'no force-closure grasp'}"
    if hand is not None and not hand.success:
        return f"hand: {hand.reason or 'no hand grasp'}"
    if approach is not None and not approach.found:
        return f"approach: {approach.reason or 'no approach path'}"
    if check is not None and not check.success:
        return f"check: {check.reason or 'the grasp does not hold'}"
    return ""


def _checked_type(value: Any, kind: type, stage: str) -> Any:
    if value is not None and not isinstance(value, kind):
        raise TypeError(f"{stage} stage returned {type(value).__name__}, expected {kind.__name__} or None")
    return value


def _checked_segmentation(obj: ObjectModel, seg: Any) -> Segmentation:
    if not isinstance(seg, Segmentation):
        raise TypeError(f"segmenter returned {type(seg).__name__}, expected Segmentation")
    return check_segmentation(obj, seg)


def _checked_primitives(parts: tuple, prims: Any) -> tuple[Primitive, ...]:
    prims = tuple(prims)
    if len(prims) != len(parts) or not all(isinstance(p, Primitive) for p in prims):
        raise TypeError(f"primitives stage must return one Primitive per part ({len(parts)}), got {len(prims)} items")
    if sorted(p.part_label for p in prims) != sorted(p.label for p in parts):
        raise ValueError("primitives stage returned primitives for parts that do not exist")
    return prims


def _checked_selection(parts: tuple, sel: Any) -> Selection:
    if not isinstance(sel, Selection):
        raise TypeError(f"selector returned {type(sel).__name__}, expected Selection")
    labels = {p.label for p in parts}
    if sel.part_label not in labels:
        raise ValueError(f"selector chose part {sel.part_label}, which does not exist")
    if not set(sel.ranking) <= labels:
        raise ValueError(f"selector ranked part(s) {sorted(set(sel.ranking) - labels)}, which do not exist")
    return sel
