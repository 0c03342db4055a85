"""A disk cache of the hands' sampled reach (:func:`.workspace.reach_maps`): the same hand, sample
count, seed and package versions give the same maps, so a run with a hand does not sample them again.

The cache folder is ``$GBC_CACHE_DIR``, else ``$XDG_CACHE_HOME/gbc``, else ``~/.cache/gbc``. A file
that cannot be read is recomputed and replaced; a folder that cannot be written is not used."""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from ..destinations import atomic_write
from ..errors import GBCError
from ..version import __version__, installed_versions
from .urdf_model import UrdfHand
from .workspace import ReachGrid, ReachMap, reach_maps

CACHE_FORMAT = 2
"""2: forward kinematics in numpy (:mod:`.kinematics`), which differs from pytorch-kinematics' in the last digits."""
VERSIONED = ("numpy", "scipy")
"""Packages whose versions are part of the key: FK and sampling may differ in the last digits across them."""


def cache_dir() -> Path:
    """Where cached reach maps go."""
    if os.environ.get("GBC_CACHE_DIR"):
        return Path(os.environ["GBC_CACHE_DIR"])
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "gbc"


def cache_key(hand: UrdfHand, samples: int, seed: int) -> str:
    """A hash of everything the maps depend on: the hand's URDF and description, the sampling, versions."""
    desc = hand.desc
    fingers = [
        (f.name, f.tip_link, list(map(float, f.pad_point)), list(map(float, f.pad_normal)), f.pad_radius, f.pad_angle)
        for f in desc.fingers
    ]
    data = {
        "format": CACHE_FORMAT,
        "gbc": __version__,
        "versions": installed_versions(VERSIONED),
        "urdf": desc.urdf,
        "palm": desc.palm_link,
        "fingers": fingers,
        "open": dict(desc.open_joints),
        "lower": hand.lower.tolist(),
        "upper": hand.upper.tolist(),
        "samples": samples,
        "seed": seed,
    }
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:32]


def _save(path: Path, maps: dict[str, ReachMap]) -> None:
    arrays = {}
    for i, m in enumerate(maps.values()):
        arrays.update({f"{i}_positions": m.positions, f"{i}_normals": m.normals, f"{i}_q": m.q})
        if m.grid is not None:
            arrays.update(
                {
                    f"{i}_origin": m.grid.origin,
                    f"{i}_bits": m.grid.bits,
                    f"{i}_grid": np.array([m.grid.cell, m.grid.max_angle, *m.grid.shape], dtype=float),
                }
            )
    arrays["fingers"] = np.array(list(maps))
    atomic_write(path, lambda tmp: np.savez(tmp, **arrays))


def _load(path: Path) -> dict[str, ReachMap]:
    with np.load(path, allow_pickle=False) as data:
        maps = {}
        for i, name in enumerate(data["fingers"].tolist()):
            grid = None
            if f"{i}_grid" in data:
                cell, max_angle, *shape = data[f"{i}_grid"].tolist()
                grid = ReachGrid(data[f"{i}_origin"], cell, tuple(int(s) for s in shape), data[f"{i}_bits"], max_angle)
            positions = data[f"{i}_positions"]
            maps[name] = ReachMap(name, positions, data[f"{i}_normals"], data[f"{i}_q"], cKDTree(positions), grid)
    return maps


def cached_reach_maps(hand: UrdfHand, samples: int = 50000, seed: int = 1) -> dict[str, ReachMap]:
    """:func:`.workspace.reach_maps`, read from the cache when it holds them (else computed and stored)."""
    path = cache_dir() / f"reach-{hand.name}-{cache_key(hand, samples, seed)}.npz"
    if path.is_file():
        try:
            maps = _load(path)
            if list(maps) == [f.name for f in hand.fingers]:
                return maps
        except Exception:  # a truncated or foreign file: computed again below and replaced
            pass
    maps = reach_maps(hand, samples, seed)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        _save(path, maps)
    except (OSError, GBCError):  # a read-only home: the cache is an optimisation, never a failure
        pass
    return maps
