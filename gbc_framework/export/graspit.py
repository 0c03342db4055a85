"""A GraspIt! world file: the object as a graspable body at the origin and the hand at its grasp
pose with its DOF values. GraspIt! works in millimetres; its ``fullTransform`` is
``(qw qx qy qz)[x y z]``."""

from __future__ import annotations

import html
from pathlib import Path

from ..frames import quaternion_xyzw
from .hand_grasps import ExportedGrasp

ROBOT_FILES = {
    "dlr": "models/robots/DLR/DLR.xml",
    "rutgers": "models/robots/Rutgers/Rutgers.xml",
    "barrett": "models/robots/Barrett/Barrett.xml",
}
"""GraspIt!'s robot file (relative to $GRASPIT) of the hands it ships; others by name."""


def full_transform(matrix) -> str:
    """A 4×4 pose (metres) as GraspIt!'s ``(qw qx qy qz)[x y z]`` in millimetres."""
    qx, qy, qz, qw = quaternion_xyzw(matrix)
    x, y, z = (1000.0 * float(v) for v in matrix[:3, 3])
    return f"({qw:+.9g} {qx:+.9g} {qy:+.9g} {qz:+.9g})[{x:+.9g} {y:+.9g} {z:+.9g}]"


def graspit_world(grasp: ExportedGrasp, mesh: str | Path) -> str:
    """The world XML for one hand grasp of the object in ``mesh``."""
    robot = ROBOT_FILES.get(grasp.hand, f"models/robots/{grasp.hand}/{grasp.hand}.xml")
    dofs = " ".join(f"{v:+.9g}" for v in grasp.dofs)
    return (
        '<?xml version="1.0" ?>\n<world>\n'
        "  <graspableBody>\n"
        f"    <filename>{html.escape(str(mesh))}</filename>\n"
        "    <transform><fullTransform>(+1 +0 +0 +0)[+0 +0 +0]</fullTransform></transform>\n"
        "  </graspableBody>\n"
        "  <robot>\n"
        f"    <filename>{html.escape(robot)}</filename>\n"
        f"    <!-- GBC hand {html.escape(grasp.hand)}: DOF values in radians (metres for sliding joints), "
        f"base link {html.escape(grasp.base_link)}, quality eps {grasp.quality:.6g} -->\n"
        f"    <dofValues>{dofs}</dofValues>\n"
        f"    <transform><fullTransform>{full_transform(grasp.wrist_pose)}</fullTransform></transform>\n"
        "  </robot>\n"
        "</world>\n"
    )
