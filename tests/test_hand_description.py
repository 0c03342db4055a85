"""A user's hand from a URDF and a short description file; malformed files name the file and element;
the optional Allegro hand from example-robot-data."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from conftest import installed

from gbc_framework.hands.description import HandDescriptionError, load_description
from gbc_framework.hands.loading import load_hand
from gbc_framework.hands.urdf_model import UrdfHand


def _finger(name: str, y: float, z_axis: str = "0 1 0") -> str:
    """A 2-link finger standing on the palm at (0, y, 0.02), flexing about y toward +x; the distal
    joint mimics the proximal one (×0.8)."""
    return f"""
  <link name="{name}_base"/>
  <joint name="{name}_j0" type="revolute"><parent link="palm"/><child link="{name}_base"/>
    <origin xyz="0 {y} 0.02"/><axis xyz="1 0 0"/><limit lower="-0.3" upper="0.3" effort="1" velocity="1"/></joint>
  <link name="{name}_proximal"><collision>
    <origin xyz="0 0 0.025"/><geometry><box size="0.016 0.016 0.05"/></geometry></collision></link>
  <joint name="{name}_j1" type="revolute"><parent link="{name}_base"/><child link="{name}_proximal"/>
    <axis xyz="{z_axis}"/><limit lower="0" upper="1.5" effort="1" velocity="1"/></joint>
  <link name="{name}_distal"><collision>
    <origin xyz="0 0 0.02"/><geometry><cylinder radius="0.008" length="0.04"/></geometry></collision></link>
  <joint name="{name}_j2" type="revolute"><parent link="{name}_proximal"/><child link="{name}_distal"/>
    <origin xyz="0 0 0.05"/><axis xyz="{z_axis}"/><limit lower="0" upper="1.5" effort="1" velocity="1"/>
    <mimic joint="{name}_j1" multiplier="0.8" offset="0"/></joint>
  <link name="{name}_tip"><collision><geometry><sphere radius="0.009"/></geometry></collision></link>
  <joint name="{name}_tipj" type="fixed"><parent link="{name}_distal"/><child link="{name}_tip"/>
    <origin xyz="0 0 0.04"/></joint>"""


URDF = f"""<robot name="three">
  <link name="palm"><collision>
    <origin xyz="0 0 0.01"/><geometry><box size="0.03 0.1 0.02"/></geometry></collision></link>
  {_finger("a", 0.03)}{_finger("b", -0.03)}{_finger("c", 0.0, "0 -1 0")}
</robot>"""

DESCRIPTION = """name: three
urdf: three.urdf
palm_link: palm
approach_direction: [0, 0, 1]
approach_point: [0, 0, 0.08]
fingers:
  - {name: a, tip_link: a_tip, pad_point: [0.009, 0, 0], pad_normal: [1, 0, 0], pad_radius: 0.009}
  - {name: b, tip_link: b_tip, pad_point: [0.009, 0, 0], pad_normal: [1, 0, 0], pad_radius: 0.009}
  - {name: c, tip_link: c_tip, pad_point: [-0.009, 0, 0], pad_normal: [-1, 0, 0], pad_radius: 0.009}
