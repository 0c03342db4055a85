"""Small frozen records that provider hooks yield to register plugins (after conda's plugin types)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Iterable

from pydantic import BaseModel, ConfigDict


class PluginParams(BaseModel):
    """Base of every plugin's params model: unknown keys are rejected, values are validated, and
    a number must be finite (``.inf`` would lift a budget for ever)."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class NoParams(PluginParams):
    """Params model of a plugin that takes no parameters."""


@dataclass(frozen=True)
class StagePlugin:
    """A plugin for one stage: ``factory(params)`` returns an object with the stage's entry method."""

    name: str
    factory: Callable[[Any], Any]
    params: type[PluginParams] = NoParams
    description: str = ""
    needs: tuple[str, ...] = ()
    """Stages whose plugin must not be ``none`` for this one to work (``ompl`` approaches a hand)."""
    check: Callable[[Any, Any], Iterable[str]] | None = None
    """``check(params, manager)``: problems with validated params that need the registry (a hand
    name), each ``"field: message"``; run by ``build_config``, so ``gbc validate`` reports them."""


@dataclass(frozen=True)
class HandModel:
    """A hand model: ``load()`` returns its description (kinematics, fingertips, collision shapes)."""

    name: str
    load: Callable[[], Any]
    description: str = ""
    fingers: int = 0
