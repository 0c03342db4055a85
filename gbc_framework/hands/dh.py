"""Hands given by Denavit–Hartenberg tables (:class:`HandSpec`), as published kinematic figures give
them, turned into the URDF model every hand goes through.

A :class:`HandSpec` is turned into URDF text (:func:`hand_urdf`) that :class:`.UrdfHand` loads;
joint k of a finger has ``origin = Post_{k-1} · Rz(offset_k)``, axis z, where
``Post_k = Tz(d_k) · Tx(a_k) · Rx(alpha_k)`` and ``Post_{-1}`` is the finger's base transform. A URDF
joint's value is ``ratio · q[dof]``: couplings (the DLR DIP joint) are driven by :func:`joint_values`.
Units: metres and radians.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

from .description import FingerDescription, HandDescription
from .urdf_model import UrdfHand

MM = 1e-3


@dataclass(frozen=True)
class JointSpec:
    dof: int
    ratio: float
    offset: float  # rad
    d: float  # m
    a: float  # m
    alpha: float  # rad
    lower: float  # rad, of theta − offset (m for a prismatic joint)
    upper: float
    kind: str = "revolute"  # or "prismatic": translation along the joint's z axis


@dataclass(frozen=True)
class FingerSpec:
    name: str
    base: np.ndarray  # 4×4 in the palm frame
    joints: tuple[JointSpec, ...]
    tip: np.ndarray  # fingertip point in the last joint's frame (m)
    pad: np.ndarray = field(default_factory=lambda: np.zeros(3))
    pad_normal: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0]))
    boxes: tuple[tuple[int, np.ndarray, np.ndarray], ...] = ()  # (after joint k, lo, hi) in m


@dataclass(frozen=True)
class HandSpec:
    name: str
    dofs: int
    fingers: tuple[FingerSpec, ...]
    palm_box: tuple[np.ndarray, np.ndarray]
    approach_point: np.ndarray  # where the object goes, in the palm frame
    approach_direction: np.ndarray  # the way the hand moves toward the object (palm → object), palm frame
    description: str = ""
    pad_radius: float = 0.008  # m, the fingertip pad sphere
    pad_angle: float = 60.0  # degrees, the pad's half-angle
    fingertip_force: float | None = None  # N a fingertip can press with (the physics check's actuator limits)


def rot(axis: str, deg: float) -> np.ndarray:
    """4×4 rotation about a frame axis, in degrees."""
    m = np.eye(4)
    m[:3, :3] = Rotation.from_euler(axis, deg, degrees=True).as_matrix()
    return m


def trans(x: float, y: float, z: float) -> np.ndarray:
    """4×4 translation (m)."""
    m = np.eye(4)
    m[:3, 3] = [x, y, z]
    return m


def post(j: JointSpec) -> np.ndarray:
    """The transform after a joint's rotation: Tz(d) · Tx(a) · Rx(alpha)."""
    return trans(0, 0, j.d) @ trans(j.a, 0, 0) @ rot("x", np.degrees(j.alpha))


def dh_joint(dof, ratio, offset_deg, d_mm, a_mm, alpha_deg, lo_deg, hi_deg) -> JointSpec:
    """A revolute joint from a DH table row in millimetres and degrees."""
    return JointSpec(
        dof,
        ratio,
        np.radians(offset_deg),
        d_mm * MM,
        a_mm * MM,
        np.radians(alpha_deg),
        np.radians(lo_deg),
        np.radians(hi_deg),
    )


def mm_box(k, lo, hi):
    """A collision box after joint k, corners in millimetres."""
    return (k, np.array(lo) * MM, np.array(hi) * MM)


def _origin(m: np.ndarray) -> str:
    import warnings

    xyz = " ".join(f"{v:.9g}" for v in m[:3, 3])
    with warnings.catch_warnings():  # at ±90° pitch the angles are not unique, but they still give m
        warnings.simplefilter("ignore", UserWarning)
        rpy = " ".join(f"{v:.12g}" for v in Rotation.from_matrix(m[:3, :3]).as_euler("xyz"))
    return f'<origin xyz="{xyz}" rpy="{rpy}"/>'


def _box_visual(lo: np.ndarray, hi: np.ndarray, frame: np.ndarray | None = None) -> str:
    """A box (lo..hi in ``frame``, itself given in the link's frame) as visual and collision."""
    place = (np.eye(4) if frame is None else frame) @ trans(*((lo + hi) / 2.0))
    size = " ".join(f"{v:.6g}" for v in (hi - lo))
    geo = f'<geometry><box size="{size}"/></geometry>'
    return f"<visual>{_origin(place)}{geo}</visual><collision>{_origin(place)}{geo}</collision>"


def rounded_tip(
    spec: HandSpec, f: FingerSpec
) -> tuple[dict[int, tuple[np.ndarray, np.ndarray]], np.ndarray | None, float]:
    """A finger's boxes with a rounded fingertip: the last link's box stops at the pad sphere's centre
    along the finger, and the pad sphere (centre in the tip frame, radius) covers the rest, as real
    fingertips are rounded (a box corner would dig into any curved object the pad touches).
    Prismatic (flat-jaw) fingers keep their boxes and get no sphere."""
    boxes = {k: (np.array(lo, float), np.array(hi, float)) for k, lo, hi in f.boxes}
    last = len(f.joints) - 1
    if f.joints[last].kind != "revolute" or last not in boxes:
        return boxes, None, 0.0
    radius = spec.pad_radius
    centre = np.asarray(f.pad, float) - radius * np.asarray(f.pad_normal, float) / np.linalg.norm(f.pad_normal)
    lo, hi = boxes[last]
    axis = int(np.argmax(hi - lo))
    tip = float(np.asarray(f.tip, float)[axis])
    if lo[axis] < centre[axis] < hi[axis]:
        if abs(hi[axis] - tip) <= abs(lo[axis] - tip):  # cut the end that carries the fingertip
            hi[axis] = centre[axis]
        else:
            lo[axis] = centre[axis]
    return boxes, centre - np.asarray(f.tip, float), radius


