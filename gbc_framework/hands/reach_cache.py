"""A disk cache of the hands' sampled reach (:func:`.workspace.reach_maps`, the workspace spheres and
the finger sets' meeting points): the same hand, sample count, seed and package versions give the
same figures, so a run with a hand does not sample them again.

The cache folder is ``$GBC_CACHE_DIR``, else ``$XDG_CACHE_HOME/gbc``, else ``~/.cache/gbc``. A file
that cannot be read is recomputed and replaced; a folder that cannot be written is not used."""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np
from scipy.spatial import cKDTree

from ..destinations import atomic_write
from ..errors import GBCError
from ..version import __version__, installed_versions
from .urdf_model import UrdfHand
from .workspace import ReachGrid, ReachMap, Workspaces, finger_workspaces, meeting_point, reach_maps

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


@dataclass(frozen=True)
class HandReach:
    """What the ``rlg`` placer samples once per hand: the fingers' workspace spheres, their reach maps,
    and where each finger set's tips close (:func:`.workspace.meeting_point`)."""

    workspaces: Workspaces
    maps: dict[str, ReachMap]
    meeting: dict[tuple[str, ...], np.ndarray]


def cached_hand_reach(
    hand: UrdfHand, orders: Sequence[Sequence[str]], samples: int = 50000, seed: int = 1
) -> HandReach:
    """The reach maps (:func:`cached_reach_maps`), and the workspaces and meeting points, which are read
    from a small JSON file next to the maps when it holds them (else computed and stored)."""
    maps = cached_reach_maps(hand, samples, seed)
    path = cache_dir() / f"derived-{hand.name}-{cache_key(hand, samples, seed)}.json"
    try:
        stored = json.loads(path.read_text()) if path.is_file() else {}
        ws = stored.get("workspaces")
        workspaces = Workspaces(
            tuple(ws["fingers"]), np.array(ws["centres"]), np.array(ws["radii"]), ws["aperture"], ws["pad_radius"]
        )
        meeting = {tuple(k.split(",")): np.array(v) for k, v in stored["meeting"].items()}
        if list(workspaces.fingers) != [f.name for f in hand.fingers] or workspaces.centres.shape != (
            len(hand.fingers),
            3,
        ):
            raise ValueError("another hand's figures")
    except Exception:  # missing, truncated or foreign: computed again below and replaced
        workspaces, meeting = finger_workspaces(hand), {}
    missing = [tuple(o) for o in orders if tuple(o) not in meeting]
    for order in missing:
        meeting[order] = meeting_point(maps, list(order))
    if missing or not path.is_file():
        data = {
            "workspaces": {
                "fingers": list(workspaces.fingers),
                "centres": workspaces.centres.tolist(),
                "radii": workspaces.radii.tolist(),
                "aperture": float(workspaces.aperture),
                "pad_radius": float(workspaces.pad_radius),
            },
            "meeting": {",".join(k): v.tolist() for k, v in meeting.items()},
        }
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            atomic_write(path, lambda tmp: tmp.write_text(json.dumps(data)))
        except (OSError, GBCError):  # a read-only home: the cache is an optimisation, never a failure
            pass
    return HandReach(workspaces, maps, {tuple(o): meeting[tuple(o)] for o in orders})
