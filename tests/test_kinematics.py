"""GBC's numpy forward kinematics against an independent reference, pytorch-kinematics, on every
built-in hand and the optional Allegro URDF; the geometric Jacobians against finite differences."""

from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from conftest import installed

from gbc_framework.hands.description import HandDescriptionError
from gbc_framework.hands.ik import FingerJacobian
from gbc_framework.hands.kinematics import KinematicTree
from gbc_framework.hands.urdf_model import UrdfHand

BUILTIN = ("dlr", "rutgers", "barrett", "parallel_jaw")


def _hands(manager):
    names = list(BUILTIN) + (["allegro"] if installed("example-robot-data") else [])
    return [UrdfHand(manager.hand(n).spec.load()) for n in names]


def test_forward_kinematics_matches_pytorch_kinematics_on_every_builtin_hand(manager):
    import pytorch_kinematics as pk
    import torch

    rng = np.random.default_rng(3)
    for hand in _hands(manager):
        chain = pk.build_chain_from_urdf(hand.desc.urdf).to(dtype=torch.float64)
        assert list(chain.get_joint_parameter_names()) == hand.joint_names, hand.name
        lo = np.where(np.isfinite(hand.lower), hand.lower, -np.pi)
        hi = np.where(np.isfinite(hand.upper), hand.upper, np.pi)
        q = rng.uniform(lo, hi, (16, hand.dofs))
        joints = hand.joint_vector(q)
        ours = hand.kinematics.forward(joints)
        theirs = chain.forward_kinematics(torch.tensor(joints))
        assert set(ours) == set(theirs), hand.name
        for link, pose in ours.items():
            # pytorch-kinematics turns URDF origins into float32 rotations: agreement to 1e-6
            np.testing.assert_allclose(
                pose, theirs[link].get_matrix().numpy(), atol=1e-6, err_msg=f"{hand.name} {link}"
            )


def test_finger_jacobians_match_finite_differences(manager):
    rng = np.random.default_rng(4)
    for hand in _hands(manager):
        q = rng.uniform(np.maximum(hand.lower, -np.pi), np.minimum(hand.upper, np.pi), (1, hand.dofs))
        for finger in hand.fingers:
            jacobian = FingerJacobian(hand, finger)
            point, rot, jac = jacobian(q, finger.pad_center)
            h = 1e-6
            for d in range(hand.dofs):
                step = np.zeros(hand.dofs)
                step[d] = h
                p_plus, r_plus, _ = jacobian(q + step, finger.pad_center)
                p_minus, r_minus, _ = jacobian(q - step, finger.pad_center)
                np.testing.assert_allclose(jac[0, :3, d], (p_plus - p_minus)[0] / (2 * h), atol=1e-6)
                # angular velocity: the skew part of dR · Rᵀ
                w = ((r_plus - r_minus)[0] / (2 * h)) @ rot[0].T
                np.testing.assert_allclose(jac[0, 3:, d], [w[2, 1], w[0, 2], w[1, 0]], atol=1e-6)


def test_joint_order_is_depth_first_in_file_order():
    urdf = """<robot name="t"><link name="b"/><link name="p"/><link name="x"/><link name="y"/><link name="z"/>
    <joint name="j_y" type="revolute"><parent link="p"/><child link="y"/><axis xyz="0 0 1"/></joint>
    <joint name="j_p" type="fixed"><parent link="b"/><child link="p"/></joint>
    <joint name="j_x" type="prismatic"><parent link="p"/><child link="x"/><axis xyz="0 0 2"/></joint>
    <joint name="j_z" type="continuous"><parent link="y"/><child link="z"/><origin xyz="1 0 0"/></joint>
    </robot>"""
    tree = KinematicTree.from_urdf(ET.fromstring(urdf))
    assert tree.links[0] == "b" and tree.joint_names == ("j_y", "j_z", "j_x")
    poses = tree.forward(np.array([[np.pi / 2, np.pi / 2, 0.25]]))
    np.testing.assert_allclose(poses["z"][0, :3, 3], [0.0, 1.0, 0.0], atol=1e-12)  # j_y turns z's origin
    np.testing.assert_allclose(poses["z"][0, :3, 1], [0.0, 0.0, 1.0], atol=1e-12)  # default axis x: j_z turns y to z
    np.testing.assert_allclose(poses["x"][0, :3, 3], [0.0, 0.0, 0.25], atol=1e-12)  # unit axis


@pytest.mark.parametrize(
    "joints,message",
    [
        ('<joint name="f" type="floating"><parent link="a"/><child link="b"/></joint>', "unsupported type 'floating'"),
        (
            '<joint name="r" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 0"/></joint>',
            "zero <axis>",
        ),
    ],
)
def test_bad_joints_are_refused_by_name(joints, message):
    with pytest.raises(ValueError, match=message):
        KinematicTree.from_urdf(ET.fromstring(f'<robot name="t"><link name="a"/><link name="b"/>{joints}</robot>'))


def test_a_link_outside_the_tree_is_named(manager):
    desc = manager.hand("parallel_jaw").spec.load()
    urdf = desc.urdf.replace(
        "</robot>", '<link name="stray"><visual><geometry><sphere radius="0.01"/></geometry></visual></link></robot>'
    )
    with pytest.raises(HandDescriptionError, match="link 'stray' is not joined to the URDF's root link"):
        UrdfHand(dataclasses.replace(desc, urdf=urdf))
