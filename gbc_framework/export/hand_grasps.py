"""The hand grasps of a ``grasp.json``, read once for every exporter: wrist pose, joint values of the
open and the closed hand, quality, and the approach (from the planned path when there is one)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from ..errors import GBCError
from ..output import approach_distance


@dataclass(frozen=True)
class ExportedGrasp:
    """One hand grasp, in the object frame unless said otherwise."""

    hand: str
    base_link: str
    wrist_pose: np.ndarray  # 4×4, places base_link in the object frame
    joint_names: tuple[str, ...]
    open_positions: tuple[float, ...]
    grasp_positions: tuple[float, ...]
    dofs: tuple[float, ...]
    quality: float
    approach_direction: np.ndarray  # unit, base_link frame
    approach_distance: float


def hand_grasps(doc: Mapping[str, Any], source: str) -> list[ExportedGrasp]:
    """The successful hand grasps of a parsed ``grasp.json``, best first (``hand_grasps``; a file
    written before it was there: its one ``hand``); none is an error."""
    if doc.get("schema") != "gbc.grasp/1":
        raise GBCError(f"{source}: not a GBC grasp result (schema gbc.grasp/1)")
    entries = doc.get("hand_grasps")
    if not isinstance(entries, list):
        entries = [doc["hand"]] if isinstance(doc.get("hand"), dict) else []
    found = [h for h in entries if isinstance(h, dict) and h.get("success")]
    if not found:
        reason = (doc.get("hand") or {}).get("reason") or "the run had no hand stage (gbc grasp --hand HAND)"
        raise GBCError(f"{source}: no hand grasp to export ({reason})")
    return [_exported(h, doc, source) for h in found]


def _exported(h: Mapping[str, Any], doc: Mapping[str, Any], source: str) -> ExportedGrasp:
    if not h.get("base_link") or not h.get("approach_direction"):
        raise GBCError(f"{source}: the hand grasp lacks its base link and approach: re-run gbc grasp with this GBC")
    names = tuple(h["joints"])
    wrist = np.asarray(h["wrist_pose"], dtype=float)
    distance = h.get("approach_distance")
    if distance is None:  # written before hand_grasps: from the planned path, when there is one
        approach = doc.get("approach") or {}
        distance = approach_distance(wrist, approach.get("waypoints"), bool(approach.get("found")))
    return ExportedGrasp(
        hand=str(h["hand"]),
        base_link=str(h["base_link"]),
        wrist_pose=wrist,
        joint_names=names,
        open_positions=tuple(float(h["open_joints"].get(n, 0.0)) for n in names),
        grasp_positions=tuple(float(h["joints"][n]) for n in names),
        dofs=tuple(float(v) for v in h.get("dofs") or ()),
        quality=float(h.get("epsilon") or 0.0),
        approach_direction=np.asarray(h["approach_direction"], dtype=float),
        approach_distance=float(distance),
    )
