"""Re-running the check stage on the hand grasps recorded in a ``grasp.json`` (perhaps edited by
hand): the records are rebuilt from the file, the check plugin is built alone, and its verdicts are
written back into a copy of the document."""

from __future__ import annotations

import copy
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from .claims import checked_grasp_check
from .config import NO_PLUGIN, read_yaml, stage_choice
from .documents import read_document
from .errors import GBCError
from .hand_records import ApproachPath, FingerContact, GraspCheck, GraspPlan, HandGrasp
from .manager import PluginManager
from .meshio import load_object
from .output import jsonable
from .pipeline import build_stage_plugin
from .records import ObjectModel
from .stages import stage_context
from .units import UNIT_SCALES

DEFAULT_CHECKER = "mujoco"
"""The check plugin used when the recorded run had none."""


@dataclass(frozen=True)
class RecordedGrasps:
    """The hand grasps of a grasp.json, best first, with the friction coefficient and seed of the run."""

    plans: tuple[GraspPlan, ...]
    mu: float
    seed: int
    source: str


def _matrix(value: Any, where: str) -> np.ndarray:
    m = np.asarray(value, dtype=float) if isinstance(value, list) else np.zeros(0)
    if m.shape != (4, 4) or not np.isfinite(m).all():
        raise GBCError(f"{where}: expected a 4×4 matrix of numbers")
    return m


def _joints(value: Any, where: str) -> dict[str, float]:
    if not isinstance(value, Mapping):
        raise GBCError(f"{where}: expected a mapping joint name -> value")
    try:
        return {str(k): float(v) for k, v in value.items()}
    except (TypeError, ValueError):
        raise GBCError(f"{where}: joint values must be numbers") from None


def _contacts(value: Any, where: str) -> tuple[FingerContact, ...]:
    if not isinstance(value, list):
        raise GBCError(f"{where}: expected a list of finger contacts")
    out = []
    for i, c in enumerate(value):
        try:
            out.append(
                FingerContact(
                    str(c["finger"]),
                    str(c.get("link", "")),
                    np.asarray(c["point"], float),
                    np.asarray(c["normal"], float),
                )
            )
        except (KeyError, TypeError, ValueError):
            raise GBCError(f"{where}[{i}]: expected finger, point and normal") from None
    return tuple(out)


def recorded_grasps(doc: Mapping[str, Any], source: str) -> RecordedGrasps:
    """The successful hand grasps of a parsed grasp.json; none is an error naming the file."""
    if doc.get("schema") != "gbc.grasp/1":
        raise GBCError(f"{source}: not a GBC grasp result (schema gbc.grasp/1)")
    entries = doc.get("hand_grasps")
    if not isinstance(entries, list) or not entries:
        raise GBCError(f"{source}: no hand grasps to check (run gbc grasp with --hand HAND)")
    plans = []
    for i, h in enumerate(entries):
        where = f"{source}: hand_grasps[{i}]"
        if not isinstance(h, Mapping) or not h.get("success"):
            continue
        dofs = h.get("dofs")
        if not isinstance(dofs, list) or not all(isinstance(v, (int, float)) for v in dofs):
            raise GBCError(f"{where}.dofs: expected the hand's DOF vector (a list of numbers)")
        hand = HandGrasp(
            hand=str(h.get("hand", "")),
            success=True,
            wrist_pose=_matrix(h.get("wrist_pose"), f"{where}.wrist_pose"),
            joints=_joints(h.get("joints"), f"{where}.joints"),
            dofs=tuple(float(v) for v in dofs),
            open_joints=_joints(h.get("open_joints") or {}, f"{where}.open_joints"),
            base_link=str(h.get("base_link", "")),
            approach_direction=tuple(float(v) for v in h.get("approach_direction") or ()),
            epsilon=float(h.get("epsilon") or 0.0),
            contacts=_contacts(h.get("contacts") or [], f"{where}.contacts"),
        )
        approach = None
        summary = h.get("approach")
        if isinstance(summary, Mapping) and summary.get("found") and i == 0:
            full = doc.get("approach") or {}  # the path and finger pre-shape are recorded for the first grasp
            approach = ApproachPath(
                found=True,
                waypoints=np.zeros((0, 4, 4)),
                planner=str(summary.get("planner", "")),
                hand_joints=_joints(full.get("hand_joints") or {}, f"{source}: approach.hand_joints"),
            )
        plans.append(GraspPlan(hand, approach))
    if not plans:
        raise GBCError(f"{source}: no successful hand grasp to check")
    grasp = doc.get("grasp") or {}
    mu = grasp.get("mu")
    if not isinstance(mu, (int, float)) or not mu > 0:
        raise GBCError(f"{source}: grasp.mu: the run's friction coefficient is missing")
    seed = int(((doc.get("provenance") or {}).get("seed")) or 0)
    return RecordedGrasps(tuple(plans), float(mu), seed, source)


