"""Approach planner ``ompl``: the wrist's motion in SE(3) from a pre-grasp pose, backed off along the
hand's approach direction with the fingers opened, to the grasp pose, collision-checked with coal
against the object (and an optional support plane). Only an exact solution counts; the path is
simplified, interpolated and every waypoint is checked again before it is returned. When OMPL's
motion validator accepts the straight motion from the pre-grasp pose (the common case), that is the
path and no planner runs (``try_direct: false`` always plans).

The fingers keep one pre-shape during the motion: the grasp posture opened toward the hand's open
posture as far as it stays collision-free at the grasp pose; closing from it is the last step.
"""

from __future__ import annotations

import time

import numpy as np
from pydantic import Field, field_validator
from scipy.spatial.transform import Rotation

from gbc_framework import PluginParams, StagePlugin, hookimpl
from gbc_framework.hands.collision import HandCollider
from gbc_framework.hands.loading import resolve_hand
from gbc_framework.records import ApproachPath, HandGrasp, ObjectModel
from gbc_framework.stages import RunContext

_SEEDED = False

PLANNERS = ("RRTConnect", "RRT", "RRTstar", "PRM", "KPIECE1", "BKPIECE1", "LBKPIECE1", "BITstar", "InformedRRTstar")


class OmplParams(PluginParams):
    planner: str = Field("RRTConnect", description=f"OMPL geometric planner: one of {', '.join(PLANNERS)}")
    backoff: float = Field(0.12, gt=0.0, le=2.0)
    """pre-grasp distance behind the grasp pose along the approach direction (m)"""
    max_seconds: float = Field(3.0, gt=0.0)
    """planning time limit (s)"""
    resolution: float = Field(0.004, gt=0.0)
    """collision-checking step along motions (m); keep it below the thinnest link"""
    margin: float = Field(0.15, gt=0.0)
    """the workspace box extends this far beyond the object and both poses (m)"""
    try_direct: bool = True
    """first ask OMPL's motion validator for the straight approach; plan only if it is blocked"""
    waypoints: int = Field(25, ge=2, le=10_000)
    """states of the interpolated path"""
    support_height: float | None = None
    """a support plane z = height under the object (object frame), or none"""

    @field_validator("planner")
    @classmethod
    def _known(cls, v: str) -> str:
        if v not in PLANNERS:
            raise ValueError(f"unknown planner {v!r}; choose one of {', '.join(PLANNERS)}")
        return v


def _pose(state) -> np.ndarray:
    r = state.rotation()
    m = np.eye(4)
    m[:3, :3] = Rotation.from_quat([r.x, r.y, r.z, r.w]).as_matrix()
    m[:3, 3] = [state.getX(), state.getY(), state.getZ()]
    return m


def _set(state, pose: np.ndarray) -> None:
    state.setXYZ(*map(float, pose[:3, 3]))
    x, y, z, w = Rotation.from_matrix(pose[:3, :3]).as_quat()
    r = state.rotation()
    r.x, r.y, r.z, r.w = float(x), float(y), float(z), float(w)