"""


@pytest.fixture()
def hand_file(tmp_path):
    (tmp_path / "three.urdf").write_text(URDF)
    path = tmp_path / "three.yaml"
    path.write_text(DESCRIPTION)
    return path


def test_user_hand_loads_with_couplings_driven_by_our_code(hand_file):
    hand = UrdfHand(load_description(hand_file))
    assert hand.dofs == 6 and hand.dof_joints == ["a_j0", "a_j1", "b_j0", "b_j1", "c_j0", "c_j1"]
    q = np.zeros(6)
    q[1] = 1.0
    values = hand.joint_values(q)
    assert values["a_j2"] == pytest.approx(0.8) and values["b_j2"] == 0.0
    # planar two-link finger: tip at 0.05·R(1) + 0.04·R(1.8) from the proximal joint, curling toward +x
    tip = hand.link_poses(q)["a_tip"][0, :3, 3]
    expected_x = 0.05 * np.sin(1.0) + 0.04 * np.sin(1.8)
    expected_z = 0.02 + 0.05 * np.cos(1.0) + 0.04 * np.cos(1.8)
    np.testing.assert_allclose(tip, [expected_x, 0.03, expected_z], atol=1e-9)
    kinds = sorted({s.kind for s in hand.shapes})
    assert kinds == ["box", "cylinder", "sphere"]


def test_user_hand_is_used_by_path_from_a_pipeline(hand_file, tmp_path, manager):
    from gbc_framework.config import build_config
    from gbc_framework.meshio import load_object
    from gbc_framework.pipeline import Pipeline

    stages = {
        "segmenter": {"plugin": "whole"},
        "primitives": {"plugin": "obb"},
        "selector": {"plugin": "largest"},
        "closure": {"plugin": "prop1", "params": {"max_seconds": 0.2, "fingers": 3}},
        "hand": {"plugin": "rlg", "params": {"hand": str(hand_file), "max_seconds": 2.0}},
    }
    pipeline = Pipeline(build_config({"stages": stages}, manager), manager)
    obj_path = tmp_path / "rod.ply"
    trimesh.creation.cylinder(radius=0.012, height=0.08).export(obj_path)
    result = pipeline.run(load_object(obj_path))
    g = result.hand
    assert g.hand == str(hand_file)
    if g.success:  # then it must be right; if not, it must say why
        assert g.force_closure and len(g.contacts) == 3
    else:
        assert g.reason.startswith(("no collision-free", "not graspable"))


@pytest.mark.parametrize(
    "edit,message",
    [
        (lambda d, u: (d, u.replace("</robot>", "")), "three.yaml: URDF is not valid XML"),
        (
            lambda d, u: (d.replace("tip_link: c_tip", "tip_link: c_nail"), u),
            "three.yaml: link 'c_nail' named in the hand description is not in the URDF",
        ),
        (lambda d, u: (d.replace("palm_link: palm\n", ""), u), "three.yaml: missing key 'palm_link'"),
        (lambda d, u: (d + "grip: strong\n", u), r"three.yaml: unknown key\(s\) \['grip'\]"),
        (
            lambda d, u: (d.replace("pad_normal: [-1, 0, 0]", "pad_normal: [0, 0]"), u),
            r"three.yaml: fingers\[2\].pad_normal: expected 3 numbers",
        ),
        (
            lambda d, u: (d, u.replace('<mimic joint="a_j1"', '<mimic joint="a_j9"')),
            "three.yaml: <joint name='a_j2'>: <mimic joint='a_j9'> names no joint",
        ),
        (
            lambda d, u: (d, u.replace('<box size="0.03 0.1 0.02"/>', '<box size="wide"/>')),
            "three.yaml: <link name='palm'>: bad <box> attributes",
        ),
        (
            lambda d, u: (d, u.replace('<child link="a_tip"/>', '<child link="a_tipp"/>')),
            "three.yaml: <joint name='a_tipj'>: link 'a_tipp' is not defined",
        ),
    ],
)
def test_malformed_hand_files_name_the_file_and_element(tmp_path, edit, message):
    desc, urdf = edit(DESCRIPTION, URDF)
    (tmp_path / "three.urdf").write_text(urdf)
    path = tmp_path / "three.yaml"
    path.write_text(desc)
    with pytest.raises(HandDescriptionError, match=message):
        load_hand(path)


def test_missing_urdf_file_is_named(tmp_path):
    path = tmp_path / "h.yaml"
    path.write_text(DESCRIPTION.replace("three.urdf", "nowhere.urdf"))
    with pytest.raises(HandDescriptionError, match=r"h.yaml: urdf: cannot read nowhere.urdf"):
        load_hand(path)


@pytest.mark.skipif(not installed("example-robot-data"), reason="optional extra: pip install -e '.[allegro]'")
def test_allegro_hand_loads_from_example_robot_data(manager):
    hand = UrdfHand(manager.hand("allegro").spec.load())
    assert hand.dofs == 16 and [f.name for f in hand.fingers] == ["index", "middle", "ring", "thumb"]
    assert any(s.kind == "sphere" for s in hand.shapes)
    q = np.clip(np.zeros(16), hand.lower, hand.upper)
    q1 = q.copy()
    q1[[1, 2, 3]] += 0.5  # index flexion curls toward +x of the palm
    moved = hand.link_poses(q1)["link_3.0_tip"][0, :3, 3] - hand.link_poses(q)["link_3.0_tip"][0, :3, 3]
    assert moved[0] > 0.05
