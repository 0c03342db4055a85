"""``moveit_msgs/Grasp`` messages as YAML, one per hand grasp: postures as
``trajectory_msgs/JointTrajectory``, the pose of the hand's base link as ``PoseStamped`` in the
object frame, approach and retreat as ``GripperTranslation``."""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np
import yaml

from ..frames import OBJECT_FRAME, quaternion_xyzw
from .hand_grasps import ExportedGrasp

CLOSE_SECONDS = 1
"""``time_from_start`` of the grasp posture (the open posture is at 0)."""


def _header(frame: str) -> dict[str, Any]:
    return {"frame_id": frame, "stamp": {"sec": 0, "nanosec": 0}}


def _trajectory(names: Sequence[str], positions: Sequence[float], seconds: int) -> dict[str, Any]:
    point = {
        "positions": [float(v) for v in positions],
        "velocities": [],
        "accelerations": [],
        "effort": [],
        "time_from_start": {"sec": seconds, "nanosec": 0},
    }
    return {"header": _header(""), "joint_names": list(names), "points": [point]}


def _vector(frame: str, v: np.ndarray) -> dict[str, Any]:
    x, y, z = (float(c) for c in v)
    return {"header": _header(frame), "vector": {"x": x, "y": y, "z": z}}


def grasp_message(g: ExportedGrasp, index: int) -> dict[str, Any]:
    """One ``moveit_msgs/Grasp`` as plain data. The approach is along the hand's approach direction
    (base link frame); the retreat goes back the way it came (object frame)."""
    x, y, z = (float(v) for v in g.wrist_pose[:3, 3])
    qx, qy, qz, qw = quaternion_xyzw(g.wrist_pose)
    back = -(g.wrist_pose[:3, :3] @ g.approach_direction)
    translation = {"desired_distance": g.approach_distance, "min_distance": 0.5 * g.approach_distance}
    return {
        "id": f"{g.hand}_{index}",
        "pre_grasp_posture": _trajectory(g.joint_names, g.open_positions, 0),
        "grasp_posture": _trajectory(g.joint_names, g.grasp_positions, CLOSE_SECONDS),
        "grasp_pose": {
            "header": _header(OBJECT_FRAME),
            "pose": {"position": {"x": x, "y": y, "z": z}, "orientation": {"x": qx, "y": qy, "z": qz, "w": qw}},
        },
        "grasp_quality": g.quality,
        "pre_grasp_approach": {"direction": _vector(g.base_link, g.approach_direction), **translation},
        "post_grasp_retreat": {"direction": _vector(OBJECT_FRAME, back), **translation},
        "post_place_retreat": {"direction": _vector(OBJECT_FRAME, back), **translation},
        "max_contact_force": 0.0,
        "allowed_touch_objects": [OBJECT_FRAME],
    }


def moveit_yaml(grasps: Sequence[ExportedGrasp]) -> str:
    """A YAML list of ``moveit_msgs/Grasp`` messages, best grasp first."""
    return yaml.safe_dump([grasp_message(g, i) for i, g in enumerate(grasps)], sort_keys=False, default_flow_style=None)
