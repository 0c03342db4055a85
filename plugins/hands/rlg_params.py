"""Parameters of the ``rlg`` hand placer, and their check against the registry (the hand exists)."""

from __future__ import annotations

from pathlib import Path

from pydantic import Field

from gbc_framework import PluginParams
from gbc_framework.hands.loading import is_description_path


class RlgParams(PluginParams):
    hand: str = "dlr"
    """a registered hand (see `gbc plugins`) or the path of a hand description YAML"""
    fingers: int = Field(0, ge=0, le=10)
    """fingers in contact (0: every finger of the hand)"""
    grasps: int = Field(5, ge=1, le=50)
    """hand grasps returned, ranked by ε: after the first, the search goes on through the pose budget until
    this many distinct ones are found (wrists at least distinct_distance or distinct_angle apart)"""
    distinct_distance: float = Field(0.01, ge=0.0, le=1.0)
    """two hand grasps are distinct when their wrists are at least this far apart (m)..."""
    distinct_angle: float = Field(15.0, ge=0.0, le=180.0)
    """...or turned at least this many degrees from each other"""
    mu: float = Field(0.5, gt=0.0, le=5.0)
    """Coulomb friction coefficient"""
    cone_edges: int = Field(8, ge=3, le=64)
    """edges of each linearized friction cone"""
    samples: int = Field(3000, ge=100, le=200_000)
    """surface points sampled on the part"""
    directions: int = Field(24, ge=1, le=500)
    """approach directions tried around the part"""
    rolls: int = Field(8, ge=1, le=72)
    """rolls of the hand about each approach direction"""
    standoffs: tuple[float, ...] = (0.0, 0.02)
    """each palm pose moved in until the palm nearly touches is also tried backed off by these distances (m)"""
    anchored: int = Field(384, ge=0, le=100_000)
    """more palm poses anchored on the part by the Prop-1 finger: its pad on a part point, facing the surface, at a
    sampled posture facing the other fingers, rolled about the normal (0: off)"""
    per_finger: int = Field(64, ge=1, le=100_000)
    """reachable contact candidates kept per finger and palm pose"""
    sets: int = Field(96, ge=1, le=10_000)
    """random contact sets of fingers 1..n-1 per palm pose"""
    closures: int = Field(12, ge=1, le=1000)
    """certified grasps per palm pose passed to IK"""
    last_candidates: int = Field(256, ge=1, le=100_000)
    """part points tried for the n-th finger per palm pose"""
    crowd_weight: float = Field(1.0, ge=0.0)
    """palm poses are ranked by part points in the finger spheres minus this × other-part points"""
    rerank: int = Field(96, ge=0, le=10_000)
    """best palm poses (by the spheres) re-ranked by the sampled reach"""
    max_poses: int = Field(80, ge=1)
    """budget: palm poses tried with every finger (each fallback: fallback_share of it); deterministic"""
    fallback_share: float = Field(0.5, gt=0.0, le=10.0)
    """each fallback with one finger fewer gets this share of max_poses"""
    max_seconds: float = Field(30.0, gt=0.0)
    """guard: wall time (s) after which the search stops whatever the pose budget"""
    ik_iterations: int = Field(60, ge=1, le=1000)
    """IK iterations per batch"""
    reach_tolerance: float = Field(0.003, gt=0.0)
    """a contact's pad centre must lie this close to a sampled reachable one (m)"""
    low_dof_tolerance: float = Field(0.03, gt=0.0)
    """the same for fingers with fewer than 3 DOFs (the wrist correction closes the gap)"""
    ik_tolerance: float = Field(1e-3, gt=0.0)
    """pad centre to target distance accepted (m)"""
    contact_allowance: float = Field(0.025, gt=0.0)
    """a pad's link may touch the object this close to its contact (m)"""
    contact_depth: float = Field(0.003, ge=0.0)
    """... and this deep at most (m)"""
    palm_margin: float = Field(0.005, ge=0.0)
    """palm stops this far from the object while moving in (m)"""
    support_height: float | None = None
    """a support plane z = height under the object (object frame), or none"""
    fewer_fingers: bool = True
    """if no placement uses every finger, try again with one finger fewer, down to 3 (free fingers kept open and
    clear)"""
    torsion: float = Field(0.0, ge=0.0, le=0.1)
    """soft-finger torsional friction (m: torsional moment per unit normal force); 0 = point contacts"""
    adaptive_roles: bool = False
    """per palm pose, the finger reaching the most part points is placed by Prop. 1 (default: the thumb, as in the
    paper)"""
    exact_fallback: bool = True
    """test the n-th finger with the exact LP when Prop. 1 certifies no candidate"""


def check_hand(params: RlgParams, manager) -> list[str]:
    """The hand must be registered, or a hand description file that exists (checked when the
    pipeline is validated, before any object is read)."""
    if is_description_path(params.hand):
        return [] if Path(params.hand).is_file() else [f"hand: hand description file {params.hand!r} not found"]
    hands = manager.hands()
    if params.hand in hands:
        count = hands[params.hand].spec.fingers
        return (
            [f"fingers: hand {params.hand!r} has {count} fingers, {params.fingers} asked"]
            if count and params.fingers > count
            else []
        )
    return [
        f"hand: unknown hand {params.hand!r}; choose one of: {', '.join(hands) or '(none installed)'}, or give a "
        "hand description YAML"
    ]
