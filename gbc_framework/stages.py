"""The stage table and one small interface per stage; a plugin's factory returns an object with
that stage's method. Everything that lists the stages (their order, provider hooks, config and
ablation models) is derived from :data:`STAGE_TABLE`.

Every entry method receives a :class:`RunContext` with the run's seed and a random generator of its
own for that stage (so swapping one stage never changes another stage's random draws).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, Sequence, runtime_checkable

import numpy as np

from .records import (
    ApproachPath,
    ClosureResult,
    GraspCheck,
    GraspPlan,
    HandGrasp,
    ObjectModel,
    Part,
    Primitive,
    Segmentation,
    Selection,
)


@dataclass
class RunContext:
    """Per-stage run state: the pipeline seed, this stage's generator, and a place for warnings."""

    seed: int
    rng: np.random.Generator
    stage: str
    warnings: list[str] = field(default_factory=list)

    def warn(self, message: str) -> None:
        """Record a warning that ends up in the result (and on the console)."""
        self.warnings.append(f"{self.stage}: {message}")


@runtime_checkable
class Segmenter(Protocol):
    """Splits the surface into parts: one label per input face."""

    def segment(self, obj: ObjectModel, ctx: RunContext) -> Segmentation: ...


@runtime_checkable
class PrimitiveFitter(Protocol):
    """Describes each part by a shape primitive (one Primitive per part, same order)."""

    def fit(self, obj: ObjectModel, parts: Sequence[Part], ctx: RunContext) -> Sequence[Primitive]: ...


@runtime_checkable
class Selector(Protocol):
    """Chooses the part to grasp."""

    def select(
        self, obj: ObjectModel, parts: Sequence[Part], primitives: Sequence[Primitive], ctx: RunContext
    ) -> Selection: ...


@runtime_checkable
class ClosurePlanner(Protocol):
    """Finds n-finger force-closure contacts on the chosen part."""

    def plan(self, obj: ObjectModel, part: Part, primitive: Primitive | None, ctx: RunContext) -> ClosureResult: ...


@runtime_checkable
class HandPlacer(Protocol):
    """Puts a hand model on the object so that its fingertips realise a force-closure grasp."""

    def place(self, obj: ObjectModel, part: Part, closure: ClosureResult, ctx: RunContext) -> HandGrasp | None: ...


@runtime_checkable
class ApproachPlanner(Protocol):
    """Plans the wrist's motion to the grasp pose without hitting the object."""

    def plan(self, obj: ObjectModel, grasp: HandGrasp | None, ctx: RunContext) -> ApproachPath | None: ...


@runtime_checkable
class GraspChecker(Protocol):
    """Tests whether a planned hand grasp holds the object (``mu``: the pipeline's friction coefficient)."""

    def check(self, obj: ObjectModel, plan: GraspPlan, mu: float, ctx: RunContext) -> GraspCheck | None: ...


@dataclass(frozen=True)
class StageSpec:
    """One stage: its name in pipeline files, the provider hook registering its plugins (declared
    in :mod:`.hookspecs`), the Protocol its plugins implement, and what it does in a line (the
    default plugins are in ``data/default_pipeline.yaml``)."""

    name: str
    hook: str
    interface: type
    summary: str


STAGE_TABLE: tuple[StageSpec, ...] = (
    StageSpec("segmenter", "gbc_segmenters", Segmenter, "parts at deep concavities, one label per face"),
    StageSpec("primitives", "gbc_primitives", PrimitiveFitter, "a primitive per part"),
    StageSpec("selector", "gbc_selectors", Selector, "the parts to grasp, ranked"),
    StageSpec("closure", "gbc_closures", ClosurePlanner, "n-finger force-closure contacts on the chosen part"),
    StageSpec("hand", "gbc_hand_placers", HandPlacer, "a hand placed to realise the contacts"),
    StageSpec("approach", "gbc_approach_planners", ApproachPlanner, "the wrist's collision-free path to the grasp"),
    StageSpec("check", "gbc_grasp_checkers", GraspChecker, "whether each hand grasp holds through a lift and shake"),
)
"""The pipeline's stages, in run order."""

STAGES: tuple[str, ...] = tuple(s.name for s in STAGE_TABLE)
STAGE_INTERFACES: dict[str, type] = {s.name: s.interface for s in STAGE_TABLE}
"""Stage name -> the Protocol its plugins implement."""
PROVIDER_HOOKS: dict[str, str] = {s.name: s.hook for s in STAGE_TABLE}
"""Stage name -> the provider hook that registers its plugins."""


def stage_context(seed: int, stage: str) -> RunContext:
    """A stage's context for a run of ``seed``: its generator is seeded from (seed, stage), so swapping
    one stage never changes another's draws, and a stage run alone sees what it sees in a whole run."""
    seq = np.random.SeedSequence([seed, STAGES.index(stage)])
    return RunContext(seed=seed, rng=np.random.default_rng(seq), stage=stage)
