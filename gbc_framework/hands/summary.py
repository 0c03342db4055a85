"""What ``gbc hand`` reports about a hand: DOFs and joint limits, coupled joints, fingers with their
pads and reachable workspaces, collision shapes and the largest aperture."""

from __future__ import annotations

from typing import Any

import numpy as np

from .urdf_model import UrdfHand
from .workspace import finger_workspaces


def hand_summary(hand: UrdfHand) -> dict[str, Any]:
    """The hand's kinematics as plain data (what ``gbc hand --json`` prints); metres and radians."""
    ws = finger_workspaces(hand)
    return {
        "name": hand.name,
        "source": hand.desc.source,
        "dofs": hand.dofs,
        "aperture_m": round(ws.aperture, 4),
        "joints": [
            {"name": n, "lower": float(lo), "upper": float(hi)}
            for n, lo, hi in zip(hand.dof_joints, hand.lower, hand.upper)
        ],
        "coupled": [n for n in hand.joint_names if n not in hand.dof_joints],
        "fingers": [
            {
                "name": f.name,
                "tip_link": f.tip_link,
                "pad_radius_m": f.pad_radius,
                "pad_angle_deg": f.pad_angle,
                "dofs": [hand.dof_joints[i] for i in hand.finger_dofs(f.name)],
                "workspace_centre_m": [round(float(v), 4) for v in ws.centres[i]],
                "workspace_radius_m": round(float(ws.radii[i]), 4),
            }
            for i, f in enumerate(hand.fingers)
        ],
        "collision_shapes": len(hand.shapes),
        "fingertip_force_n": hand.desc.fingertip_force,
    }


def summary_lines(info: dict[str, Any]) -> list[str]:
    """The summary as text lines, millimetres for the pads and workspaces."""
    lines = [
        f"{info['name']} ({info['source']}): {info['dofs']} DOF, {len(info['fingers'])} fingers, "
        f"{info['collision_shapes']} collision shapes, max aperture {info['aperture_m']:.3f} m"
    ]
    if info["coupled"]:
        lines.append(f"  coupled joints (driven by GBC): {', '.join(info['coupled'])}")
    for f in info["fingers"]:
        centre = np.round(np.array(f["workspace_centre_m"]) * 1000).tolist()
        lines.append(
            f"  {f['name']:<8} tip {f['tip_link']}, pad r {1000 * f['pad_radius_m']:.1f} mm, DOFs "
            f"{', '.join(f['dofs'])}; "
            f"workspace sphere r {1000 * f['workspace_radius_m']:.0f} mm at {centre} mm"
        )
    return lines
