"""Hand models written by us from published kinematic figures (Denavit–Hartenberg tables): the DLR
hand (4 fingers, 12 DOF, coupled DIP), the Rutgers hand (5 fingers, 19 DOF), a Barrett-like hand and
a parallel-jaw gripper, registered through ``gbc_hands`` with the Allegro hand when its package is
installed."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from gbc_framework import HandModel, hookimpl
from gbc_framework.hands.description import HandDescription, load_description
from gbc_framework.hands.dh import MM, FingerSpec, HandSpec, JointSpec, describe, dh_joint, mm_box, rot, trans
from gbc_framework.version import installed_versions


def dlr_hand() -> HandSpec:
    bases = {
        "thumb": trans(-44.5493 * MM, 26.5 * MM, 19.85 * MM) @ rot("x", 180) @ rot("z", 90),
        "index": trans(-1.92188 * MM, 134.5 * MM, 39.0717 * MM) @ rot("x", 6),
        "middle": trans(0, 134.5 * MM, 0),
        "ring": trans(-2.17275 * MM, 134.5 * MM, -39.0717 * MM) @ rot("x", -6),
    }
    abduction = {"thumb": (-30, 30), "index": (-30, 10), "middle": (-30, 30), "ring": (-10, 30)}
    boxes = (
        mm_box(1, (-88.0, -13.5, -13.5), (10.3, 13.5, 13.5)),
        mm_box(2, (-51.5, -11.5, -11.6), (10.0, 11.5, 11.6)),
        mm_box(3, (-11.0, -11.0, -10.0), (11.0, 11.0, 46.6)),
    )
    fingers = []
    for c, (name, base) in enumerate(bases.items()):
        lo, hi = abduction[name]
        joints = (
            dh_joint(3 * c, 1.0, 90, 0, 0, -90, -20, 70),
            dh_joint(3 * c + 1, 1.0, 0, 0, 100.35, 90, lo, hi),
            dh_joint(3 * c + 2, 1.0, 0, 0, 40, 0, 0, 100),
            dh_joint(3 * c + 2, 1.047619, 90, 0, 0, 90, 0, 104.7619),
        )
        fingers.append(
            FingerSpec(
                name,
                base,
                joints,
                np.array([0, 0, 46.56]) * MM,
                np.array([10.07, 0, 39.35]) * MM,
                np.array([0.94, 0.13, 0.31]) / np.linalg.norm([0.94, 0.13, 0.31]),
                boxes,
            )
        )
    return HandSpec(
        "dlr",
        12,
        tuple(fingers),
        (np.array([-56.6, -1.5, -66.4]) * MM, np.array([42.3, 146.5, 68.8]) * MM),
        np.array([-30, 90, 0]) * MM,
        np.array([-1.0, 0.0, 0.0]),
        "DLR hand: 4 fingers, 12 DOF, coupled DIP joints",
        pad_radius=0.01,
        pad_angle=60.0,
        fingertip_force=30.0,
    )


def rutgers_hand() -> HandSpec:
    thumb_base = trans(59.055 * MM, 8.763 * MM, 49.53 * MM) @ rot("z", 35) @ rot("y", -40) @ rot("x", -40)
    t = 7.94
    fingers = [
        FingerSpec(
            "thumb",
            thumb_base,
            (
                dh_joint(0, 1.0, 0, 0, 0, 90, 0, 30),
                dh_joint(1, 1.0, 0, 0, 39.4335, -90, -30, 30),
                dh_joint(2, 1.0, 0, 0, 0, 0, 0, 90),
            ),
            np.array([38.1, 0, 0]) * MM,
            np.array([38.1, 0, 0]) * MM,
            np.array([1.0, 0.0, 0.0]),
            (mm_box(1, (-42.6, -t, -t), (5.6, t, t)), mm_box(2, (-2.7, -t, -t), (38.1, t, t))),
        )
    ]
    for i, (name, z) in enumerate((("index", 33.02), ("middle", 11.43), ("ring", -10.16), ("little", -29.21))):
        d0 = 3 + 4 * i
        joints = (
            dh_joint(d0, 1.0, 0, 0, 0, 90, 0, 90),
            dh_joint(d0 + 1, 1.0, 0, 0, 39.4335, -90, -10, 10),
            dh_joint(d0 + 2, 1.0, 0, 0, 38.862, 0, 0, 100),
            dh_joint(d0 + 3, 1.0, 0, 0, 0, 0, 0, 100),
        )
        fingers.append(
            FingerSpec(
                name,
                trans(91.059 * MM, 0, z * MM),
                joints,
                np.array([31.75, 0, 0]) * MM,
                np.array([31.75, 0, 0]) * MM,
                np.array([1.0, 0.0, 0.0]),
                (
                    mm_box(1, (-46.3, -t, -t), (5.0, t, t)),
                    mm_box(2, (-41.5, -t, -t), (5.6, t, t)),
                    mm_box(3, (-2.7, -t, -t), (31.75, t, t)),
                ),
            )
        )
    return HandSpec(
        "rutgers",
        19,
        tuple(fingers),
        (np.array([-9.0, -9.7, -38.8]) * MM, np.array([95.9, 17.4, 54.3]) * MM),
        np.array([40.0, 60.0, 0.0]) * MM,
        np.array([0.0, 1.0, 0.0]),
        "Rutgers hand: 5 fingers, 19 DOF",
        pad_radius=0.00794,
        pad_angle=75.0,
        fingertip_force=10.0,
    )


def barrett_hand() -> HandSpec:
    """A Barrett-like 3-finger hand (BH-280 figures): one spread DOF shared by fingers 1 and 2
    (0..180°), each finger a proximal joint (70 mm link) and a distal joint coupled at 1/3 with
    +40° offset (55 mm link), limits 0..144°; spread link 50 mm. Palm normal +z; fingers start
    along +x (spread fingers) and −x (the fixed thumb) at 25 mm from the palm centre."""
    r = 25.0
    fingers = []
    for c, (name, side, spread_sign) in enumerate(
        (("finger1", 1.0, 1.0), ("finger2", 1.0, -1.0), ("thumb", -1.0, 0.0))
    ):
        y = {0: 25.0, 1: -25.0, 2: 0.0}[c]
        base = trans(side * r * MM, y * MM, 0) @ (rot("z", 0) if side > 0 else rot("z", 180))
        joints = []
        if spread_sign:
            joints.append(
                dh_joint(0, spread_sign, 0, 0, 50.0, 90, *((0, 180) if spread_sign > 0 else (-180, 0)))
            )  # spread about the palm normal; limits of the joint value
        else:
            base = base @ trans(50.0 * MM, 0, 0) @ rot("x", 90)
        joints += [dh_joint(1 + c, 1.0, 0, 0, 70.0, 0, 0, 144), dh_joint(1 + c, 1.0 / 3.0, 40, 0, 55.0, 0, 0, 48)]
        t = 10.0
        boxes = tuple(
            mm_box(k, (-(50 if k == 0 else (70 if k == len(joints) - 2 else 55)), -t, -t), (0.0, t, t))
            for k in range(len(joints))
        )
        fingers.append(
            FingerSpec(
                name,
                base,
                tuple(joints),
                np.zeros(3),
                np.array([-10.0, 10.0, 0.0]) * MM,
                np.array([0.0, 1.0, 0.0]),
                boxes,
            )
        )
    return HandSpec(
        "barrett",
        4,
        tuple(fingers),
        (np.array([-45.0, -45.0, -80.0]) * MM, np.array([45.0, 45.0, 0.0]) * MM),
        np.array([0.0, 0.0, 60.0]) * MM,
        np.array([0.0, 0.0, 1.0]),
        "Barrett-like hand: 3 fingers, 4 DOF (shared spread, coupled distal joints)",
        pad_radius=0.01,
        pad_angle=60.0,
        fingertip_force=15.0,
    )


def parallel_jaw() -> HandSpec:
    """A parallel-jaw gripper: two 20 × 10 × 50 mm fingers, each sliding 0..42.5 mm toward the
    centre along ±x (one DOF drives both), palm normal +z."""
    fingers = []
    for name, sign in (("left", -1.0), ("right", 1.0)):
        base = trans(sign * 45.0 * MM, 0, 0) @ rot("y", -90 * sign)  # joint z axis points to the centre
        slide = JointSpec(0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0425, kind="prismatic")
        back = np.linalg.inv(rot("y", -90 * sign))  # finger frame aligned with the palm again
        tip = (back @ np.array([0.0, 0.0, 50.0 * MM, 1.0]))[:3]
        corners = (
            np.array([[-5.0, -10.0, 0.0], [5.0, 10.0, 50.0]]) * MM @ back[:3, :3].T
        )  # the finger, in the joint frame
        normal = back[:3, :3] @ np.array([-sign, 0.0, 0.0])  # the pad faces the other jaw
        pad = (back @ np.array([-sign * 5.0 * MM, 0.0, 40.0 * MM, 1.0]))[
            :3
        ]  # on the inner face, 10 mm below the jaw's end
        fingers.append(
            FingerSpec(name, base, (slide,), tip, pad, normal, ((0, corners.min(axis=0), corners.max(axis=0)),))
        )
    return HandSpec(
        "parallel_jaw",
        1,
        tuple(fingers),
        (np.array([-60.0, -15.0, -30.0]) * MM, np.array([60.0, 15.0, 0.0]) * MM),
        np.array([0.0, 0.0, 35.0]) * MM,
        np.array([0.0, 0.0, 1.0]),
        "parallel-jaw gripper: 2 fingers, 1 DOF, 85 mm opening",
        pad_radius=0.005,
        pad_angle=30.0,
        fingertip_force=70.0,
    )


HANDS = {"dlr": dlr_hand, "rutgers": rutgers_hand, "barrett": barrett_hand, "parallel_jaw": parallel_jaw}


def _allegro() -> HandDescription:
    return load_description(Path(__file__).parent / "data" / "allegro_right.yaml")


def _loader(factory):
    return lambda: describe(factory())


@hookimpl
def gbc_hands():
    for name, factory in HANDS.items():
        spec = factory()
        yield HandModel(name, _loader(factory), spec.description, fingers=len(spec.fingers))
    if installed_versions(["example-robot-data"]):  # optional extra: pip install -e '.[allegro]'
        yield HandModel("allegro", _allegro, "Allegro right hand (example-robot-data): 4 fingers, 16 DOF", fingers=4)
