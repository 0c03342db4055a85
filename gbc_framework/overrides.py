"""Overrides (``--seed``, ``--fingers``, ``--hand``, ``--grasps``, and the Python API's stage choices) as a patch of
pipeline data, and ``load_config``: read a pipeline file, patch it, validate it. ``build_config``
never sees a flag."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any, Mapping

from .config import NO_PLUGIN, PipelineConfig, build_config, default_pipeline_data, read_yaml
from .errors import ConfigError, PluginError
from .manager import PluginManager
from .stages import STAGES

HAND_PLACER = "rlg"
"""The hand stage's plugin that ``--hand`` selects."""
HAND_APPROACH = "ompl"
"""The approach planner ``--hand`` adds when the pipeline has none."""


def _stage(data: Mapping[str, Any], default: Mapping[str, Any], stage: str) -> dict[str, Any]:
    """The pipeline's entry for a stage (or the default's), as a fresh dict."""
    entry = (data.get("stages") or {}).get(stage) or default["stages"][stage]
    if not isinstance(entry, Mapping):
        return dict(default["stages"][stage])
    return {"plugin": entry.get("plugin"), "params": dict(entry.get("params") or {})}


def _stage_choice(data: Mapping[str, Any], default: Mapping[str, Any], stage: str, value: Any, source: str) -> dict:
    """The entry a stage choice makes: a plugin name, a full entry, or params for the current plugin."""
    if stage not in STAGES:
        raise ConfigError(source, [f"{stage}: not a stage; the stages are {', '.join(STAGES)}"])
    if isinstance(value, str):
        return {"plugin": value}
    if isinstance(value, Mapping) and "plugin" in value:
        return dict(value)
    if isinstance(value, Mapping):
        current = _stage(data, default, stage)
        current["params"].update(dict(value.get("params", value)))
        return current
    raise ConfigError(source, [f"{stage}: expected a plugin name or a mapping, got {type(value).__name__}"])


def apply_overrides(
    data: Any,
    manager: PluginManager,
    source: str,
    *,
    seed: int | None = None,
    fingers: int | None = None,
    hand: str | None = None,
    grasps: int | None = None,
    stages: Mapping[str, Any] | None = None,
) -> Any:
    """Pipeline data with the overrides written in: ``stages`` first (per stage a plugin name, a
    ``{"plugin", "params"}`` entry, or ``{"params": ...}`` updating the pipeline's own choice); then
    ``seed``; ``fingers`` into the closure plugin's params; ``hand`` puts that hand on the object with
    the ``rlg`` placer and, unless the pipeline names an approach planner, adds ``ompl``; ``grasps``
    into the hand plugin's params. Data that is
    not a mapping is returned as it is, for validation to report."""
    if seed is not None and seed < 0:
        raise ConfigError(source, [f"--seed: must be a non-negative integer, got {seed}"])
    nothing = seed is None and fingers is None and hand is None and grasps is None and not stages
    if nothing or not isinstance(data if data is not None else {}, Mapping):
        return data
    patched = copy.deepcopy(dict(data or {}))
    if not isinstance(patched.get("stages") or {}, Mapping):
        return patched
    entries = patched["stages"] = dict(patched.get("stages") or {})
    default = default_pipeline_data()
    for stage, value in (stages or {}).items():
        entries[stage] = _stage_choice(patched, default, stage, value, source)
    if seed is not None:
        patched["seed"] = seed
    if fingers is not None:
        entries["closure"] = _with_param(patched, default, manager, source, "closure", "fingers", fingers)
    if hand is not None:
        placer = _stage(patched, default, "hand")
        params = placer["params"] if placer["plugin"] == HAND_PLACER else {}
        entries["hand"] = {"plugin": HAND_PLACER, "params": {**params, "hand": hand}}
        if _stage(patched, default, "approach")["plugin"] == NO_PLUGIN:
            entries["approach"] = {"plugin": HAND_APPROACH, "params": {}}
    if grasps is not None:
        entries["hand"] = _with_param(patched, default, manager, source, "hand", "grasps", grasps)
    return patched


def _with_param(
    data: Mapping[str, Any],
    default: Mapping[str, Any],
    manager: PluginManager,
    source: str,
    stage: str,
    name: str,
    value: Any,
) -> dict[str, Any]:
    """The stage's entry with one param set by its flag (``--fingers``, ``--grasps``); a plugin
    without that param is an error naming both."""
    entry = _stage(data, default, stage)
    try:
        plugin = manager.get(stage, str(entry["plugin"]))
    except PluginError:
        plugin = None  # validation names the unknown plugin
    if plugin is not None and name not in plugin.spec.params.model_fields:
        advice = " (put a hand on the object with --hand HAND)" if plugin.name == NO_PLUGIN else ""
        raise ConfigError(source, [f"--{name}: {stage} plugin {plugin.name!r} has no {name!r} parameter{advice}"])
    entry["params"][name] = value
    return entry


def load_config(
    path: str | Path | None,
    manager: PluginManager,
    *,
    seed: int | None = None,
    fingers: int | None = None,
    hand: str | None = None,
    grasps: int | None = None,
    stages: Mapping[str, Any] | None = None,
) -> PipelineConfig:
    """Load a pipeline file (``None``: the default pipeline), apply the overrides, and validate."""
    source = "default pipeline" if path is None else str(path)
    data = {} if path is None else read_yaml(path)
    patched = apply_overrides(
        data, manager, source, seed=seed, fingers=fingers, hand=hand, grasps=grasps, stages=stages
    )
    return build_config(patched, manager, source)
