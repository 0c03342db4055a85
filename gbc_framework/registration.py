"""Small frozen records that provider hooks yield to register plugins (after conda's plugin types)."""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable, Iterable, Sequence

from pydantic import BaseModel, ConfigDict

if TYPE_CHECKING:  # pragma: no cover
    from .hands.description import HandDescription


class PluginParams(BaseModel):
    """Base of every plugin's params model: unknown keys are rejected, values are validated, and
    a number must be finite (``.inf`` would lift a budget for ever). A field's docstring is its description."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False, use_attribute_docstrings=True)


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
    requires: tuple[str, ...] = ()
    """Python modules the plugin imports when it runs (an optional extra); a pipeline choosing it is
    refused while one is missing, and ``gbc plugins`` says which, with ``install``."""
    install: str = ""
    """How to install what ``requires`` names (``pip install 'gbc-grasping[physics]'``)."""

    def missing(self) -> tuple[str, ...]:
        """The modules of ``requires`` that cannot be imported here."""
        import importlib.util

        return tuple(m for m in self.requires if importlib.util.find_spec(m) is None)


@dataclass(frozen=True)
class HandModel:
    """A hand model: ``load()`` returns its :class:`~gbc_framework.hands.description.HandDescription`
    (URDF, palm and fingertip links, pads, approach)."""

    name: str
    load: Callable[[], "HandDescription"]
    description: str = ""
    fingers: int = 0


@dataclass(frozen=True)
class CommandContext:
    """What a ``gbc`` subcommand gets besides its arguments: the plugin registry, and a way to print
    warnings the way every command does (``gbc: warning: ...`` on stderr)."""

    manager: Any  # the gbc_framework.manager.PluginManager (not imported: the manager imports this module)
    warn: Callable[[Sequence[str]], None]


@dataclass(frozen=True)
class Subcommand:
    """A ``gbc`` subcommand: ``add_arguments(parser)`` declares its options, ``run(args, context)``
    does the work and returns the exit code (raise :class:`~gbc_framework.errors.GBCError` for a
    one-line error)."""

    name: str
    run: Callable[[argparse.Namespace, CommandContext], int]
    add_arguments: Callable[[argparse.ArgumentParser], None]
    help: str = ""
