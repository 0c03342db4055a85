"""Hands by name or description file -> a checked hand model, built once per process (URDF parse,
kinematic tree, collision shapes)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from .description import HandDescription, load_description
from .urdf_model import UrdfHand

if TYPE_CHECKING:  # pragma: no cover
    from gbc_framework.manager import PluginManager

_CACHE: dict[str, UrdfHand] = {}


def is_description_path(ref: str) -> bool:
    """Whether a hand reference names a description file rather than a registered hand."""
    return ref.endswith((".yaml", ".yml")) or "/" in ref


def load_hand(source: str | Path | HandDescription) -> UrdfHand:
    """Build a hand model from a description (or its YAML file) and check it: a bad URDF or a link
    name that does not exist fails here, naming the file."""
    desc = source if isinstance(source, HandDescription) else load_description(source)
    return UrdfHand(desc)


def resolve_hand(ref: str, manager: "PluginManager") -> UrdfHand:
    """A registered hand's name (``manager.hand``) or a hand description YAML path -> its model."""
    if is_description_path(ref):
        key = f"file:{Path(ref).resolve()}"
        if key not in _CACHE:
            _CACHE[key] = load_hand(ref)
        return _CACHE[key]
    registered = manager.hand(ref)  # an unknown name lists the registered hands
    key = f"{registered.provider}:{ref}"
    if key not in _CACHE:
        _CACHE[key] = load_hand(registered.spec.load())
    return _CACHE[key]