def link_boxes(spec: HandSpec) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """(link name, half extents, 4×4 placement in that link's frame) of every collision box."""
    out = [("palm", (spec.palm_box[1] - spec.palm_box[0]) / 2.0, trans(*((spec.palm_box[0] + spec.palm_box[1]) / 2.0)))]
    for f in spec.fingers:
        boxes, _, _ = rounded_tip(spec, f)
        for k, (lo, hi) in sorted(boxes.items()):
            out.append((f"{f.name}_link{k}", (hi - lo) / 2.0, post(f.joints[k]) @ trans(*((lo + hi) / 2.0))))
    return out


def joint_name(finger: str, k: int) -> str:
    return f"{finger}_joint{k}"


def hand_urdf(spec: HandSpec) -> str:
    """URDF text of the hand: palm, one chain per finger, a fixed ``<finger>_tip`` frame at each tip."""
    lo, hi = spec.palm_box
    parts = [f'<robot name="{spec.name}_hand">', f'<link name="palm">{_box_visual(lo, hi)}</link>']
    leader: dict[int, tuple[str, float]] = {}  # DOF -> (first joint driving it, its ratio)
    for f in spec.fingers:
        parent, prev = "palm", f.base
        boxes, sphere_at, sphere_r = rounded_tip(spec, f)
        for k, j in enumerate(f.joints):
            child = f"{f.name}_link{k}"
            visual = (
                _box_visual(*boxes[k], frame=post(j)) if k in boxes else ""
            )  # geometry sits after the joint's DH transform
            parts.append(f'<link name="{child}">{visual}</link>')
            mimic = ""
            if j.dof in leader:  # a coupled joint: the URDF says so, our code drives it
                lead, lead_ratio = leader[j.dof]
                mimic = f'<mimic joint="{lead}" multiplier="{j.ratio / lead_ratio:.9g}" offset="0"/>'
            else:
                leader[j.dof] = (joint_name(f.name, k), j.ratio)
            lower, upper = j.lower, j.upper
            parts.append(
                f'<joint name="{joint_name(f.name, k)}" type="{j.kind}"><parent link="{parent}"/><child '
                f'link="{child}"/>'
                f'{_origin(prev @ rot("z", np.degrees(j.offset)))}<axis xyz="0 0 1"/>'
                f'<limit lower="{lower:.9g}" upper="{upper:.9g}" effort="10" velocity="1"/>{mimic}</joint>'
            )
            parent, prev = child, post(j)
        tip = np.eye(4)
        tip[:3, 3] = f.tip
        if sphere_at is None:
            parts.append(f'<link name="{f.name}_tip"/>')
        else:
            geo = f'<geometry><sphere radius="{sphere_r:.6g}"/></geometry>'
            place = _origin(trans(*sphere_at))
            parts.append(
                f'<link name="{f.name}_tip"><visual>{place}{geo}</visual><collision>{place}{geo}</collision></link>'
            )
        parts.append(
            f'<joint name="{f.name}_tip_fixed" type="fixed"><parent link="{parent}"/><child '
            f'link="{f.name}_tip"/>{_origin(prev @ tip)}</joint>'
        )
    parts.append("</robot>")
    return "\n".join(parts)


def joint_values(spec: HandSpec, q: np.ndarray) -> dict[str, float]:
    """Every URDF joint's value (rad) from the hand's DOF vector: ratio · q[dof] (couplings included)."""
    return UrdfHand(describe(spec)).joint_values(np.asarray(q, dtype=float))


class HandKinematics:
    """Fingertips of a DH hand through its URDF model (batched forward kinematics)."""

    def __init__(self, spec: HandSpec):
        self.spec = spec
        self.model = UrdfHand(describe(spec))
        self.urdf = self.model.desc.urdf

    def fingertips(self, q: np.ndarray) -> np.ndarray:
        """Fingertip points (B, n_fingers, 3) in the palm frame for DOF vectors q (B, dofs)."""
        poses = self.model.link_poses(np.atleast_2d(np.asarray(q, dtype=float)))
        return np.stack([poses[f"{f.name}_tip"][:, :3, 3] for f in self.spec.fingers], axis=1)


def describe(spec: HandSpec) -> HandDescription:
    """The placer's view of a built-in hand: its URDF, palm link, pads and approach (one code path
    with user hands). Pad points and normals are given in each finger's ``<finger>_tip`` frame."""
    radius, angle = spec.pad_radius, spec.pad_angle
    fingers = tuple(
        FingerDescription(
            f.name,
            f"{f.name}_tip",
            np.asarray(f.pad, float) - np.asarray(f.tip, float),
            np.asarray(f.pad_normal, float) / np.linalg.norm(f.pad_normal),
            radius,
            angle,
        )
        for f in spec.fingers
    )
    return HandDescription(
        spec.name,
        hand_urdf(spec),
        "palm",
        fingers,
        np.asarray(spec.approach_point, float),
        np.asarray(spec.approach_direction, float),
        "built-in",
        spec.description,
        fingertip_force=spec.fingertip_force,
    )