class OmplApproach:
    """SE(3) wrist planning with OMPL (see the module docstring)."""

    def __init__(self, params: OmplParams):
        self.params = params
        self.manager = None

    def bind(self, manager) -> None:
        self.manager = manager

    def _fail(self, reason: str, **stats) -> ApproachPath:
        return ApproachPath(
            found=False, waypoints=np.zeros((0, 4, 4)), planner=self.params.planner, reason=reason, stats=stats
        )

    def plan(self, obj: ObjectModel, grasp: HandGrasp | None, ctx: RunContext) -> ApproachPath:
        p = self.params
        if grasp is None or not grasp.success:
            return self._fail("no hand grasp to approach")
        if self.manager is None:
            raise RuntimeError("ompl planner used before bind(manager): build it through gbc_framework.Pipeline")
        start_time = time.perf_counter()
        hand = resolve_hand(grasp.hand, self.manager)
        collider = HandCollider(hand, obj.mesh, p.support_height)
        if not collider.object.watertight:
            ctx.warn("the object is not watertight: the path is checked against its surface only")
        goal = np.asarray(grasp.wrist_pose)
        q_grasp = np.asarray(grasp.dofs, dtype=float)
        if q_grasp.shape != (hand.dofs,):
            return self._fail(f"the grasp carries no DOF vector of the {hand.name} hand")
        direction = goal[:3, :3] @ hand.desc.approach_direction
        grasp_pose, standoff = goal, 0.0
        q_pre = self._preshape(hand, collider, q_grasp, goal)
        if q_pre is None:  # no free pre-shape at the grasp pose: stop short of it, then a straight final move
            for standoff in (0.005, 0.01, 0.02, 0.04):
                near = goal.copy()
                near[:3, 3] = goal[:3, 3] - standoff * direction
                q_pre = self._preshape(hand, collider, q_grasp, near, allow_grasp_posture=True)
                if q_pre is not None:
                    goal = near
                    break
        if q_pre is None:
            return self._fail(
                "the fingers cannot open at the grasp pose without touching the object, "
                "even 4 cm short of it along the approach direction"
            )
        start = None
        for scale in (1.0, 1.5, 2.5, 4.0):
            cand = goal.copy()
            cand[:3, 3] = goal[:3, 3] - scale * p.backoff * direction
            if collider.valid(q_pre, cand):
                start = cand
                break
        if start is None:
            return self._fail(f"every pre-grasp pose up to {4 * p.backoff:.2f} m behind the grasp collides")
        posture = collider.posture(q_pre)
        path, stats = self._solve(collider, posture, start, goal, obj, ctx)
        stats["seconds"] = time.perf_counter() - start_time
        if path is None:
            return self._fail(stats.pop("reason"), **stats)
        bad = [i for i, m in enumerate(path) if not collider.valid(q_pre, m, posture)]  # with the inside test
        if bad:
            return self._fail(f"{len(bad)} interpolated waypoints collide (first: {bad[0]})", **stats)
        if standoff > 0.0:  # the final straight move into contact, every state but the contact itself checked
            steps = max(2, int(np.ceil(standoff / p.resolution)))
            final = np.repeat(grasp_pose[None], steps, axis=0)
            final[:, :3, 3] = (
                goal[:3, 3][None] + np.linspace(0.0, 1.0, steps + 1)[1:, None] * (grasp_pose[:3, 3] - goal[:3, 3])[None]
            )
            if not all(collider.valid(q_pre, m, posture) for m in final[:-1]):
                return self._fail(f"the last {standoff * 100:.1f} cm straight into the grasp collide", **stats)
            path = np.concatenate([path, final[-1:]])
            stats["final_straight_move_m"] = standoff
        length = float(np.linalg.norm(np.diff(path[:, :3, 3], axis=0), axis=1).sum())
        return ApproachPath(
            found=True,
            waypoints=path,
            planner=p.planner,
            length=length,
            hand_joints=hand.joint_values(q_pre),
            stats=stats,
        )

    @staticmethod
    def _preshape(
        hand, collider: HandCollider, q_grasp: np.ndarray, goal: np.ndarray, allow_grasp_posture: bool = False
    ) -> np.ndarray | None:
        """The grasp posture with each finger opened toward the open posture as far as it stays clear
        of the object (fingers open by different amounts); None if the whole hand is still not free."""
        fractions = (1.0, 0.75, 0.5, 0.3, 0.15, 0.05) + ((0.0,) if allow_grasp_posture else ())
        q = q_grasp.copy()
        for f in hand.fingers:
            dofs = hand.finger_dofs(f.name)
            for t in fractions:
                trial = q.copy()
                trial[dofs] = q_grasp[dofs] + t * (hand.open_q[dofs] - q_grasp[dofs])
                if collider.finger_free(trial, goal, f.name):
                    q = trial
                    break
        if collider.valid(q, goal):
            return q
        for t in fractions:  # shared DOFs may have undone a finger's opening: open all together
            trial = q_grasp + t * (hand.open_q - q_grasp)
            if collider.valid(trial, goal):
                return trial
        return None

    def _solve(
        self,
        collider: HandCollider,
        posture: np.ndarray,
        start: np.ndarray,
        goal: np.ndarray,
        obj: ObjectModel,
        ctx: RunContext,
    ):
        from ompl import base as ob
        from ompl import geometric as og
        from ompl import util as ou

        p = self.params
        ou.setLogLevel(ou.LogLevel.LOG_WARN)
        global _SEEDED
        if not _SEEDED:  # OMPL takes one seed per process, before its first random draw
            ou.RNG.setSeed(int(ctx.seed) + 1)
            _SEEDED = True
        lo = np.minimum(obj.mesh.bounds[0], np.minimum(start[:3, 3], goal[:3, 3])) - p.margin
        hi = np.maximum(obj.mesh.bounds[1], np.maximum(start[:3, 3], goal[:3, 3])) + p.margin
        space = ob.SE3StateSpace()
        bounds = ob.RealVectorBounds(3)
        for i in range(3):
            bounds.setLow(i, float(lo[i]))
            bounds.setHigh(i, float(hi[i]))
        space.setBounds(bounds)
        setup = og.SimpleSetup(space)
        checks = [0]

        def valid(state) -> bool:
            checks[0] += 1
            return collider.valid(None, _pose(state), posture, containment=False)

        setup.setStateValidityChecker(valid)
        s, g = space.allocState(), space.allocState()
        _set(s, start)
        _set(g, goal)
        setup.setStartAndGoalStates(s, g)
        si = setup.getSpaceInformation()
        si.setStateValidityCheckingResolution(min(1.0, p.resolution / max(space.getMaximumExtent(), 1e-9)))
        setup.setPlanner(getattr(og, p.planner)(si))
        setup.setup()
        stats = {}
        if p.try_direct and si.checkMotion(s, g):  # OMPL's motion validator accepts the straight approach
            path = og.PathGeometric(si, s, g)
            stats.update(states_checked=checks[0], direct=True, planned_states=2)
        else:
            setup.solve(p.max_seconds)
            stats.update(states_checked=checks[0], direct=False)
            if not setup.haveExactSolutionPath():  # an approximate solution is not success
                stats["reason"] = f"{p.planner} found no exact collision-free path in {p.max_seconds:g} s"
                return None, stats
            path = setup.getSolutionPath()
            stats["planned_states"] = path.getStateCount()
            if path.getStateCount() > 2:  # a direct connection needs no shortcutting
                setup.simplifySolution(min(0.1, p.max_seconds))
                path = setup.getSolutionPath()
        path.interpolate(p.waypoints)
        poses = np.array([_pose(path.getState(i)) for i in range(path.getStateCount())])
        stats["states_checked"] = checks[0]
        return poses, stats


@hookimpl
def gbc_approach_planners():
    yield StagePlugin(
        "ompl",
        OmplApproach,
        OmplParams,
        "OMPL SE(3) approach of the wrist (RRTConnect by default), coal collision checks",
        needs=("hand",),
    )
