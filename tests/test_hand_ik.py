"""Batched fingertip IK with geometric Jacobians and coupled DOFs."""

from __future__ import annotations

import numpy as np
import pytest

from gbc_framework.hands.dh import HandKinematics
from gbc_framework.hands.ik import FingerIK
from gbc_plugins.hands.models import dlr_hand, rutgers_hand


@pytest.mark.parametrize(
    "spec,finger", [(dlr_hand(), "index"), (dlr_hand(), "thumb"), (rutgers_hand(), "thumb"), (rutgers_hand(), "middle")]
)
def test_reachable_fingertip_targets_are_reached_within_limits(spec, finger):
    ik = FingerIK(spec, finger)
    rng = np.random.default_rng(1)
    q = rng.uniform(ik.lower, ik.upper, (100, len(ik.dofs)))
    targets, _ = ik.tip(q)
    result = ik.solve(targets, rng=rng)
    assert result.reached.mean() >= 0.95
    assert (result.q >= ik.lower - 1e-12).all() and (result.q <= ik.upper + 1e-12).all()
    # the finger's FK agrees with the whole-hand FK (couplings driven the same way)
    full = np.zeros(spec.dofs)
    full[ik.dofs] = result.q[0]
    index = [f.name for f in spec.fingers].index(finger)
    np.testing.assert_allclose(HandKinematics(spec).fingertips(full)[0, index], ik.tip(result.q[:1])[0][0], atol=1e-9)


def test_unreachable_targets_are_reported():
    ik = FingerIK(dlr_hand(), "middle")
    result = ik.solve(np.array([[0.0, 2.0, 0.0], [0.0, -1.0, 0.5]]))
    assert not result.reached.any() and (result.error > 0.5).all()


def test_coupled_dip_jacobian_matches_finite_differences():
    ik = FingerIK(dlr_hand(), "ring")
    q = np.array([[0.3, 0.1, 0.6]])
    _, jac = ik.tip(q)
    h = 1e-6
    fd = np.stack(
        [(ik.tip(q + h * np.eye(3)[i])[0] - ik.tip(q - h * np.eye(3)[i])[0])[0] / (2 * h) for i in range(3)], axis=1
    )
    np.testing.assert_allclose(jac[0], fd, atol=1e-6)
