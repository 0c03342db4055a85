"""Result files: ``grasp.json`` (schema ``gbc.grasp/1``) and ``.seg`` label files (one label per input face)."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any, Mapping

import numpy as np
from scipy.spatial import cKDTree

from .destinations import atomic_write_text, check_folder
from .errors import GBCError
from .frames import OBJECT_FRAME, pose_record
from .records import ClosureResult, CloudInput, ContactGrasp, GraspPlan, HandGrasp, ObjectModel, PipelineResult

GRASP_SCHEMA = "gbc.grasp/1"
DEFAULT_APPROACH_DISTANCE = 0.1
"""Approach and retreat distance (m) of a hand grasp without a planned approach path."""
APPROACH_SUMMARY = ("found", "planner", "length", "reason")
"""What ``hand_grasps`` says of each grasp's approach (the chosen grasp's path is under ``approach``)."""
RESULT_FILES = ("grasp.json", "segmentation.seg", "grasp.png", "scene.glb", "grasp.html")
"""What ``gbc grasp`` may write into its output folder."""


def jsonable(value: Any) -> Any:
    """Plain JSON data from records, arrays and paths; NaN and ±inf become null (strict JSON)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: jsonable(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, (np.floating, float)):
        v = float(value)
        return v if math.isfinite(v) else None
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (np.bool_,)):
        return bool(value)
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    return value


def object_summary(obj: ObjectModel) -> dict[str, Any]:
    return {
        "source": str(obj.source),
        "name": obj.name,
        "faces": obj.face_count,
        "vertices": obj.vertex_count,
        "watertight": obj.watertight,
        "diagonal": obj.diagonal,
        "center_of_mass": jsonable(obj.center_of_mass),
        "torque_scale": obj.torque_scale,
        "units": obj.units,
        "input": cloud_summary(obj.cloud) if obj.cloud is not None else {"kind": "mesh"},
    }


def cloud_summary(cloud: CloudInput) -> dict[str, Any]:
    """What ``object.input`` says of a point-cloud input (``segmentation.seg`` then has a label per point)."""
    return {
        "kind": "points",
        "points": int(len(cloud.point_faces)),
        "dropped": cloud.dropped,
        "normals": cloud.normals,
        "reconstruction": cloud.method,
        "partial": cloud.partial,
        "unseen_fraction": cloud.unseen_fraction,
        "points_off_the_object": int((cloud.point_faces < 0).sum()),
    }


def contact_grasp_dict(g: ContactGrasp, cloud: CloudInput | None = None) -> dict[str, Any]:
    """A contact grasp; for a point-cloud input each contact also names its nearest input point
    (``input_point``: the index in the file, NaN rows counted out) and that point's distance."""
    contacts = [{"point": jsonable(p), "normal": jsonable(n)} for p, n in zip(g.points, g.normals)]
    if cloud is not None:
        distances, nearest = cKDTree(cloud.points).query(np.asarray(g.points))
        for contact, index, distance in zip(contacts, nearest, distances):
            contact["input_point"], contact["input_point_distance"] = int(index), float(distance)
    return {
        "fingers": g.fingers,
        "contacts": contacts,
        "mu": g.mu,
        "cone_edges": g.cone_edge_count,
        "force_closure": g.force_closure,
        "epsilon": jsonable(g.epsilon),
        "quality": jsonable(g.quality),
        "method": g.method,
    }


def closure_dict(c: ClosureResult) -> dict[str, Any]:
    return {
        "method": c.method,
        "found": c.found,
        "reason": c.reason,
        "stats": jsonable(c.stats),
        "grasps": [contact_grasp_dict(g) for g in c.grasps],
    }


def hand_dict(hand: HandGrasp | None) -> dict[str, Any] | None:
    """A hand grasp with its wrist pose also as position and quaternion of its base link (its
    alternatives are listed in ``hand_grasps``, not here)."""
    if hand is None:
        return None
    out = jsonable(dataclasses.replace(hand, alternatives=()))
    del out["alternatives"]
    out["pose"] = pose_record(hand.wrist_pose, hand.base_link) if hand.success else None
    return out


def approach_distance(wrist: np.ndarray, waypoints: Any, found: bool) -> float:
    """How far the hand comes to its grasp pose: from the approach's first waypoint, or the default
    when no approach path was found."""
    if not found or waypoints is None or len(waypoints) < 2:
        return DEFAULT_APPROACH_DISTANCE
    start = np.asarray(waypoints[0], dtype=float)
    return float(np.linalg.norm(np.asarray(wrist)[:3, 3] - start[:3, 3])) or DEFAULT_APPROACH_DISTANCE


def grasp_plan_dict(plan: GraspPlan, rank: int) -> dict[str, Any]:
    """One ranked hand grasp for ``hand_grasps``: the hand grasp, how its approach went, and the
    approach and retreat a robot executes (the retreat goes back the way the hand came, object frame)."""
    hand, approach = plan.hand, plan.approach
    found = approach is not None and approach.found
    distance = approach_distance(hand.wrist_pose, approach.waypoints if found else None, found)
    inward = hand.wrist_pose[:3, :3] @ np.asarray(hand.approach_direction or (0.0, 0.0, 1.0), dtype=float)
    summary = None if approach is None else {k: jsonable(getattr(approach, k)) for k in APPROACH_SUMMARY}
    return {
        "rank": rank,
        **hand_dict(hand),
        "approach": summary,
        "approach_distance": distance,
        "retreat_direction": jsonable(-inward),
        "retreat_distance": distance,
        "check": jsonable(plan.check),
    }


