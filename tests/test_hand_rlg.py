"""The rlg hand placer and the ompl approach planner on real meshes, checked independently: FK of the
returned DOFs puts each pad on its contact, the contacts lie on the surface, the exact LP confirms
force closure, coal finds no link in the object, and every approach waypoint is collision-free."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from gbc_framework.config import build_config
from gbc_framework.meshio import load_object
from gbc_framework.pipeline import Pipeline
from gbc_framework.records import HandGrasp
from gbc_framework.stages import RunContext
from gbc_framework.wrench import contact_wrenches, force_closure, friction_cone_edges

FAST = {
    "segmenter": {"plugin": "whole"},
    "primitives": {"plugin": "obb"},
    "selector": {"plugin": "largest"},
    "closure": {"plugin": "prop1", "params": {"max_seconds": 0.3}},
}


def _pipeline(manager, hand="dlr", **hand_params):
    stages = {
        **FAST,
        "hand": {"plugin": "rlg", "params": {"hand": hand, **hand_params}},
        "approach": {"plugin": "ompl"},
    }
    return Pipeline(build_config({"stages": stages, "seed": 3}, manager), manager)


@pytest.fixture(scope="module")
def cylinder_path(tmp_path_factory):
    path = tmp_path_factory.mktemp("objects") / "cylinder.ply"
    trimesh.creation.cylinder(radius=0.025, height=0.16, sections=48).export(path)
    return path


@pytest.fixture(scope="module")
def dlr_result(cylinder_path):
    from gbc_framework.manager import PluginManager

    manager = PluginManager(autoload=False)
    pipeline = _pipeline(manager)
    return manager, pipeline, load_object(cylinder_path), pipeline.run(load_object(cylinder_path))


def test_dlr_grasp_is_collision_free_force_closure_and_realised_by_the_joints(dlr_result):
    manager, pipeline, obj, result = dlr_result
    g = result.hand
    assert g.success, g.reason
    assert g.force_closure and g.epsilon > 0 and len(g.contacts) == 4
    from gbc_framework.hands.urdf_model import UrdfHand

    hand = UrdfHand(manager.hand("dlr").spec.load())  # a fresh model: FK of the returned DOFs
    q = np.array(g.dofs)
    assert (q >= hand.lower - 1e-9).all() and (q <= hand.upper + 1e-9).all()
    assert hand.joint_values(q) == pytest.approx(dict(g.joints))
    centres, _ = hand.pad_frames(q[None])
    wrist = np.asarray(g.wrist_pose)
    by_name = {f.name: (i, f) for i, f in enumerate(hand.fingers)}
    for c in g.contacts:
        i, f = by_name[c.finger]
        pad = wrist[:3, :3] @ centres[0, i] + wrist[:3, 3]
        assert np.linalg.norm(pad - (c.point + f.pad_radius * c.normal)) < 1.5e-3  # the pad sphere touches the contact
    # contacts on the surface, outward normals; force closure by the exact LP on these contacts
    _, dist, _ = trimesh.proximity.closest_point(obj.mesh, np.array([c.point for c in g.contacts]))
    assert dist.max() < 1e-6
    normals = np.array([c.normal for c in g.contacts])
    cones = friction_cone_edges(normals, 0.5, 8)
    assert force_closure(
        contact_wrenches(np.array([c.point for c in g.contacts]), cones, obj.center_of_mass, obj.torque_scale).reshape(
            -1, 6
        )
    )
    assert g.clearance >= 0.0


def test_no_link_is_inside_or_through_the_object(dlr_result):
    import coal

    manager, pipeline, obj, result = dlr_result
    g = result.hand
    from gbc_framework.hands.urdf_model import UrdfHand

    hand = UrdfHand(manager.hand("dlr").spec.load())
    poses = hand.shape_poses(np.array(g.dofs), np.asarray(g.wrist_pose))
    bvh = coal.BVHModelOBBRSS()
    bvh.beginModel(len(obj.mesh.faces), len(obj.mesh.vertices))
    bvh.addVertices(np.asarray(obj.mesh.vertices, float))
    bvh.addTriangles(np.asarray(obj.mesh.faces, np.int32))
    bvh.endModel()
    tips = {f.tip_link for f in hand.fingers} | {
        f"{f.name}_link3" for f in hand.fingers
    }  # the pads' links touch by design
    for shape, pose in zip(hand.shapes, poses):
        inside = obj.mesh.contains(pose[None, :3, 3])[0]
        assert not inside, shape.link
        if shape.link in tips:
            continue
        res = coal.CollisionResult()
        hit = coal.collide(
            shape.geometry,
            coal.Transform3s(pose[:3, :3], pose[:3, 3]),
            bvh,
            coal.Transform3s(),
            coal.CollisionRequest(),
            res,
        )
        assert not hit, shape.link


def test_approach_path_is_exact_collision_free_and_ends_at_the_grasp(dlr_result):
    manager, pipeline, obj, result = dlr_result
    a = result.approach
    assert a.found, a.reason
    way = np.asarray(a.waypoints)
    np.testing.assert_allclose(way[-1], np.asarray(result.hand.wrist_pose), atol=1e-6)
    assert np.linalg.norm(way[0][:3, 3] - way[-1][:3, 3]) >= 0.12 - 1e-6  # starts at the backed-off pre-grasp
    assert a.length >= 0.12 - 1e-6 and a.hand_joints
    from gbc_framework.hands.collision import HandCollider
    from gbc_framework.hands.urdf_model import UrdfHand

    hand = UrdfHand(manager.hand("dlr").spec.load())
    q_open = np.array([a.hand_joints[n] for n in hand.dof_joints])
    collider = HandCollider(hand, obj.mesh)
    assert all(collider.valid(q_open, m) for m in way)


def test_an_approach_with_no_exact_path_fails_clearly(dlr_result, tmp_path):
    from gbc_plugins.hands.approach import OmplApproach, OmplParams

    manager, pipeline, obj, result = dlr_result
    outer = trimesh.creation.icosphere(subdivisions=2, radius=0.45)
    inner = trimesh.creation.icosphere(subdivisions=2, radius=0.42)
    inner.invert()
    caged = trimesh.util.concatenate([obj.mesh, outer, inner])  # the hand sits inside a closed shell
    path = tmp_path / "caged.ply"
    caged.export(path)
    planner = OmplApproach(OmplParams(backoff=0.8, max_seconds=0.3))
    planner.bind(manager)
    out = planner.plan(load_object(path), result.hand, RunContext(0, np.random.default_rng(0), "approach"))
    assert not out.found and "no exact" in out.reason and len(out.waypoints) == 0


def test_a_part_too_big_for_the_hand_says_so(tmp_path, manager):
    path = tmp_path / "crate.ply"
    trimesh.creation.box(extents=(0.6, 0.6, 0.6)).export(path)
    result = _pipeline(manager).run(load_object(path))
    assert not result.hand.success
    assert result.hand.reason.startswith("not graspable by dlr: part 0.600 m > max aperture")
    assert not result.approach.found and result.approach.reason == "no hand grasp to approach"


def test_two_point_contacts_are_refused_with_the_reason(cylinder_path, manager):
    result = _pipeline(manager, hand="parallel_jaw").run(load_object(cylinder_path))
    assert not result.hand.success and "cannot be force closure in 3-D" in result.hand.reason


def test_rutgers_five_finger_grasp(cylinder_path, manager):
    result = _pipeline(manager, hand="rutgers", fewer_fingers=False, max_seconds=8.0).run(load_object(cylinder_path))
    assert result.hand.success, result.hand.reason
    assert {c.finger for c in result.hand.contacts} == {"thumb", "index", "middle", "ring", "little"}
    assert result.hand.force_closure and result.approach.found


def test_fallback_to_one_finger_fewer_keeps_the_free_finger_clear(cylinder_path, manager):
    from gbc_framework.hands.collision import HandCollider
    from gbc_framework.hands.urdf_model import UrdfHand

    result = _pipeline(manager, hand="dlr", max_poses=1, max_seconds=8.0).run(
        load_object(cylinder_path)
    )  # one pose per try
    g = result.hand
    if g.success and len(g.contacts) == 3:  # the fallback found it: the ring finger is free and clear
        assert "ring" not in {c.finger for c in g.contacts}
        hand = UrdfHand(manager.hand("dlr").spec.load())
        collider = HandCollider(hand, load_object(cylinder_path).mesh)
        assert collider.finger_free(np.array(g.dofs), np.asarray(g.wrist_pose), "ring")
    else:
        assert g.success or "(4 or 3 fingers)" in g.reason


def test_unknown_hand_fails_when_the_pipeline_is_validated(manager):
    from gbc_framework.errors import ConfigError

    with pytest.raises(ConfigError, match="stages.hand.params.hand: unknown hand 'robotiq'; choose one of: .*dlr"):
        _pipeline(manager, hand="robotiq")
    with pytest.raises(
        ConfigError, match="stages.hand.params.hand: hand description file 'no/such/hand.yaml' not found"
    ):
        _pipeline(manager, hand="no/such/hand.yaml")


def test_unknown_planner_is_a_config_error(manager):
    from gbc_framework.errors import ConfigError

    with pytest.raises(ConfigError, match="stages.approach.params.planner.*unknown planner 'AStar'"):
        build_config({"stages": {"approach": {"plugin": "ompl", "params": {"planner": "AStar"}}}}, manager)


def test_rlg_is_a_hand_placer_returning_a_hand_grasp(dlr_result):
    manager, pipeline, obj, result = dlr_result
    assert isinstance(result.hand, HandGrasp) and result.hand.method.startswith("rlg+")
    assert result.provenance.plugins[4].name == "rlg"


def test_adaptive_roles_still_put_every_pad_on_its_contact(cylinder_path, manager):
    from gbc_framework.hands.urdf_model import UrdfHand

    result = _pipeline(manager, hand="dlr", adaptive_roles=True).run(load_object(cylinder_path))
    g = result.hand
    assert g.success, g.reason
    hand = UrdfHand(manager.hand("dlr").spec.load())
    centres, _ = hand.pad_frames(np.array(g.dofs)[None])
    wrist = np.asarray(g.wrist_pose)
    by_name = {f.name: (i, f) for i, f in enumerate(hand.fingers)}
    for c in g.contacts:
        i, f = by_name[c.finger]
        assert (
            np.linalg.norm(wrist[:3, :3] @ centres[0, i] + wrist[:3, 3] - (c.point + f.pad_radius * c.normal)) < 1.5e-3
        )
