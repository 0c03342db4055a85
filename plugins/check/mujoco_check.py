"""Grasp checker ``mujoco``: does a hand grasp hold the object through a lift and shake in MuJoCo?

The hand starts at the planned wrist pose in its pre-grasp posture (the approach's finger pre-shape,
else the hand's open posture) and closes to the grasp posture and on past it (``squeeze``), each
finger in the joint motion that pushes its pad into the surface (the pad's Jacobian transposed),
with position drives capped at the hand's force limits. Gravity then comes on, the
wrist lifts, shakes along x, y and z, rocks about x and y, and holds still
(:mod:`.lift_shake`). The object is its convex pieces (CoACD, cached per mesh) at ``density``, with
the pipeline's friction coefficient.
"""

from __future__ import annotations

import time

import numpy as np
from pydantic import Field, field_validator

from gbc_framework import PluginParams, StagePlugin, hookimpl
from gbc_framework.hands.loading import resolve_hand
from gbc_framework.records import GraspCheck, GraspPlan, ObjectModel
from gbc_framework.stages import RunContext

from .pieces import convex_pieces, object_body, pieces_key

INSTALL = "pip install 'gbc-grasping[physics]' (MuJoCo, CoACD, fast-simplification)"


class MujocoParams(PluginParams):
    @field_validator("up")
    @classmethod
    def _direction(cls, v: tuple[float, float, float]) -> tuple[float, float, float]:
        if not np.linalg.norm(v) > 1e-9:
            raise ValueError("up must be a non-zero direction")
        return v

    density: float = Field(500.0, gt=0.0, le=25_000.0)
    """the object's density (kg/m³): its mass is this times its volume"""
    tolerance: float = Field(0.02, gt=0.0, le=1.0)
    """the grasp holds when the object's centre of mass ends within this distance of where it was in the
    closed hand, in the palm's frame, and never moved twice as far (m)"""
    fingertip_force: float | None = Field(None, gt=0.0, le=10_000.0)
    """override the hand's fingertip force (N); none: the hand's own figure, else its URDF's joint efforts"""
    squeeze: float = Field(0.1, ge=0.0, le=2.0)
    """each finger's drives aim this far past the grasp posture (rad; a tenth of it in m for sliding
    joints), in the joint motion that pushes its pad into the object, so the fingers press once they touch"""
    saturation: float = Field(0.2, gt=0.0, le=2.0)
    """position error (rad; a tenth of it in m for sliding joints) at which a drive reaches its force limit:
    twice the squeeze, a finger stopped at the surface presses with half its limit and gives like a spring"""
    lift_height: float = Field(0.10, ge=0.0, le=2.0)
    """how far the wrist lifts (m)"""
    lift_seconds: float = Field(1.0, gt=0.0, le=60.0)
    shake_acceleration: float = Field(0.05, ge=0.0, le=100.0)
    """peak acceleration of the shake along each axis (m/s²)"""
    shake_frequency: float = Field(2.0, gt=0.0, le=50.0)
    """Hz: one period per axis"""
    rock_degrees: float = Field(15.0, ge=0.0, le=90.0)
    """the wrist rocks this far each way about x and y through the object's centre of mass"""
    torsion: float = Field(0.0, ge=0.0, le=0.05)
    """torsional friction of the contacts (m): 0 is point contacts with friction, as the closure stage's
    model; a soft pad resists twisting up to this length times the normal force (MuJoCo's condim 4)"""
    up: tuple[float, float, float] = (0.0, 0.0, 1.0)
    """the world's up direction in the object's frame: gravity pulls the other way and the wrist lifts
    this way (a mesh modelled with y up: [0, 1, 0])"""
    timestep: float = Field(0.002, gt=0.0, le=0.01)
    """simulation step (s)"""
    coacd_threshold: float = Field(0.1, ge=0.01, le=1.0)
    """CoACD's concavity threshold: smaller makes more, tighter convex pieces"""
    max_pieces: int = Field(16, ge=-1, le=512)
    """most convex pieces of the object (-1: no limit)"""
    cache: bool = True
    """keep the convex pieces on disk (per mesh and settings) so the next check of the object skips CoACD"""


