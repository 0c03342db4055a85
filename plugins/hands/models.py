"""Hand models written by us from published kinematic figures (Denavit–Hartenberg tables): the DLR
hand (4 fingers, 12 DOF, coupled DIP) and the Rutgers hand (5 fingers, 19 DOF).

A :class:`HandSpec` is turned into URDF text (:func:`hand_urdf`) that pytorch-kinematics loads;
joint k of a finger has ``origin = Post_{k-1} · Rz(offset_k)``, axis z, where
``Post_k = Tz(d_k) · Tx(a_k) · Rx(alpha_k)`` and ``Post_{-1}`` is the finger's base transform. A URDF
joint's value is ``ratio · q[dof]``: couplings (the DLR DIP joint) are driven by :func:`joint_values`,
since pytorch-kinematics ignores ``<mimic>``. Units: metres and radians.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

from .description import FingerDescription, HandDescription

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


def _rot(axis: str, deg: float) -> np.ndarray:
    m = np.eye(4)
    m[:3, :3] = Rotation.from_euler(axis, deg, degrees=True).as_matrix()
    return m


def _trans(x: float, y: float, z: float) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = [x, y, z]
    return m


def _post(j: JointSpec) -> np.ndarray:
    return _trans(0, 0, j.d) @ _trans(j.a, 0, 0) @ _rot("x", np.degrees(j.alpha))


def _joint(dof, ratio, offset_deg, d_mm, a_mm, alpha_deg, lo_deg, hi_deg) -> JointSpec:
    return JointSpec(dof, ratio, np.radians(offset_deg), d_mm * MM, a_mm * MM, np.radians(alpha_deg), np.radians(lo_deg), np.radians(hi_deg))


def _box(k, lo, hi):
    return (k, np.array(lo) * MM, np.array(hi) * MM)


def dlr_hand() -> HandSpec:
    bases = {
        "thumb": _trans(-44.5493 * MM, 26.5 * MM, 19.85 * MM) @ _rot("x", 180) @ _rot("z", 90),
        "index": _trans(-1.92188 * MM, 134.5 * MM, 39.0717 * MM) @ _rot("x", 6),
        "middle": _trans(0, 134.5 * MM, 0),
        "ring": _trans(-2.17275 * MM, 134.5 * MM, -39.0717 * MM) @ _rot("x", -6),
    }
    abduction = {"thumb": (-30, 30), "index": (-30, 10), "middle": (-30, 30), "ring": (-10, 30)}
    boxes = (_box(1, (-88.0, -13.5, -13.5), (10.3, 13.5, 13.5)), _box(2, (-51.5, -11.5, -11.6), (10.0, 11.5, 11.6)),
             _box(3, (-11.0, -11.0, -10.0), (11.0, 11.0, 46.6)))
    fingers = []
    for c, (name, base) in enumerate(bases.items()):
        lo, hi = abduction[name]
        joints = (
            _joint(3 * c, 1.0, 90, 0, 0, -90, -20, 70),
            _joint(3 * c + 1, 1.0, 0, 0, 100.35, 90, lo, hi),
            _joint(3 * c + 2, 1.0, 0, 0, 40, 0, 0, 100),
            _joint(3 * c + 2, 1.047619, 90, 0, 0, 90, 0, 104.7619),
        )
        fingers.append(FingerSpec(name, base, joints, np.array([0, 0, 46.56]) * MM, np.array([10.07, 0, 39.35]) * MM,
                                  np.array([0.94, 0.13, 0.31]) / np.linalg.norm([0.94, 0.13, 0.31]), boxes))
    return HandSpec("dlr", 12, tuple(fingers), (np.array([-56.6, -1.5, -66.4]) * MM, np.array([42.3, 146.5, 68.8]) * MM),
                    np.array([-30, 90, 0]) * MM, np.array([-1.0, 0.0, 0.0]), "DLR hand: 4 fingers, 12 DOF, coupled DIP joints")


def rutgers_hand() -> HandSpec:
    thumb_base = _trans(59.055 * MM, 8.763 * MM, 49.53 * MM) @ _rot("z", 35) @ _rot("y", -40) @ _rot("x", -40)
    t = 7.94
    fingers = [FingerSpec("thumb", thumb_base, (
        _joint(0, 1.0, 0, 0, 0, 90, 0, 30),
        _joint(1, 1.0, 0, 0, 39.4335, -90, -30, 30),
        _joint(2, 1.0, 0, 0, 0, 0, 0, 90),
    ), np.array([38.1, 0, 0]) * MM, np.array([38.1, 0, 0]) * MM, np.array([1.0, 0.0, 0.0]),
        (_box(1, (-42.6, -t, -t), (5.6, t, t)), _box(2, (-2.7, -t, -t), (38.1, t, t))))]
    for i, (name, z) in enumerate((("index", 33.02), ("middle", 11.43), ("ring", -10.16), ("little", -29.21))):
        d0 = 3 + 4 * i
        joints = (
            _joint(d0, 1.0, 0, 0, 0, 90, 0, 90),
            _joint(d0 + 1, 1.0, 0, 0, 39.4335, -90, -10, 10),
            _joint(d0 + 2, 1.0, 0, 0, 38.862, 0, 0, 100),
            _joint(d0 + 3, 1.0, 0, 0, 0, 0, 0, 100),
        )
        fingers.append(FingerSpec(name, _trans(91.059 * MM, 0, z * MM), joints, np.array([31.75, 0, 0]) * MM,
                                  np.array([31.75, 0, 0]) * MM, np.array([1.0, 0.0, 0.0]),
                                  (_box(1, (-46.3, -t, -t), (5.0, t, t)), _box(2, (-41.5, -t, -t), (5.6, t, t)), _box(3, (-2.7, -t, -t), (31.75, t, t)))))
    return HandSpec("rutgers", 19, tuple(fingers), (np.array([-9.0, -9.7, -38.8]) * MM, np.array([95.9, 17.4, 54.3]) * MM),
                    np.array([40.0, 60.0, 0.0]) * MM, np.array([0.0, 1.0, 0.0]), "Rutgers hand: 5 fingers, 19 DOF")


def barrett_hand() -> HandSpec:
    """A Barrett-like 3-finger hand (BH-280 figures): one spread DOF shared by fingers 1 and 2
    (0..180°), each finger a proximal joint (70 mm link) and a distal joint coupled at 1/3 with
    +40° offset (55 mm link), limits 0..144°; spread link 50 mm. Palm normal +z; fingers start
    along +x (spread fingers) and −x (the fixed thumb) at 25 mm from the palm centre."""
    r = 25.0
    fingers = []
    for c, (name, side, spread_sign) in enumerate((("finger1", 1.0, 1.0), ("finger2", 1.0, -1.0), ("thumb", -1.0, 0.0))):
        y = {0: 25.0, 1: -25.0, 2: 0.0}[c]
        base = _trans(side * r * MM, y * MM, 0) @ (_rot("z", 0) if side > 0 else _rot("z", 180))
        joints = []
        if spread_sign:
            joints.append(_joint(0, spread_sign, 0, 0, 50.0, 90, *((0, 180) if spread_sign > 0 else (-180, 0))))  # spread about the palm normal; limits of the joint value
        else:
            base = base @ _trans(50.0 * MM, 0, 0) @ _rot("x", 90)
        joints += [_joint(1 + c, 1.0, 0, 0, 70.0, 0, 0, 144), _joint(1 + c, 1.0 / 3.0, 40, 0, 55.0, 0, 0, 48)]
        t = 10.0
        boxes = tuple(_box(k, (-(50 if k == 0 else (70 if k == len(joints) - 2 else 55)), -t, -t), (0.0, t, t)) for k in range(len(joints)))
        fingers.append(FingerSpec(name, base, tuple(joints), np.zeros(3), np.array([-10.0, 10.0, 0.0]) * MM, np.array([0.0, 1.0, 0.0]), boxes))
    return HandSpec("barrett", 4, tuple(fingers), (np.array([-45.0, -45.0, -80.0]) * MM, np.array([45.0, 45.0, 0.0]) * MM),
                    np.array([0.0, 0.0, 60.0]) * MM, np.array([0.0, 0.0, 1.0]), "Barrett-like hand: 3 fingers, 4 DOF (shared spread, coupled distal joints)")


def parallel_jaw() -> HandSpec:
    """A parallel-jaw gripper: two 20 × 10 × 50 mm fingers, each sliding 0..42.5 mm toward the
    centre along ±x (one DOF drives both), palm normal +z."""
    fingers = []
    for name, sign in (("left", -1.0), ("right", 1.0)):
        base = _trans(sign * 45.0 * MM, 0, 0) @ _rot("y", -90 * sign)  # joint z axis points to the centre
        slide = JointSpec(0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0425, kind="prismatic")
        back = np.linalg.inv(_rot("y", -90 * sign))  # finger frame aligned with the palm again
        tip = (back @ np.array([0.0, 0.0, 50.0 * MM, 1.0]))[:3]
        corners = np.array([[-5.0, -10.0, 0.0], [5.0, 10.0, 50.0]]) * MM @ back[:3, :3].T  # the finger, in the joint frame
        normal = back[:3, :3] @ np.array([-sign, 0.0, 0.0])  # the pad faces the other jaw
        pad = (back @ np.array([-sign * 5.0 * MM, 0.0, 40.0 * MM, 1.0]))[:3]  # on the inner face, 10 mm below the jaw's end
        fingers.append(FingerSpec(name, base, (slide,), tip, pad, normal, ((0, corners.min(axis=0), corners.max(axis=0)),)))
    return HandSpec("parallel_jaw", 1, tuple(fingers), (np.array([-60.0, -15.0, -30.0]) * MM, np.array([60.0, 15.0, 0.0]) * MM),
                    np.array([0.0, 0.0, 35.0]) * MM, np.array([0.0, 0.0, 1.0]), "parallel-jaw gripper: 2 fingers, 1 DOF, 85 mm opening")


HANDS = {"dlr": dlr_hand, "rutgers": rutgers_hand, "barrett": barrett_hand, "parallel_jaw": parallel_jaw}


def _origin(m: np.ndarray) -> str:
    import warnings

    xyz = " ".join(f"{v:.9g}" for v in m[:3, 3])
    with warnings.catch_warnings():  # at ±90° pitch the angles are not unique, but they still give m
        warnings.simplefilter("ignore", UserWarning)
        rpy = " ".join(f"{v:.12g}" for v in Rotation.from_matrix(m[:3, :3]).as_euler("xyz"))
    return f'<origin xyz="{xyz}" rpy="{rpy}"/>'


def _box_visual(lo: np.ndarray, hi: np.ndarray, frame: np.ndarray | None = None) -> str:
    """A box (lo..hi in ``frame``, itself given in the link's frame) as visual and collision."""
    place = (np.eye(4) if frame is None else frame) @ _trans(*((lo + hi) / 2.0))
    size = " ".join(f"{v:.6g}" for v in (hi - lo))
    geo = f'<geometry><box size="{size}"/></geometry>'
    return f"<visual>{_origin(place)}{geo}</visual><collision>{_origin(place)}{geo}</collision>"


def rounded_tip(spec: HandSpec, f: FingerSpec) -> tuple[dict[int, tuple[np.ndarray, np.ndarray]], np.ndarray | None, float]:
    """A finger's boxes with a rounded fingertip: the last link's box stops at the pad sphere's centre
    along the finger, and the pad sphere (centre in the tip frame, radius) covers the rest, as real
    fingertips are rounded (a box corner would dig into any curved object the pad touches).
    Prismatic (flat-jaw) fingers keep their boxes and get no sphere."""
    boxes = {k: (np.array(lo, float), np.array(hi, float)) for k, lo, hi in f.boxes}
    last = len(f.joints) - 1
    if f.joints[last].kind != "revolute" or last not in boxes:
        return boxes, None, 0.0
    radius = PADS.get(spec.name, (0.008, 60.0))[0]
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
    out = [("palm", (spec.palm_box[1] - spec.palm_box[0]) / 2.0, _trans(*((spec.palm_box[0] + spec.palm_box[1]) / 2.0)))]
    for f in spec.fingers:
        boxes, _, _ = rounded_tip(spec, f)
        for k, (lo, hi) in sorted(boxes.items()):
            out.append((f"{f.name}_link{k}", (hi - lo) / 2.0, _post(f.joints[k]) @ _trans(*((lo + hi) / 2.0))))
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
            visual = _box_visual(*boxes[k], frame=_post(j)) if k in boxes else ""  # geometry sits after the joint's DH transform
            parts.append(f'<link name="{child}">{visual}</link>')
            mimic = ""
            if j.dof in leader:  # a coupled joint: the URDF says so, our code drives it
                lead, lead_ratio = leader[j.dof]
                mimic = f'<mimic joint="{lead}" multiplier="{j.ratio / lead_ratio:.9g}" offset="0"/>'
            else:
                leader[j.dof] = (joint_name(f.name, k), j.ratio)
            lower, upper = j.lower, j.upper
            parts.append(
                f'<joint name="{joint_name(f.name, k)}" type="{j.kind}"><parent link="{parent}"/><child link="{child}"/>'
                f"{_origin(prev @ _rot('z', np.degrees(j.offset)))}<axis xyz=\"0 0 1\"/>"
                f'<limit lower="{lower:.9g}" upper="{upper:.9g}" effort="10" velocity="1"/>{mimic}</joint>'
            )
            parent, prev = child, _post(j)
        tip = np.eye(4)
        tip[:3, 3] = f.tip
        if sphere_at is None:
            parts.append(f'<link name="{f.name}_tip"/>')
        else:
            geo = f'<geometry><sphere radius="{sphere_r:.6g}"/></geometry>'
            place = _origin(_trans(*sphere_at))
            parts.append(f'<link name="{f.name}_tip"><visual>{place}{geo}</visual><collision>{place}{geo}</collision></link>')
        parts.append(f'<joint name="{f.name}_tip_fixed" type="fixed"><parent link="{parent}"/><child link="{f.name}_tip"/>{_origin(prev @ tip)}</joint>')
    parts.append("</robot>")
    return "\n".join(parts)


def joint_values(spec: HandSpec, q: np.ndarray) -> dict[str, float]:
    """Every URDF joint's value (rad) from the hand's DOF vector: ratio · q[dof] (couplings included)."""
    from .urdf_model import UrdfHand

    return UrdfHand(describe(spec)).joint_values(np.asarray(q, dtype=float))


class HandKinematics:
    """Fingertips of a DH hand through its URDF model (batched pytorch-kinematics FK, one thread)."""

    def __init__(self, spec: HandSpec):
        from .urdf_model import UrdfHand

        self.spec = spec
        self.model = UrdfHand(describe(spec))
        self.urdf = self.model.desc.urdf

    def fingertips(self, q: np.ndarray) -> np.ndarray:
        """Fingertip points (B, n_fingers, 3) in the palm frame for DOF vectors q (B, dofs)."""
        poses = self.model.link_poses(np.atleast_2d(np.asarray(q, dtype=float)))
        return np.stack([poses[f"{f.name}_tip"][:, :3, 3] for f in self.spec.fingers], axis=1)


PADS = {"dlr": (0.010, 60.0), "rutgers": (0.00794, 75.0), "barrett": (0.010, 60.0), "parallel_jaw": (0.005, 30.0)}
"""Pad-sphere radius (m) and pad half-angle (degrees) of each built-in hand."""


def describe(spec: HandSpec) -> HandDescription:
    """The placer's view of a built-in hand: its URDF, palm link, pads and approach (one code path
    with user hands). Pad points and normals are given in each finger's ``<finger>_tip`` frame."""
    radius, angle = PADS.get(spec.name, (0.008, 60.0))
    fingers = tuple(FingerDescription(f.name, f"{f.name}_tip", np.asarray(f.pad, float) - np.asarray(f.tip, float),
                                      np.asarray(f.pad_normal, float) / np.linalg.norm(f.pad_normal), radius, angle)
                    for f in spec.fingers)
    return HandDescription(spec.name, hand_urdf(spec), "palm", fingers, np.asarray(spec.approach_point, float),
                           np.asarray(spec.approach_direction, float), "built-in", spec.description)


def _installed(dist: str) -> bool:
    import importlib.metadata as metadata

    try:
        metadata.distribution(dist)
        return True
    except metadata.PackageNotFoundError:
        return False


def _allegro() -> HandDescription:
    from pathlib import Path

    from .description import load_description

    return load_description(Path(__file__).parent / "data" / "allegro_right.yaml")


def _loader(factory):
    return lambda: describe(factory())


def _register():
    from gbc_framework import HandModel, hookimpl

    @hookimpl
    def gbc_hands():
        for name, factory in HANDS.items():
            spec = factory()
            yield HandModel(name, _loader(factory), spec.description, fingers=len(spec.fingers))
        if _installed("example-robot-data"):  # optional extra: pip install -e '.[allegro]'
            yield HandModel("allegro", _allegro, "Allegro right hand (example-robot-data): 4 fingers, 16 DOF", fingers=4)

    return gbc_hands


gbc_hands = _register()
