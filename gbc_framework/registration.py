"""Small frozen records that provider hooks yield to register plugins (after conda's plugin types)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

from pydantic import BaseModel, ConfigDict


class PluginParams(BaseModel):
    """Base of every plugin's params model: unknown keys are rejected, values are validated."""

    model_config = ConfigDict(extra="forbid", frozen=True)


class NoParams(PluginParams):
    """Params model of a plugin that takes no parameters."""


@dataclass(frozen=True)
class StagePlugin:
    """A plugin for one stage: ``factory(params)`` returns an object with the stage's entry method."""

    name: str
    factory: Callable[[Any], Any]
    params: type[PluginParams] = NoParams
    description: str = ""


@dataclass(frozen=True)
class HandModel:
    """A hand model: ``load()`` returns its description (kinematics, fingertips, collision shapes)."""

    name: str
    load: Callable[[], Any]
    description: str = ""
    fingers: int = 0