class MujocoChecker:
    """Lift-and-shake check in MuJoCo (see the module docstring)."""

    def __init__(self, params: MujocoParams):
        self.params = params
        self.manager = None
        self._bodies: dict[str, object] = {}

    def bind(self, manager) -> None:
        self.manager = manager

    def _object(self, obj: ObjectModel, seed: int):
        """The object's body, its pieces' origin ("coacd", "cache", or "memory": an earlier grasp of
        this object) and the seconds spent getting them now."""
        p = self.params
        key = pieces_key(obj.mesh, p.coacd_threshold, p.max_pieces, seed)
        if key in self._bodies:
            return self._bodies[key], "memory", 0.0
        started = time.perf_counter()
        pieces, cached = convex_pieces(obj.mesh, p.coacd_threshold, p.max_pieces, seed, p.cache, key)
        body = object_body(obj.mesh, pieces, p.density)
        self._bodies = {key: body}  # one object at a time
        return body, "cache" if cached else "coacd", time.perf_counter() - started

    def check(self, obj: ObjectModel, plan: GraspPlan, mu: float, ctx: RunContext) -> GraspCheck | None:
        from .lift_shake import Schedule, run  # MuJoCo is imported when a check runs, not at start-up
        from .scene import build_scene, drive_limits, pressing_direction, set_drives, sliding_dofs

        p = self.params
        grasp = plan.hand
        if self.manager is None:
            raise RuntimeError("mujoco checker used before bind(manager): build it through gbc_framework.Pipeline")
        hand = resolve_hand(grasp.hand, self.manager)
        started = time.perf_counter()
        body, origin, decompose_seconds = self._object(obj, ctx.seed)
        q_grasp = np.asarray(grasp.dofs, dtype=float)
        if q_grasp.shape != (hand.dofs,):
            return _failed(f"the grasp carries no DOF vector of the {hand.name} hand")
        preshape = plan.approach.hand_joints if plan.approach is not None and plan.approach.found else {}
        start_joints = dict(preshape or grasp.open_joints)
        q_start = np.array([start_joints.get(n, float(hand.open_q[i])) for i, n in enumerate(hand.dof_joints)])
        wrist = np.asarray(grasp.wrist_pose, dtype=float)
        scene = build_scene(hand, body, wrist, mu, p.timestep, p.torsion)
        limits = drive_limits(scene, hand, q_grasp, p.fingertip_force or hand.desc.fingertip_force)
        scale = np.where(sliding_dofs(scene, hand), 0.1, 1.0)  # metres for radians
        normals = {c.finger: np.asarray(c.normal, dtype=float) for c in grasp.contacts}
        press = pressing_direction(scene, hand, q_grasp, normals)
        q_target = np.clip(q_grasp + p.squeeze * scale * press, hand.lower, hand.upper)
        set_drives(scene, limits, p.saturation * scale, 0.02)
        schedule = Schedule(
            lift_height=p.lift_height,
            lift=p.lift_seconds,
            shake_acceleration=p.shake_acceleration,
            shake_frequency=p.shake_frequency,
            rock_degrees=p.rock_degrees,
            up=p.up,
        )
        outcome = run(
            scene, q_start, q_target, wrist, hand.joint_names, lambda q: hand.joint_vector(q)[0], schedule, p.tolerance
        )
        return GraspCheck(
            success=outcome.held,
            method="mujoco/lift-shake",
            slip=outcome.slip,
            settle_seconds=outcome.settle_seconds,
            finger_forces=outcome.finger_forces,
            reason=outcome.reason,
            lift=outcome.lift,
            final_object_pose=outcome.final_object_pose,
            final_wrist_pose=outcome.final_wrist_pose,
            final_joints=outcome.final_joints,
            stats={
                "max_slip": outcome.max_slip,
                "phase_slip": outcome.phase_slip,
                "mass_kg": body.mass,
                "pieces": len(body.pieces),
                "pieces_from": origin,
                "decompose_seconds": decompose_seconds,
                "simulated_seconds": outcome.sim_seconds,
                "start_penetration_m": outcome.start_penetration,
                "joint_limits": {n: float(v) for n, v in zip(hand.dof_joints, limits)},
                "seconds": time.perf_counter() - started,
            },
        )


def _failed(reason: str) -> GraspCheck:
    return GraspCheck(
        success=False,
        method="mujoco/lift-shake",
        slip=float("nan"),
        settle_seconds=float("nan"),
        finger_forces={},
        reason=reason,
    )


@hookimpl
def gbc_grasp_checkers():
    yield StagePlugin(
        "mujoco",
        MujocoChecker,
        MujocoParams,
        "MuJoCo lift-and-shake of each hand grasp (CoACD convex pieces of the object)",
        needs=("hand",),
        requires=("mujoco", "coacd", "fast_simplification"),
        install=INSTALL,
    )
