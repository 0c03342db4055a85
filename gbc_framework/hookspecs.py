"""Every GBC hook, in one module, grouped by phase (pluggy project name ``gbc``).

Provider hooks yield registration records (:class:`~gbc_framework.registration.StagePlugin` or
:class:`~gbc_framework.registration.HandModel`); the manager collects them once, and the pipeline then
calls the chosen plugin directly (no hook call per candidate). Observer hooks are called around each
stage and around the whole run, for logging, metrics and progress; they return nothing, and an
exception raised by one is recorded as a warning, never the end of the run.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Iterable

import pluggy

if TYPE_CHECKING:  # pragma: no cover
    from .records import ObjectModel, PipelineResult
    from .registration import HandModel, StagePlugin, Subcommand

PROJECT = "gbc"
hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)


# --------------------------------------------------------------------------------------------
# Providers: one hook per stage, plus hand models. Each implementation returns an iterable
# (usually a generator) of registration records.
# --------------------------------------------------------------------------------------------


@hookspec
def gbc_segmenters() -> Iterable["StagePlugin"]:
    """Register segmenters: yield StagePlugin records whose factory builds a ``Segmenter``."""


@hookspec
def gbc_primitives() -> Iterable["StagePlugin"]:
    """Register primitive fitters: yield StagePlugin records whose factory builds a ``PrimitiveFitter``."""


@hookspec
def gbc_selectors() -> Iterable["StagePlugin"]:
    """Register part selectors: yield StagePlugin records whose factory builds a ``Selector``."""


@hookspec
def gbc_closures() -> Iterable["StagePlugin"]:
    """Register closure planners: yield StagePlugin records whose factory builds a ``ClosurePlanner``."""


@hookspec
def gbc_hand_placers() -> Iterable["StagePlugin"]:
    """Register hand placers (stage ``hand``): yield StagePlugin records building a ``HandPlacer``."""


@hookspec
def gbc_approach_planners() -> Iterable["StagePlugin"]:
    """Register approach planners (stage ``approach``): yield StagePlugin records building an ``ApproachPlanner``."""


@hookspec
def gbc_grasp_checkers() -> Iterable["StagePlugin"]:
    """Register grasp checkers (stage ``check``): yield StagePlugin records building a ``GraspChecker``."""


@hookspec
def gbc_hands() -> Iterable["HandModel"]:
    """Register hand models: yield HandModel records (name, loader, description)."""


@hookspec
def gbc_subcommands() -> Iterable["Subcommand"]:
    """Register ``gbc`` subcommands: yield Subcommand records (name, arguments, run). A plugin's own
    tools (training its model, say) live with the plugin this way; a name the core uses is refused."""


# --------------------------------------------------------------------------------------------
# Observers: the whole pipeline run of one object.
# --------------------------------------------------------------------------------------------


@hookspec
def gbc_before_pipeline(obj: "ObjectModel", config: dict[str, Any]) -> None:
    """Called once per object before the first stage runs, with the validated pipeline config."""


@hookspec
def gbc_after_pipeline(obj: "ObjectModel", result: "PipelineResult") -> None:
    """Called once per object after the last stage, with the complete result."""


@hookspec
def gbc_on_pipeline_error(obj: "ObjectModel", error: BaseException) -> None:
    """Called when the run of one object fails (the error is then raised to the caller)."""


# --------------------------------------------------------------------------------------------
# Observers: each stage.
# --------------------------------------------------------------------------------------------


@hookspec
def gbc_before_stage(stage: str, plugin: str, obj: "ObjectModel") -> None:
    """Called before stage ``stage`` runs plugin ``plugin`` on ``obj``."""


@hookspec
def gbc_after_stage(stage: str, plugin: str, obj: "ObjectModel", output: Any, seconds: float) -> None:
    """Called after a stage returned ``output``, with its wall time in seconds."""


@hookspec
def gbc_on_stage_error(stage: str, plugin: str, obj: "ObjectModel", error: BaseException) -> None:
    """Called when a stage raised ``error`` (before the pipeline-level error hook)."""
