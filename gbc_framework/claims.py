"""What the pipeline re-checks of a closure plugin's grasps, so no plugin can report a wrong one:
each contact lies on the object's surface with an outward normal, and the force-closure verdict and
ε come from the exact test, recomputed here whatever the plugin said. A hand plugin's alternative
grasps are checked for their type and success before they are ranked, and a grasp check's verdict
must agree with what it measured."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .contacts import evaluate_contacts
from .nearest import nearest_within
from .records import ClosureResult, ContactGrasp, GraspCheck, HandGrasp, ObjectModel
from .stages import RunContext

SURFACE_TOLERANCE = 0.005
"""Largest distance of a contact from the surface, as a fraction of the object's diagonal."""
NORMAL_AGREEMENT = 0.5
"""Smallest cosine between a contact normal and the outward normal of the surface under it (60°)."""


def check_contacts(obj: ObjectModel, grasp: ContactGrasp, index: int) -> None:
    """Raise ValueError when a contact is off the surface, or (closed, consistently wound surfaces)
    when its normal does not point out of the object."""
    points, normals = np.asarray(grasp.points, dtype=float), np.asarray(grasp.normals, dtype=float)
    if not (np.isfinite(points).all() and np.isfinite(normals).all()):
        raise ValueError(f"grasp {index}: contacts with NaN or infinite coordinates")
    lengths = np.linalg.norm(normals, axis=1)
    if (lengths < 1e-9).any():
        raise ValueError(f"grasp {index}: a contact normal of zero length")
    tolerance = SURFACE_TOLERANCE * obj.diagonal
    _, distance, faces = nearest_within(obj.mesh, points, tolerance)
    if not np.isfinite(distance).all():  # off the surface: how far, for the message
        _, distance, faces = obj.mesh.nearest.on_surface(points)
    far = int(np.argmax(distance))
    if distance[far] > tolerance:
        raise ValueError(
            f"grasp {index}: contact {far} is {distance[far]:.4g} m from the object's surface "
            f"(tolerance {tolerance:.3g} m): not on the object"
        )
    if obj.watertight:
        cosine = np.einsum("ij,ij->i", normals / lengths[:, None], obj.mesh.face_normals[faces])
        worst = int(np.argmin(cosine))
        if cosine[worst] < NORMAL_AGREEMENT:
            raise ValueError(
                f"grasp {index}: contact {worst}'s normal is "
                f"{np.degrees(np.arccos(np.clip(cosine[worst], -1, 1))):.0f}° "
                "from the surface's outward normal (normals must point out of the object)"
            )


def verified_closure(obj: ObjectModel, result: object, ctx: RunContext) -> ClosureResult:
    """The plugin's result with every grasp's contacts checked and its verdict and ε recomputed
    exactly; a corrected claim is a warning. Grasps are ranked by the recomputed ε."""
    if not isinstance(result, ClosureResult):
        raise TypeError(f"closure stage returned {type(result).__name__}, expected ClosureResult")
    checked: list[ContactGrasp] = []
    for i, g in enumerate(result.grasps):
        check_contacts(obj, g, i)
        exact = evaluate_contacts(
            obj, np.asarray(g.points), np.asarray(g.normals), g.mu, max(g.cone_edge_count, 3), g.method, g.quality
        )
        if exact.force_closure != g.force_closure:
            ctx.warn(
                f"plugin claimed {'' if g.force_closure else 'no '}force closure for grasp {i}, which the exact test "
                f"{'fails' if g.force_closure else 'passes'}; verdict corrected"
            )
        elif not np.isclose(exact.epsilon, g.epsilon, rtol=1e-6, atol=1e-9):
            ctx.warn(f"plugin claimed ε {g.epsilon:.4g} for grasp {i}, the exact ε is {exact.epsilon:.4g}; corrected")
        checked.append(exact)
    checked.sort(key=lambda g: (not g.force_closure, -g.epsilon))
    return replace(result, grasps=tuple(checked))


def checked_hand_grasp(hand: HandGrasp | None) -> HandGrasp | None:
    """A hand plugin's grasp, once its alternatives are known to be successful :class:`HandGrasp`
    records of a successful search."""
    if hand is None:
        return None
    if hand.alternatives and not hand.success:
        raise ValueError("a failed hand grasp came with alternatives")
    for i, alt in enumerate(hand.alternatives):
        if not isinstance(alt, HandGrasp) or not alt.success:
            raise TypeError(f"alternative {i} of the hand grasp is not a successful HandGrasp")
    return hand


def ranked_hand_grasps(hand: HandGrasp | None) -> tuple[HandGrasp, ...]:
    """A checked hand grasp and its alternatives as one ranked tuple, each without alternatives."""
    if hand is None:
        return ()
    return tuple(replace(g, alternatives=()) for g in (hand, *hand.alternatives))


def checked_grasp_check(check: GraspCheck | None) -> GraspCheck | None:
    """A check plugin's verdict, once it agrees with its own figures: a grasp that holds has a finite,
    non-negative slip and no reason; one that fails says why; forces are finite and non-negative."""
    if check is None:
        return None
    forces = np.array([float(v) for v in check.finger_forces.values()], dtype=float)
    if not (np.isfinite(forces).all() and (forces >= 0).all()):
        raise ValueError("the check reported finger forces that are negative, NaN or infinite")
    if check.success:
        if check.reason:
            raise ValueError(f"the check says the grasp holds, but gives a reason it failed: {check.reason!r}")
        if not (np.isfinite(check.slip) and check.slip >= 0):
            raise ValueError(f"the check says the grasp holds, but its slip is {check.slip!r}")
        for name in ("final_object_pose", "final_wrist_pose"):
            pose = np.asarray(getattr(check, name))
            if not (np.isfinite(pose).all() and np.allclose(pose[:3, :3] @ pose[:3, :3].T, np.eye(3), atol=1e-6)):
                raise ValueError(f"the check's {name} is not a rigid transform")
    elif not check.reason:
        raise ValueError("the check says the grasp does not hold, but not why")
    return check
