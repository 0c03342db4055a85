"""``gbc export``: MoveIt ``moveit_msgs/Grasp`` YAML and GraspIt! world XML from a hand grasp, read
back and checked against the grasp itself."""

from __future__ import annotations

import json
import re
import subprocess
import xml.etree.ElementTree as ET

import numpy as np
import pytest
import yaml
from scipy.spatial.transform import Rotation
from test_cli import GBC


def gbc(*args, cwd=None):
    return subprocess.run([GBC, *args], capture_output=True, text=True, cwd=cwd, timeout=600)


@pytest.fixture(scope="module")
def dlr_grasp(tmp_path_factory, mug_path):
    out = tmp_path_factory.mktemp("dlr")
    run = gbc("grasp", str(mug_path), "--hand", "dlr", "--grasps", "3", "-o", str(out), "--seed", "0")
    assert run.returncode == 0, run.stderr
    return out / "grasp.json", json.loads((out / "grasp.json").read_text())


def test_grasp_json_names_the_frames_and_the_hand_pose(dlr_grasp):
    _, doc = dlr_grasp
    hand = doc["hand"]
    assert "object" in doc["frames"] and hand["pose"]["frame_id"] == "object"
    assert hand["pose"]["child_frame_id"] == hand["base_link"] == "palm"
    q = np.array(hand["pose"]["orientation_xyzw"])
    wrist = np.array(hand["wrist_pose"])
    assert np.isclose(np.linalg.norm(q), 1.0) and np.allclose(
        Rotation.from_quat(q).as_matrix(), wrist[:3, :3], atol=1e-9
    )
    assert np.allclose(hand["pose"]["position"], wrist[:3, 3])
    assert set(hand["open_joints"]) == set(hand["joints"]) and np.isclose(
        np.linalg.norm(hand["approach_direction"]), 1.0
    )


def test_hand_grasps_are_ranked_distinct_and_ready_to_execute(dlr_grasp):
    """``--grasps 3``: up to 3 hand grasps, the first the ``hand`` record, ranked by the exact ε of
    their real contacts, wrists at least 1 cm or 15° apart, each with its own planned approach and a
    retreat back the way the hand came."""
    _, doc = dlr_grasp
    grasps = doc["hand_grasps"]
    assert 2 <= len(grasps) <= 3 and [g["rank"] for g in grasps] == list(range(1, len(grasps) + 1))
    assert {k: v for k, v in grasps[0].items() if k in doc["hand"]} == doc["hand"]
    assert all(g["success"] and g["force_closure"] and g["approach"]["found"] for g in grasps)
    assert [g["epsilon"] for g in grasps] == sorted((g["epsilon"] for g in grasps), reverse=True)
    wrists = [np.array(g["wrist_pose"]) for g in grasps]
    for i in range(len(wrists)):
        for j in range(i):
            turn = np.degrees(Rotation.from_matrix(wrists[i][:3, :3].T @ wrists[j][:3, :3]).magnitude())
            assert np.linalg.norm(wrists[i][:3, 3] - wrists[j][:3, 3]) >= 0.01 or turn >= 15.0
    for g, wrist in zip(grasps, wrists):
        inward = wrist[:3, :3] @ np.array(g["approach_direction"])
        assert np.allclose(g["retreat_direction"], -inward) and g["retreat_distance"] == g["approach_distance"] > 0
    start = np.array(doc["approach"]["waypoints"][0])
    assert grasps[0]["approach_distance"] == pytest.approx(np.linalg.norm(wrists[0][:3, 3] - start[:3, 3]))


def test_moveit_yaml_has_every_field_of_a_grasp_message(dlr_grasp, tmp_path):
    path, doc = dlr_grasp
    run = gbc("export", str(path), "--format", "moveit", "-o", str(tmp_path / "grasps.yaml"))
    assert run.returncode == 0, run.stderr
    messages = yaml.safe_load((tmp_path / "grasps.yaml").read_text())
    assert len(messages) == len(doc["hand_grasps"]) and len({m["id"] for m in messages}) == len(messages)
    for m, g in zip(messages, doc["hand_grasps"]):
        assert np.allclose([m["grasp_pose"]["pose"]["position"][k] for k in "xyz"], np.array(g["wrist_pose"])[:3, 3])
        assert m["pre_grasp_approach"]["desired_distance"] == pytest.approx(g["approach_distance"])
        retreat = m["post_grasp_retreat"]["direction"]["vector"]
        assert np.allclose([retreat[k] for k in "xyz"], g["retreat_direction"])
    msg = messages[0]
    for key in (
        "id",
        "pre_grasp_posture",
        "grasp_posture",
        "grasp_pose",
        "grasp_quality",
        "pre_grasp_approach",
        "post_grasp_retreat",
    ):
        assert key in msg, key
    hand = doc["hand"]
    for posture, values in (("pre_grasp_posture", hand["open_joints"]), ("grasp_posture", hand["joints"])):
        traj = msg[posture]
        assert traj["joint_names"] == list(hand["joints"])
        (point,) = traj["points"]
        assert np.allclose(point["positions"], [values[n] for n in traj["joint_names"]])
        assert set(point["time_from_start"]) == {"sec", "nanosec"}
    pose = msg["grasp_pose"]
    assert pose["header"]["frame_id"] == "object"
    o = pose["pose"]["orientation"]
    q = np.array([o["x"], o["y"], o["z"], o["w"]])
    wrist = np.array(hand["wrist_pose"])
    assert np.isclose(np.linalg.norm(q), 1.0) and np.allclose(
        Rotation.from_quat(q).as_matrix(), wrist[:3, :3], atol=1e-9
    )
    assert np.allclose([pose["pose"]["position"][k] for k in "xyz"], wrist[:3, 3])
    assert msg["grasp_quality"] == pytest.approx(hand["epsilon"])
    for motion in ("pre_grasp_approach", "post_grasp_retreat"):
        t = msg[motion]
        v = np.array([t["direction"]["vector"][k] for k in "xyz"])
        assert np.isclose(np.linalg.norm(v), 1.0) and 0 < t["min_distance"] <= t["desired_distance"]
    assert msg["pre_grasp_approach"]["direction"]["header"]["frame_id"] == "palm"
    start = np.array(doc["approach"]["waypoints"][0])
    assert msg["pre_grasp_approach"]["desired_distance"] == pytest.approx(np.linalg.norm(wrist[:3, 3] - start[:3, 3]))


