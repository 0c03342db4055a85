"""Frozen records of the hand stages: where each finger touches, the placed hand, the approach to it,
whether it holds in simulation, and a ranked hand grasp with its approach and check."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from .arrays import frozen_array


@dataclass(frozen=True, eq=False)
class FingerContact:
    """Where one finger of a hand touches the object."""

    finger: str
    link: str
    point: np.ndarray
    normal: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "point", frozen_array(self.point, shape_tail=(3,), name="point"))
        object.__setattr__(self, "normal", frozen_array(self.normal, shape_tail=(3,), name="normal"))


@dataclass(frozen=True, eq=False)
class HandGrasp:
    """A hand placed on the object: wrist pose (4×4, object frame), every joint value by name (rad or m)."""

    hand: str
    success: bool
    wrist_pose: np.ndarray
    joints: Mapping[str, float]
    contacts: tuple[FingerContact, ...] = ()
    force_closure: bool = False
    epsilon: float = 0.0
    clearance: float = float("nan")
    reason: str = ""
    method: str = ""
    dofs: tuple[float, ...] = ()  # the hand's DOF vector (couplings expand it into ``joints``)
    pad_angles: Mapping[str, float] = field(default_factory=dict)  # degrees between pad normal and −surface normal
    stats: Mapping[str, Any] = field(default_factory=dict)
    base_link: str = ""
    """The hand's link that ``wrist_pose`` places (its palm link)."""
    open_joints: Mapping[str, float] = field(default_factory=dict)
    """The pre-grasp posture: every joint's value (rad or m) with the hand open."""
    approach_direction: tuple[float, ...] = ()
    """The way the hand moves toward the object, a unit vector in the ``base_link`` frame."""
    alternatives: tuple[HandGrasp, ...] = ()
    """Further successful hand grasps of the same search, best first: the pipeline ranks them after this one."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "wrist_pose", frozen_array(self.wrist_pose, shape_tail=(4, 4), name="wrist_pose"))


@dataclass(frozen=True, eq=False)
class ApproachPath:
    """Wrist poses (k, 4, 4) from a pre-grasp pose to the grasp pose, collision-free when ``found``."""

    found: bool
    waypoints: np.ndarray
    planner: str
    reason: str = ""
    length: float = 0.0
    hand_joints: Mapping[str, float] = field(default_factory=dict)  # finger posture during the approach (URDF names)
    stats: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "waypoints", frozen_array(self.waypoints, shape_tail=(4, 4), name="waypoints"))


@dataclass(frozen=True, eq=False)
class GraspCheck:
    """Whether a hand grasp holds the object through a simulated lift and shake, and what was measured.

    ``slip`` is how far the object's centre of mass moved in the palm's frame from the closed grasp to
    the end (m); ``finger_forces`` the normal force each finger (and ``palm``) pressed with at the end (N).
    The final poses are in the object's original frame."""

    success: bool
    method: str
    slip: float
    settle_seconds: float
    finger_forces: Mapping[str, float]
    reason: str = ""
    lift: float = float("nan")
    """How far the object rose with the hand (m)."""
    final_object_pose: np.ndarray = field(default_factory=lambda: np.eye(4))
    final_wrist_pose: np.ndarray = field(default_factory=lambda: np.eye(4))
    final_joints: Mapping[str, float] = field(default_factory=dict)
    stats: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in ("final_object_pose", "final_wrist_pose"):
            object.__setattr__(self, name, frozen_array(getattr(self, name), shape_tail=(4, 4), name=name))


@dataclass(frozen=True, eq=False)
class GraspPlan:
    """One ranked hand grasp with the approach planned to it and its check (``None`` without those stages)."""

    hand: HandGrasp
    approach: ApproachPath | None
    check: GraspCheck | None = None

    @property
    def ready(self) -> bool:
        """The hand grasp succeeded and, when an approach was planned and a check run, both succeeded."""
        return (
            self.hand.success
            and (self.approach is None or self.approach.found)
            and (self.check is None or self.check.success)
        )
