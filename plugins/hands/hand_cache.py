"""Hand models resolved by name or description file, built once per process (URDF parse, pk chains)."""
from __future__ import annotations

from pathlib import Path

from .description import load_description
from .urdf_model import UrdfHand

_CACHE: dict[str, UrdfHand] = {}


def is_description_path(ref: str) -> bool:
    return ref.endswith((".yaml", ".yml")) or "/" in ref


def resolve_hand(ref: str, manager) -> UrdfHand:
    """A registered hand's name (``manager.hand``) or a hand description YAML path -> its model."""
    if is_description_path(ref):
        key = f"file:{Path(ref).resolve()}"
        if key not in _CACHE:
            _CACHE[key] = UrdfHand(load_description(ref))
        return _CACHE[key]
    registered = manager.hand(ref)  # an unknown name lists the registered hands
    key = f"{registered.provider}:{ref}"
    if key not in _CACHE:
        _CACHE[key] = UrdfHand(registered.spec.load())
    return _CACHE[key]