def _transform(text: str) -> np.ndarray:
    numbers = [float(v) for v in re.findall(r"[-+]?[0-9.]+(?:e[-+]?\d+)?", text)]
    w, x, y, z, tx, ty, tz = numbers
    m = np.eye(4)
    m[:3, :3] = Rotation.from_quat([x, y, z, w]).as_matrix()
    m[:3, 3] = np.array([tx, ty, tz]) / 1000.0
    return m


def test_graspit_world_parses_and_places_the_hand(dlr_grasp, tmp_path, mug_path):
    path, doc = dlr_grasp
    run = gbc("export", str(path), "--format", "graspit", "-o", str(tmp_path / "world.xml"))
    assert run.returncode == 0, run.stderr
    world = ET.parse(tmp_path / "world.xml").getroot()
    assert world.tag == "world"
    assert world.find("graspableBody/filename").text == str(mug_path)
    robot = world.find("robot")
    assert robot.find("filename").text.endswith("DLR.xml")
    dofs = [float(v) for v in robot.find("dofValues").text.split()]
    assert np.allclose(dofs, doc["hand"]["dofs"])
    assert np.allclose(_transform(robot.find("transform/fullTransform").text), doc["hand"]["wrist_pose"], atol=1e-6)


def test_a_result_without_a_hand_grasp_is_a_one_line_error(mug_path, tmp_path):
    assert gbc("grasp", str(mug_path), "-o", str(tmp_path)).returncode == 0
    run = gbc("export", str(tmp_path / "grasp.json"), "--format", "moveit", "-o", str(tmp_path / "g.yaml"))
    assert run.returncode == 2 and run.stderr.count("\n") == 1 and "no hand grasp to export" in run.stderr
    assert not (tmp_path / "g.yaml").exists()


@pytest.mark.parametrize("content", [b"{not json", b"\xff\xfe\x00", b"[1, 2]"])
def test_an_unreadable_grasp_json_is_a_one_line_error_naming_it(tmp_path, content):
    bad = tmp_path / "grasp.json"
    bad.write_bytes(content)
    run = gbc("export", str(bad), "--format", "graspit", "-o", str(tmp_path / "w.xml"))
    assert run.returncode == 2 and run.stderr.count("\n") == 1 and str(bad) in run.stderr, run.stderr
    assert "Traceback" not in run.stderr


GRASPIT_CHAINS = {
    "dlr": [
        ((-44.5493, 26.5, 19.85), 3),
        ((-1.92188, 134.5, 39.0717), 3),
        ((0, 134.5, 0), 3),
        ((-2.17275, 134.5, -39.0717), 3),
    ],
    "rutgers": [
        ((59.055, 8.763, 49.53), 3),
        ((91.059, 0, 33.02), 4),
        ((91.059, 0, 11.43), 4),
        ((91.059, 0, -10.16), 4),
        ((91.059, 0, -29.21), 4),
    ],
}
"""GraspIt!'s own robot files (models/robots/DLR/DLR.xml, Rutgers/Rutgers.xml): each ``<chain>``'s
base translation (mm) and how many DOFs its joints use, in file order; GraspIt! numbers the DOFs
d0, d1, ... chain after chain."""


@pytest.mark.parametrize("name", sorted(GRASPIT_CHAINS))
def test_dof_values_follow_graspit_dof_order(name, manager):
    """``<dofValues>`` is the hand's DOF vector: its fingers and their DOFs in GraspIt!'s order."""
    from gbc_framework.hands.urdf_model import UrdfHand
    from gbc_plugins.hands.models import HANDS

    spec = HANDS[name]()
    hand = UrdfHand(manager.hand(name).spec.load())
    order = []
    for finger, (translation, dofs) in zip(spec.fingers, GRASPIT_CHAINS[name], strict=True):
        assert np.allclose(finger.base[:3, 3] * 1000.0, translation, atol=1e-3), finger.name
        order += [finger.name] * dofs
    assert [j.split("_joint")[0] for j in hand.dof_joints] == order
