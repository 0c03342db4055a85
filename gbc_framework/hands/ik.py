"""Batched fingertip inverse kinematics: damped least squares on each finger's DOFs, with the
finger's geometric Jacobian from the joint axes of one forward-kinematics pass and couplings folded
in (J_dof = J_joints · ratios), joint limits enforced by projection after every step.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .dh import HandSpec, describe
from .urdf_model import UrdfHand


@dataclass(frozen=True)
class IKResult:
    q: np.ndarray  # (B, n_dof_of_finger) DOF values
    error: np.ndarray  # (B,) remaining fingertip distance (m)
    reached: np.ndarray  # (B,) error below tolerance


class FingerIK:
    """IK of one finger of a hand: the finger's DOFs in, a point of its tip link (palm frame) out.

    ``point`` is ``"pad"`` (the centre of the pad sphere, what the placer puts at a contact) or
    ``"tip"`` (the tip link's origin, the published fingertip)."""

    def __init__(self, hand, finger: str, point: str = "tip"):
        if isinstance(hand, HandSpec):
            hand = UrdfHand(describe(hand))
        self.hand = hand
        self.finger = next(f for f in hand.fingers if f.name == finger)
        self.dofs = hand.finger_dofs(finger)
        self.lower, self.upper = hand.lower[self.dofs], hand.upper[self.dofs]
        self._local = self.finger.pad_center if point == "pad" else np.zeros(3)
        self._jacobian = FingerJacobian(hand, self.finger)

    def tip(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Fingertip points (B, 3) and their Jacobians w.r.t. the finger's DOFs (B, 3, n)."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        full = np.tile(self.hand.open_q, (len(q), 1))
        full[:, self.dofs] = q
        point, _, jac = self._jacobian(full, self._local)
        return point, jac[:, :3, self.dofs]

    def solve(
        self,
        targets: np.ndarray,
        q0: np.ndarray | None = None,
        iterations: int = 150,
        damping: float = 1e-4,
        tolerance: float = 1e-4,
        restarts: int = 4,
        rng: np.random.Generator | None = None,
    ) -> IKResult:
        """Reach ``targets`` (B, 3) in the palm frame from ``q0`` (B, n; default mid-range); targets
        not reached are tried again from random configurations within the limits (``restarts``)."""
        result = self._solve(targets, q0, iterations, damping, tolerance)
        rng = rng or np.random.default_rng(0)
        lo = np.where(np.isfinite(self.lower), self.lower, -np.pi)
        hi = np.where(np.isfinite(self.upper), self.upper, np.pi)
        for _ in range(restarts):
            miss = np.flatnonzero(~result.reached)
            if len(miss) == 0:
                break
            again = self._solve(
                np.atleast_2d(targets)[miss],
                rng.uniform(lo, hi, (len(miss), len(self.dofs))),
                iterations,
                damping,
                tolerance,
            )
            better = again.error < result.error[miss]
            q, error = result.q.copy(), result.error.copy()
            q[miss[better]], error[miss[better]] = again.q[better], again.error[better]
            result = IKResult(q, error, error < tolerance)
        return result

    def _solve(
        self, targets: np.ndarray, q0: np.ndarray | None, iterations: int, damping: float, tolerance: float
    ) -> IKResult:
        targets = np.atleast_2d(np.asarray(targets, dtype=float))
        b, n = len(targets), len(self.dofs)
        mid = np.where(np.isfinite(self.lower + self.upper), 0.5 * (self.lower + self.upper), 0.0)
        q = np.tile(mid, (b, 1)) if q0 is None else np.array(q0, dtype=float).reshape(b, n)
        eye = np.eye(n)
        for _ in range(iterations):
            tip, jac = self.tip(q)
            err = targets - tip
            jt = jac.transpose(0, 2, 1)
            step = np.linalg.solve(jt @ jac + damping * eye, (jt @ err[:, :, None]))[..., 0]
            q = np.clip(q + step, self.lower, self.upper)
        tip, _ = self.tip(q)
        error = np.linalg.norm(targets - tip, axis=1)
        return IKResult(q, error, error < tolerance)


@dataclass(frozen=True)
class HandIKResult:
    wrist: np.ndarray  # (B, 4, 4) adjusted wrist poses
    q: np.ndarray  # (B, dofs) every DOF of the hand
    error: np.ndarray  # (B, n) pad-centre distance to its target (m)
    angle: np.ndarray  # (B, n) angle between each pad normal and its desired direction (rad)


STALL = 0.01
"""A candidate whose pad error shrinks by less than this fraction per iteration (and is still over 10×
the tolerance) has stalled: a local minimum or a joint limit; more iterations would not reach it."""


def _skew(v: np.ndarray) -> np.ndarray:
    out = np.zeros(v.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2], out[..., 1, 2] = -v[..., 2], v[..., 1], -v[..., 0]
    out[..., 1, 0], out[..., 2, 0], out[..., 2, 1] = v[..., 2], -v[..., 1], v[..., 0]
    return out


def _exp_so3(w: np.ndarray) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    return Rotation.from_rotvec(w.reshape(-1, 3)).as_matrix().reshape(w.shape[:-1] + (3, 3))


class FingerJacobian:
    """A point fixed in a finger's tip link: its position, the tip link's rotation and the geometric
    Jacobian (B, 6, dofs) w.r.t. every DOF of the hand, in the palm frame, from one forward pass."""

    def __init__(self, hand: UrdfHand, finger):
        self.hand, self.finger = hand, finger
        joints = [hand.joint_info[link] for link in reversed(hand.finger_links[finger.name]) if link in hand.joint_info]
        self.links = [j[0] for j in joints]
        self.axes = np.array([j[2] for j in joints]).reshape(-1, 3)
        self.revolute = np.array([j[3] for j in joints], dtype=bool)
        self.ratio = hand.ratio[[j[1] for j in joints]].reshape(len(joints), hand.dofs)

    def frames_needed(self) -> list[str]:
        return self.links + [self.finger.tip_link]

    def __call__(
        self, q: np.ndarray, local: np.ndarray, frames: dict[str, np.ndarray] | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(point (B, 3), tip rotation (B, 3, 3), Jacobian (B, 6, dofs)) for DOF vectors (B, dofs)."""
        m = frames if frames is not None else self.hand.frames(q, self.frames_needed())
        tip = m[self.finger.tip_link]
        point = tip[:, :3, :3] @ local + tip[:, :3, 3]
        if not self.links:
            return point, tip[:, :3, :3], np.zeros((len(point), 6, self.hand.dofs))
        joint_frames = np.stack([m[link] for link in self.links])  # (J, B, 4, 4)
        z = np.einsum("jbik,jk->jbi", joint_frames[:, :, :3, :3], self.axes)  # joint axes (J, B, 3)
        lin = np.where(self.revolute[:, None, None], np.cross(z, point[None] - joint_frames[:, :, :3, 3]), z)
        ang = np.where(self.revolute[:, None, None], z, 0.0)
        cols = np.concatenate([lin, ang], axis=2)  # (J, B, 6)
        return point, tip[:, :3, :3], np.einsum("jbc,jd->bcd", cols, self.ratio)


class HandIK:
    """Closes the loop of several fingers on their contacts at once (the RLG step): damped least
    squares over every DOF of the hand plus a small wrist correction (translation and rotation),
    batched over candidate grasps. Each finger's pad centre goes to its target; its pad normal is
    pulled (weight ``normal_weight`` metres per radian) toward the desired direction (the opposite of
    the surface normal). Couplings and DOFs shared between fingers are handled by construction."""

    def __init__(self, hand, fingers: list[str]):
        self.hand = hand
        self.fingers = [next(f for f in hand.fingers if f.name == name) for name in fingers]
        self._jacobians = [FingerJacobian(hand, f) for f in self.fingers]
        self._links = sorted({n for j in self._jacobians for n in j.frames_needed()})

    def _fingers(self, q: np.ndarray):
        """Per finger: pad centres (B, 3), pad normals (B, 3), Jacobians (B, 6, dofs) in the palm frame,
        from one forward-kinematics pass of the whole hand (geometric Jacobian of each joint axis)."""
        frames = self.hand.frames(q, self._links)
        out = []
        for f, jacobian in zip(self.fingers, self._jacobians):
            pc, rot, jac = jacobian(q, f.pad_center, frames)
            out.append((pc, rot @ f.pad_normal, jac))
        return out

    def solve(
        self,
        wrist: np.ndarray,
        q0: np.ndarray,
        targets: np.ndarray,
        directions: np.ndarray,
        iterations: int = 40,
        damping: float = 1e-4,
        wrist_damping: float = 1e-4,
        normal_weight: float = 0.02,
        tolerance: float = 1e-4,
    ) -> HandIKResult:
        b, n = targets.shape[:2]
        d = self.hand.dofs
        q = np.array(q0, dtype=float).reshape(b, d)
        rot = np.array(wrist[:, :3, :3])
        trans = np.array(wrist[:, :3, 3])
        reg = np.concatenate([np.full(d, damping), np.full(6, wrist_damping)])
        previous = np.full(b, np.inf)
        for it in range(iterations):
            w_n = normal_weight * max(0.0, 1.0 - it / max(1.0, 0.7 * iterations))  # orientation first, position last
            rows_j, rows_e = [], []
            for k, (pc, pn, jac) in enumerate(self._fingers(q)):
                pw = np.einsum("bij,bj->bi", rot, pc) + trans
                nw = np.einsum("bij,bj->bi", rot, pn)
                jl = rot @ jac[:, :3]  # (B, 3, d)
                ja = rot @ jac[:, 3:]
                jn = -_skew(nw) @ ja  # d(normal)/dq = ω × n
                eye = np.broadcast_to(np.eye(3), (b, 3, 3))
                pos = np.concatenate([jl, eye, -_skew(pw - trans)], axis=2)  # rotation about the wrist origin
                nor = np.concatenate([jn, np.zeros((b, 3, 3)), -_skew(nw)], axis=2) * w_n
                rows_j += [pos, nor]
                rows_e += [targets[:, k] - pw, (directions[:, k] - nw) * w_n]
            jmat = np.concatenate(rows_j, axis=1)
            err = np.concatenate(rows_e, axis=1)
            if w_n == 0.0:  # position only: stop when every candidate has converged or stalled
                worst = np.abs(err).max(axis=1)
                settled = (worst < 0.5 * tolerance) | ((previous - worst < STALL * worst) & (worst > 10.0 * tolerance))
                if settled.all():
                    break
                previous = worst
            jt = jmat.transpose(0, 2, 1)
            step = np.linalg.solve(jt @ jmat + np.diag(reg), jt @ err[:, :, None])[..., 0]
            q = np.clip(q + step[:, :d], self.hand.lower, self.hand.upper)
            trans = trans + step[:, d : d + 3]
            w = np.clip(step[:, d + 3 :], -0.2, 0.2)
            rot = _exp_so3(w) @ rot
        error, angle = np.zeros((b, n)), np.zeros((b, n))
        for k, (pc, pn, _) in enumerate(self._fingers(q)):
            pw = np.einsum("bij,bj->bi", rot, pc) + trans
            nw = np.einsum("bij,bj->bi", rot, pn)
            error[:, k] = np.linalg.norm(targets[:, k] - pw, axis=1)
            angle[:, k] = np.arccos(np.clip(np.einsum("bi,bi->b", nw, directions[:, k]), -1.0, 1.0))
        out = np.tile(np.eye(4), (b, 1, 1))
        out[:, :3, :3], out[:, :3, 3] = rot, trans
        return HandIKResult(out, q, error, angle)
