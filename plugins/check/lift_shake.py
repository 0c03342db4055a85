"""The lift-and-shake test on a compiled grasp scene: close the fingers on the supported object, take
the support away and turn gravity on, lift the wrist, shake it along each axis, rock it about two
horizontal axes, then hold still; measure how far the object moved in the hand.

The wrist follows a mocap target through a stiff weld; the finger actuators aim past the grasp
posture (``squeeze``) so that they press with up to their force limit once they touch.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from .scene import GraspScene

DROPPED = 0.1
"""m: once the object is this far from where the hand held it (or ten tolerances), it has fallen: stop."""


class _Dropped(Exception):
    """The object left the hand: the rest of the test can only confirm it."""


@dataclass(frozen=True)
class Schedule:
    """Phase lengths (s) and motion sizes of the test."""

    close: float = 0.4
    hold: float = 0.4
    lift_height: float = 0.10
    lift: float = 1.0
    shake_acceleration: float = 0.05
    shake_frequency: float = 2.0
    rock_degrees: float = 15.0
    rock: float = 1.0
    settle: float = 0.5
    up: tuple[float, float, float] = (0.0, 0.0, 1.0)
    """The world's up in the object frame (unit): gravity pulls the other way, the lift goes this way."""


@dataclass(frozen=True)
class Outcome:
    """What the simulation measured."""

    held: bool
    slip: float
    """How far the object's centre of mass moved in the palm's frame, from the closed grasp to the end (m)."""
    max_slip: float
    settle_seconds: float
    finger_forces: dict[str, float]
    reason: str
    lift: float
    """How far the object rose (m)."""
    final_object_pose: np.ndarray
    """The object's pose at the end (4×4, the original object frame, which is the world)."""
    final_wrist_pose: np.ndarray
    final_joints: dict[str, float] = field(default_factory=dict)
    phase_slip: dict[str, float] = field(default_factory=dict)
    sim_seconds: float = 0.0
    start_penetration: float = 0.0


def _min_jerk(s: np.ndarray | float) -> np.ndarray | float:
    s = np.clip(s, 0.0, 1.0)
    return 10 * s**3 - 15 * s**4 + 6 * s**5


def _pose(data: mujoco.MjData, body: int) -> np.ndarray:
    m = np.eye(4)
    m[:3, :3] = data.xmat[body].reshape(3, 3)
    m[:3, 3] = data.xpos[body]
    return m


def _object_in_palm(scene: GraspScene, data: mujoco.MjData) -> np.ndarray:
    palm = _pose(data, scene.palm_body)
    com = data.xipos[scene.object_body]
    return palm[:3, :3].T @ (com - palm[:3, 3])


def _finger_forces(scene: GraspScene, data: mujoco.MjData) -> dict[str, float]:
    """Sum of the normal contact forces each finger (and the palm) presses the object with (N)."""
    out: dict[str, float] = {}
    wrench = np.zeros(6)
    for i in range(data.ncon):
        c = data.contact[i]
        hand_geom = c.geom1 if c.geom1 in scene.finger_of_geom else c.geom2
        other = c.geom2 if hand_geom == c.geom1 else c.geom1
        if hand_geom not in scene.finger_of_geom or other in scene.finger_of_geom:
            continue
        mujoco.mj_contactForce(scene.model, data, i, wrench)
        name = scene.finger_of_geom[hand_geom]
        out[name] = out.get(name, 0.0) + float(abs(wrench[0]))
    return out


def _penetration(scene: GraspScene, data: mujoco.MjData) -> float:
    return max((-float(data.contact[i].dist) for i in range(data.ncon)), default=0.0)


