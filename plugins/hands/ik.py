"""Batched fingertip inverse kinematics: damped least squares on each finger's DOFs, with the
finger's Jacobian from pytorch-kinematics and couplings folded in (J_dof = J_joints · ratios),
joint limits enforced by projection after every step. Position only (the fingertip point).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .models import HandSpec, joint_name


@dataclass(frozen=True)
class IKResult:
    q: np.ndarray  # (B, n_dof_of_finger) DOF values
    error: np.ndarray  # (B,) remaining fingertip distance (m)
    reached: np.ndarray  # (B,) error below tolerance


class FingerIK:
    """IK of one finger of a hand: DOFs in, fingertip (palm frame) out."""

    def __init__(self, spec: HandSpec, finger: str):
        import pytorch_kinematics as pk
        import torch

        from .models import hand_urdf

        torch.set_num_threads(1)
        self.spec = spec
        self.finger = next(f for f in spec.fingers if f.name == finger)
        chain = pk.build_chain_from_urdf(hand_urdf(spec))
        self.chain = pk.SerialChain(chain, f"{finger}_tip", "palm").to(dtype=torch.float64)
        names = self.chain.get_joint_parameter_names()
        self.dofs = sorted({j.dof for j in self.finger.joints})
        self.ratio = np.zeros((len(names), len(self.dofs)))
        for k, j in enumerate(self.finger.joints):
            self.ratio[names.index(joint_name(self.finger.name, k)), self.dofs.index(j.dof)] = j.ratio
        lower = np.full(len(self.dofs), -np.inf)
        upper = np.full(len(self.dofs), np.inf)
        for j in self.finger.joints:  # a DOF's range: the tightest range over the joints it drives
            i = self.dofs.index(j.dof)
            lo, hi = sorted((j.lower / j.ratio, j.upper / j.ratio))
            lower[i], upper[i] = max(lower[i], lo), min(upper[i], hi)
        self.lower, self.upper = lower, upper

    def tip(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Fingertip points (B, 3) and their Jacobians w.r.t. the finger's DOFs (B, 3, n)."""
        import torch

        th = torch.tensor(np.atleast_2d(q) @ self.ratio.T, dtype=torch.float64)
        m = self.chain.forward_kinematics(th).get_matrix().numpy()
        jac = self.chain.jacobian(th).numpy()[:, :3, :]  # linear part, at the end frame
        return m[:, :3, 3], jac @ self.ratio

    def solve(self, targets: np.ndarray, q0: np.ndarray | None = None, iterations: int = 150, damping: float = 1e-4,
              tolerance: float = 1e-4, restarts: int = 4, rng: np.random.Generator | None = None) -> IKResult:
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
            again = self._solve(np.atleast_2d(targets)[miss], rng.uniform(lo, hi, (len(miss), len(self.dofs))), iterations, damping, tolerance)
            better = again.error < result.error[miss]
            q, error = result.q.copy(), result.error.copy()
            q[miss[better]], error[miss[better]] = again.q[better], again.error[better]
            result = IKResult(q, error, error < tolerance)
        return result

    def _solve(self, targets: np.ndarray, q0: np.ndarray | None, iterations: int, damping: float, tolerance: float) -> IKResult:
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