def result_dict(result: PipelineResult, seg_file: str | None = None) -> dict[str, Any]:
    """The grasp.json document for one pipeline result."""
    best = result.closure.best
    return {
        "schema": GRASP_SCHEMA,
        "object": object_summary(result.object),
        "success": result.success,
        "segmentation": {
            "method": result.segmentation.method,
            "parts": len(result.parts),
            "file": seg_file,
            "info": jsonable(result.segmentation.info),
        },
        "parts": [
            {
                "label": p.label,
                "faces": int(len(p.face_ids)),
                "area": p.area,
                "centroid": jsonable(p.centroid),
                "extents": jsonable(p.extents),
            }
            for p in result.parts
        ],
        "primitives": [jsonable(p) for p in result.primitives],
        "selection": {
            "part": result.selection.part_label,
            "method": result.selection.method,
            "scores": {str(k): jsonable(v) for k, v in result.selection.scores.items()},
            "ranking": list(result.selection.ranked()),
            "grasped_part": result.selected_part.label,
            "passed_over": [dict(a) for a in result.passed_over],
            "info": jsonable(result.selection.info),
        },
        "grasp": contact_grasp_dict(best, result.object.cloud) if best is not None else None,
        "closure": closure_dict(result.closure),
        "frames": {OBJECT_FRAME: "the input file's coordinates, metres"},
        "hand": hand_dict(result.hand),
        "hand_grasps": [grasp_plan_dict(plan, rank) for rank, plan in enumerate(result.hand_grasps, 1)],
        "approach": jsonable(result.approach),
        "check": jsonable(result.check),
        "timings": jsonable(result.timings),
        "provenance": jsonable(result.provenance),
        "warnings": list(result.warnings),
    }


def write_seg(path: str | Path, labels: np.ndarray) -> None:
    """One integer label per line, in input-face order (the segmentation benchmark's .seg format)."""
    atomic_write_text(path, "".join(f"{int(v)}\n" for v in np.asarray(labels)))


def read_seg(path: str | Path) -> np.ndarray:
    """Read a .seg file back into an integer array."""
    return np.loadtxt(path, dtype=np.int64, ndmin=1)


def write_result(result: PipelineResult, outdir: str | Path) -> tuple[Path, Path]:
    """Write ``grasp.json`` and ``segmentation.seg`` into ``outdir``; return both paths."""
    out = check_folder(outdir, RESULT_FILES[:2])
    seg_path = out / "segmentation.seg"
    json_path = out / "grasp.json"
    write_seg(seg_path, result.object.labels_for_input(result.segmentation.face_labels))
    atomic_write_text(json_path, json.dumps(result_dict(result, seg_path.name), indent=1, allow_nan=False) + "\n")
    return json_path, seg_path


def read_seg_checked(path: str | Path, faces: int, role: str) -> np.ndarray:
    """A .seg file that must hold one label per face of a mesh of ``faces`` faces; any problem is a
    one-line error naming the file (``role``: what the file is, for the message)."""
    p = Path(path)
    try:
        labels = read_seg(p)
    except FileNotFoundError:
        raise GBCError(f"{p}: file not found") from None
    except ValueError as exc:
        raise GBCError(f"{p}: not a .seg file (one integer label per line): {exc}") from None
    if labels.shape != (faces,):
        raise GBCError(f"{p}: {role} has {labels.shape[0]} labels, the mesh has {faces} faces")
    return labels


def summary_line(result: PipelineResult) -> str:
    """One line saying what a run found: parts, chosen part, force closure, hand, approach and check, time."""
    best = result.closure.best
    n_parts = len(result.parts)
    parts = f"{n_parts} part{'s' if n_parts != 1 else ''} ({result.segmentation.method})"
    chosen = f"chose part {result.selection.part_label} ({result.selection.method})"
    if result.selected_part.label != result.selection.part_label:
        chosen += f", grasped part {result.selected_part.label} (next in the ranking)"
    if result.closure.found and best is not None:
        fc = f"force closure: yes, eps = {best.epsilon:.4f}, {best.fingers} fingers"
    else:
        fc = f"force closure: no ({result.closure.reason or 'no grasp'})"
    extra = ""
    if result.hand is not None:
        extra += f", hand {result.hand.hand}: {'ok' if result.hand.success else 'failed (' + result.hand.reason + ')'}"
    if result.approach is not None:
        extra += f", approach: {'found' if result.approach.found else 'not found (' + result.approach.reason + ')'}"
    if result.check is not None:
        checked = [p for p in result.hand_grasps if p.check is not None]
        held = sum(p.check.success for p in checked)
        verdict = "holds" if result.check.success else f"fails ({result.check.reason})"
        extra += f", check: {verdict}, {held} of {len(checked)} hand grasps hold"
    return f"{result.object.source}: {parts}, {chosen}, {fc}{extra}, {result.timings.get('total', 0.0):.2f} s"
