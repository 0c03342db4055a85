"""Hand models written from the published kinematic figures: fingertips against GraspIt's values.

The published fingertip positions are given in mm to two decimals; every coordinate must match them
to their rounding (0.005 mm) plus 1e-6 m.
"""

from __future__ import annotations

import numpy as np
import pytest

from gbc_framework.hands.dh import HandKinematics, hand_urdf, joint_values
from gbc_framework.manager import PluginManager
from gbc_plugins.hands.models import dlr_hand, rutgers_hand

TOL = 0.005e-3 + 1e-6

DLR_ZERO = [(-231.46, 26.5, 19.85), (-1.92, 320.39, 58.61), (0, 321.41, 0), (-2.17, 320.39, -58.61)]
DLR_FLEX30 = [(-150.29, 157.86, 19.85), (-133.28, 239.67, 50.13), (-131.36, 240.24, 0), (-133.53, 239.67, -50.13)]
RUTGERS_ZERO = [(107.71, 42.83, 99.37), (201.1, 0, 33.02), (201.1, 0, 11.43), (201.1, 0, -10.16), (201.1, 0, -29.21)]
RUTGERS_30 = [
    (87.12, 77.71, 57.77),
    (144.64, 85.12, 33.02),
    (144.64, 85.12, 11.43),
    (144.64, 85.12, -10.16),
    (144.64, 85.12, -29.21),
]


def test_dlr_fingertips_match_the_published_figures():
    kin = HandKinematics(dlr_hand())
    flex = np.zeros(12)
    flex[[3 * c for c in range(4)] + [3 * c + 2 for c in range(4)]] = np.radians(30)
    tips = kin.fingertips(np.stack([np.zeros(12), flex]))
    np.testing.assert_allclose(tips[0], np.array(DLR_ZERO) * 1e-3, atol=TOL)
    np.testing.assert_allclose(tips[1], np.array(DLR_FLEX30) * 1e-3, atol=TOL)


def test_rutgers_fingertips_match_the_published_figures():
    kin = HandKinematics(rutgers_hand())
    q = np.full(19, np.radians(30))
    q[[1, 4, 8, 12, 16]] = 0.0  # abduction DOFs
    tips = kin.fingertips(np.stack([np.zeros(19), q]))
    np.testing.assert_allclose(tips[0], np.array(RUTGERS_ZERO) * 1e-3, atol=TOL)
    np.testing.assert_allclose(tips[1], np.array(RUTGERS_30) * 1e-3, atol=TOL)


def test_dlr_dip_coupling_is_driven_by_our_code():
    spec = dlr_hand()
    q = np.zeros(12)
    q[2] = 0.5
    values = joint_values(spec, q)
    assert values["thumb_joint3"] == pytest.approx(1.047619 * 0.5)
    assert 'mimic joint="thumb_joint2"' in hand_urdf(spec)
    with pytest.raises(ValueError, match="12 DOF"):
        joint_values(spec, np.zeros(5))


def test_urdf_has_collision_boxes_and_limits():
    text = hand_urdf(rutgers_hand())
    assert (
        text.count("<collision>") == 1 + 2 + 4 * 3 + 5
    )  # palm, thumb phalanges, finger phalanges, 5 rounded fingertips
    assert text.count('type="revolute"') == 19


def test_hand_models_are_registered_through_the_hook():
    hands = PluginManager(autoload=False).hands()
    assert {"dlr", "rutgers"} <= set(hands)
    from gbc_framework.hands.urdf_model import UrdfHand

    assert hands["dlr"].spec.fingers == 4 and UrdfHand(hands["rutgers"].spec.load()).dofs == 19


def test_barrett_like_hand_shares_its_spread_and_couples_its_distal_joints():
    from gbc_plugins.hands.models import barrett_hand

    spec = barrett_hand()
    assert spec.dofs == 4 and len(spec.fingers) == 3
    values = joint_values(spec, np.radians([20, 90, 90, 90]))
    assert values["finger1_joint0"] == pytest.approx(-values["finger2_joint0"]) == pytest.approx(np.radians(20))
    assert values["thumb_joint1"] == pytest.approx(np.radians(30))  # distal = proximal / 3 (+40° in the URDF origin)
    kin = HandKinematics(spec)
    open_tips, closed_tips = kin.fingertips(np.stack([np.zeros(4), np.radians([0, 90, 90, 90])]))
    # closing brings every fingertip toward the palm axis and above the palm
    assert (np.linalg.norm(closed_tips[:, :2], axis=1) < np.linalg.norm(open_tips[:, :2], axis=1)).all()
    assert (closed_tips[:, 2] > 0).all()


def test_parallel_jaw_closes_symmetrically():
    from gbc_plugins.hands.models import parallel_jaw

    kin = HandKinematics(parallel_jaw())
    tips = kin.fingertips(np.array([[0.0], [0.04]]))
    np.testing.assert_allclose(tips[0], [[-0.045, 0, 0.05], [0.045, 0, 0.05]], atol=1e-6)
    np.testing.assert_allclose(tips[1], [[-0.005, 0, 0.05], [0.005, 0, 0.05]], atol=1e-6)
    assert 'type="prismatic"' in kin.urdf
    assert {"dlr", "rutgers", "barrett", "parallel_jaw"} <= set(PluginManager(autoload=False).hands())