def recorded_checker(doc: Mapping[str, Any], manager: PluginManager, pipeline: str | Path | None = None):
    """The check plugin to run, built and bound alone: the pipeline file's check stage when one is
    given, else the recorded run's, else ``mujoco`` with its defaults."""
    if pipeline is not None:
        source = str(pipeline)
        data = read_yaml(pipeline)
        stages = data.get("stages") if isinstance(data, Mapping) else None
        entry = stages.get("check") if isinstance(stages, Mapping) else None
        if not isinstance(entry, Mapping):
            raise GBCError(f"{source}: stages.check: the file names no check plugin")
    else:
        source = "the recorded run's pipeline"
        recorded = (((doc.get("provenance") or {}).get("config") or {}).get("stages") or {}).get("check")
        ran = isinstance(recorded, Mapping) and recorded.get("plugin") not in (None, NO_PLUGIN)
        entry = dict(recorded) if ran else {"plugin": DEFAULT_CHECKER}
    choice = stage_choice("check", entry, manager, source)
    if choice.plugin.name == NO_PLUGIN:
        raise GBCError(f"{source}: stages.check is {NO_PLUGIN!r}: name a check plugin (e.g. {DEFAULT_CHECKER})")
    return build_stage_plugin("check", choice, manager), choice.plugin.name


def run_checks(obj: ObjectModel, grasps: RecordedGrasps, checker, name: str = "check") -> list[GraspCheck | None]:
    """The checker's verdict on every recorded grasp, each with the random stream the check stage
    gets in a pipeline run of the same seed; a failure names the file, the grasp and the plugin."""
    out = []
    for i, plan in enumerate(grasps.plans):
        ctx = stage_context(grasps.seed, "check")
        try:
            verdict = checker.check(obj, plan, grasps.mu, ctx)
            if verdict is not None and not isinstance(verdict, GraspCheck):
                raise TypeError(f"returned {type(verdict).__name__}, expected GraspCheck or None")
            out.append(checked_grasp_check(verdict))
        except GBCError as exc:
            raise GBCError(f"{grasps.source}: hand grasp {i + 1}: {exc}") from exc
        except (Exception, SystemExit) as exc:  # a plugin's crash, in one line
            raise GBCError(
                f"{grasps.source}: hand grasp {i + 1}: check plugin {name!r} failed: {type(exc).__name__}: {exc}"
            ) from exc
    return out


def with_checks(doc: Mapping[str, Any], checks: list[GraspCheck | None]) -> dict[str, Any]:
    """A copy of the document with each successful hand grasp's check (and the first one's) replaced."""
    out = copy.deepcopy(dict(doc))
    successful = [h for h in out.get("hand_grasps", []) if isinstance(h, dict) and h.get("success")]
    for entry, check in zip(successful, checks):
        entry["check"] = jsonable(check)
    out["check"] = jsonable(checks[0]) if checks else None
    return out


@dataclass(frozen=True)
class RecheckResult:
    """The verdicts of a re-run check and the grasp.json document carrying them."""

    checks: tuple[GraspCheck | None, ...]
    document: dict[str, Any]
    checker: str
    mesh: Path


def recorded_mesh(doc: Mapping[str, Any], grasp_file: Path) -> Path:
    """The run's input file: as recorded, else beside the grasp.json."""
    source = str((doc.get("object") or {}).get("source") or "")
    if not source:
        raise GBCError(f"{grasp_file}: object.source is missing: name the mesh with --mesh")
    for candidate in (Path(source), grasp_file.parent / source, grasp_file.parent / Path(source).name):
        if candidate.is_file():
            return candidate
    raise GBCError(f"{grasp_file}: the run's object {source} is not found: name the mesh with --mesh")


def recheck_file(
    grasp_file: str | Path,
    *,
    mesh: str | Path | None = None,
    pipeline: str | Path | None = None,
    manager: PluginManager | None = None,
) -> RecheckResult:
    """Re-run the check stage on every successful hand grasp of a grasp.json (see :func:`recorded_checker`)."""
    path = Path(grasp_file)
    doc = read_document(path, "grasp result", json_format=True)
    if not isinstance(doc, dict):
        raise GBCError(f"{path}: not a GBC grasp result")
    grasps = recorded_grasps(doc, str(path))
    manager = manager or PluginManager()
    checker, name = recorded_checker(doc, manager, pipeline)
    mesh_path = Path(mesh) if mesh is not None else recorded_mesh(doc, path)
    units = (doc.get("object") or {}).get("units")
    obj = load_object(mesh_path, units=units if units in UNIT_SCALES else None)
    checks = run_checks(obj, grasps, checker, name)
    return RecheckResult(tuple(checks), with_checks(doc, checks), name, mesh_path)
