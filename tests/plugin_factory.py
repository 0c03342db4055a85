"""Test helper: a pluggy plugin object registering one stage plugin whose entry method is a plain function."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from gbc_framework import NoParams, StagePlugin, hookimpl
from gbc_framework.stages import STAGE_TABLE


def provider(stage: str, name: str, entry: Callable[..., Any], params: type = NoParams) -> object:
    """Registers plugin ``name`` of ``stage``: its stage method (``segment``, ``plan``...) calls ``entry``
    with the method's arguments; its params model is ``params``."""
    spec = next(s for s in STAGE_TABLE if s.name == stage)
    (method,) = [n for n, v in vars(spec.interface).items() if callable(v) and not n.startswith("_")]
    plugin_class = type(name, (), {"__init__": lambda self, params: None, method: lambda self, *args: entry(*args)})

    def provide(self):
        yield StagePlugin(name, plugin_class, params)

    return type(f"{name}-provider", (), {spec.hook: hookimpl(provide)})()