def run(
    scene: GraspScene,
    q_start: np.ndarray,
    q_target: np.ndarray,
    wrist_pose: np.ndarray,
    joint_names: list[str],
    joint_vector,
    schedule: Schedule,
    tolerance: float,
) -> Outcome:
    """Simulate the test; ``joint_vector`` maps a DOF vector to every URDF joint's value."""
    model = scene.model
    data = mujoco.MjData(model)
    dt = model.opt.timestep
    full = joint_vector(q_start)
    for name, value in zip(joint_names, full):
        data.qpos[model.joint(name).qposadr[0]] = value
    data.ctrl[:] = q_start
    data.mocap_pos[scene.wrist_mocap] = wrist_pose[:3, 3]
    data.mocap_quat[scene.wrist_mocap] = np.roll(Rotation.from_matrix(wrist_pose[:3, :3]).as_quat(), 1)
    mujoco.mj_forward(model, data)
    penetration = _penetration(scene, data)
    start_com = data.xipos[scene.object_body].copy()
    up = np.asarray(schedule.up, dtype=float) / np.linalg.norm(schedule.up)
    gravity = -9.81 * up
    across = np.linalg.svd(up[None])[2][1:]  # two unit axes perpendicular to up: the rocking axes

    def set_wrist(offset: np.ndarray, rotation: np.ndarray) -> None:
        data.mocap_pos[scene.wrist_mocap] = (
            wrist_pose[:3, 3] + offset + rotation @ (wrist_pose[:3, 3] - pivot) - (wrist_pose[:3, 3] - pivot)
        )
        data.mocap_quat[scene.wrist_mocap] = np.roll(Rotation.from_matrix(rotation @ wrist_pose[:3, :3]).as_quat(), 1)

    pivot = start_com.copy()  # the rocking turns about the object's centre of mass as grasped
    identity = np.eye(3)
    phase_slip: dict[str, float] = {}
    max_slip = 0.0
    reference = None
    first_out = ""
    dropped = False
    settle_at: float | None = None
    t = 0.0

    def steps(seconds: float):
        nonlocal t
        for k in range(max(1, int(round(seconds / dt)))):
            yield k * dt / max(seconds, dt)
            mujoco.mj_step(model, data)
            t += dt
            if not np.isfinite(data.qpos).all():
                raise FloatingPointError("the simulation became unstable")

    def track(phase: str) -> None:
        nonlocal max_slip, first_out
        slip = float(np.linalg.norm(_object_in_palm(scene, data) - reference))
        max_slip = max(max_slip, slip)
        phase_slip[phase] = max(phase_slip.get(phase, 0.0), slip)
        if slip > tolerance and not first_out:
            first_out = phase
        if slip > max(10 * tolerance, DROPPED):
            raise _Dropped

    try:
        model.opt.gravity[:] = 0.0
        for s in steps(schedule.close):
            data.ctrl[:] = q_start + _min_jerk(s / 0.75) * (q_target - q_start)
        reference = _object_in_palm(scene, data)
        forces_closed = _finger_forces(scene, data)
        data.eq_active[scene.support] = 0  # the support goes: only the hand holds the object now
        model.opt.gravity[:] = gravity
        for _ in steps(schedule.hold):
            track("hold")
        lift = np.zeros(3)
        for s in steps(schedule.lift):
            lift = schedule.lift_height * _min_jerk(s) * up
            set_wrist(lift, identity)
            track("lift")
        omega = 2 * np.pi * schedule.shake_frequency
        amplitude = schedule.shake_acceleration / omega**2
        for axis in range(3):
            for s in steps(1.0 / schedule.shake_frequency):
                offset = lift.copy()
                offset[axis] += amplitude * np.sin(2 * np.pi * s)
                set_wrist(offset, identity)
                track("shake")
        for axis in across:
            for s in steps(schedule.rock):
                angle = np.radians(schedule.rock_degrees) * np.sin(2 * np.pi * s)
                set_wrist(lift, Rotation.from_rotvec(angle * axis).as_matrix())
                track("rock")
        set_wrist(lift, identity)
        previous = _object_in_palm(scene, data)
        for s in steps(schedule.settle):
            track("settle")
            now = _object_in_palm(scene, data)
            moving = np.linalg.norm(now - previous) / dt > 0.002
            previous = now
            if moving:
                settle_at = None
            elif settle_at is None:
                settle_at = s * schedule.settle
    except FloatingPointError as exc:
        return _failed(scene, data, str(exc), penetration, t)
    except _Dropped:
        dropped = True
    slip = float(np.linalg.norm(_object_in_palm(scene, data) - reference))
    risen = float((data.xipos[scene.object_body] - start_com) @ up)
    forces = _finger_forces(scene, data)
    reason = ""
    if not forces_closed:
        reason = "no finger touches the object after closing"
    elif dropped or not forces:
        reason = f"the object fell out of the hand during the {first_out or 'test'}"
    elif slip > tolerance or max_slip > 2 * tolerance:
        when = first_out or "test"
        reason = f"the object slipped {100 * max_slip:.1f} cm in the hand (past {100 * tolerance:.0f} cm in the {when})"
    elif risen < 0.5 * schedule.lift_height:
        reason = f"the object rose {100 * risen:.1f} cm of the {100 * schedule.lift_height:.0f} cm lift"
    joints = {n: float(data.qpos[model.joint(n).qposadr[0]]) for n in joint_names}
    return Outcome(
        held=not reason,
        slip=slip,
        max_slip=max_slip,
        settle_seconds=float(schedule.settle if settle_at is None else settle_at),
        finger_forces=forces,
        reason=reason,
        lift=risen,
        final_object_pose=_pose(data, scene.object_body),
        final_wrist_pose=_pose(data, scene.palm_body),
        final_joints=joints,
        phase_slip=phase_slip,
        sim_seconds=t,
        start_penetration=penetration,
    )


def _failed(scene: GraspScene, data: mujoco.MjData, reason: str, penetration: float, t: float) -> Outcome:
    return Outcome(
        held=False,
        slip=float("nan"),
        max_slip=float("nan"),
        settle_seconds=float("nan"),
        finger_forces={},
        reason=reason,
        lift=float("nan"),
        final_object_pose=np.eye(4),
        final_wrist_pose=np.eye(4),
        sim_seconds=t,
        start_penetration=penetration,
    )
