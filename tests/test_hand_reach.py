"""Reach tests of the ``rlg`` placer: the voxel grids that rank palm poses never drop a target the exact
(k-d tree) reach test accepts, and palm poses anchored by the Prop-1 finger really put that finger on the part."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh


@pytest.fixture(scope="module")
def placer():
    from gbc_framework.manager import PluginManager
    from gbc_plugins.hands.rlg import RlgParams, RlgPlacer

    p = RlgPlacer(RlgParams(hand="rutgers"))
    p.bind(PluginManager(autoload=False))
    return p


def test_reach_grid_never_rejects_what_the_exact_reach_test_accepts(placer):
    rng = np.random.default_rng(5)
    for finger in placer.hand.fingers:
        reach = placer.maps[finger.name]
        targets = reach.positions[rng.integers(len(reach.positions), size=20000)] + rng.normal(0.0, 0.004, (20000, 3))
        directions = rng.normal(size=(20000, 3))
        directions /= np.linalg.norm(directions, axis=1, keepdims=True)
        exact, _ = reach._feasible(targets, directions, 0.003, np.radians(finger.pad_angle), 8)  # the k-d tree alone
        quick = reach.grid.reachable(targets, directions)
        assert exact.sum() > 1000  # the sample exercises the test
        assert not (exact & ~quick).any(), finger.name
        assert quick.mean() < 0.9  # and the grid still rejects something
        far = reach.positions[:100] + np.array([0.5, 0.0, 0.0])
        assert not reach.grid.reachable(far, directions[:100]).any()


def test_rotations_between_take_each_vector_to_its_target():
    from gbc_plugins.hands.palm_poses import rotations_between

    rng = np.random.default_rng(1)
    a = rng.normal(size=(50, 3))
    a /= np.linalg.norm(a, axis=1, keepdims=True)
    b = rng.normal(size=(50, 3))
    b /= np.linalg.norm(b, axis=1, keepdims=True)
    b[0], b[1] = a[0], -a[1]  # parallel and antiparallel
    r = rotations_between(a, b)
    assert np.allclose(np.einsum("kij,kj->ki", r, a), b, atol=1e-9)
    assert np.allclose(np.linalg.det(r), 1.0)


def test_anchored_poses_put_the_prop1_finger_on_the_part_with_the_palm_clear(placer, tmp_path):
    import coal

    from gbc_framework.contacts import sample_surface
    from gbc_framework.hands.collision import HandCollider
    from gbc_framework.meshio import load_object
    from gbc_framework.parts import parts_from_segmentation
    from gbc_framework.records import Segmentation

    path = tmp_path / "stem.ply"
    trimesh.creation.cylinder(radius=0.006, height=0.05, sections=32).export(path)
    obj = load_object(path)
    part = parts_from_segmentation(obj, Segmentation(np.zeros(len(obj.mesh.faces), dtype=int), "whole", {}))[0]
    rng = np.random.default_rng(0)
    points, normals, _ = sample_surface(obj, part, 2000, rng)
    collider = HandCollider(placer.hand, obj.mesh)
    order = placer.order
    poses = placer.palm_poses.anchored(order, collider, points, normals, rng)
    assert len(poses) > 50
    thumb = placer.finger[order[-1]]
    reach = placer.maps[order[-1]]
    palm = [s for s in placer.hand.shapes if s.link == placer.hand.desc.palm_link]
    for pose in poses[:: max(1, len(poses) // 40)]:
        local_t = (points + thumb.pad_radius * normals - pose[:3, 3]) @ pose[:3, :3]
        ok, _ = reach.feasible(local_t, -normals @ pose[:3, :3], 1e-6, np.radians(1.0))
        assert ok.any()  # some part point is exactly where a sampled thumb posture puts its pad, facing the surface
        for shape in palm:
            world = pose @ shape.local
            result = coal.CollisionResult()
            assert not coal.collide(
                shape.geometry,
                coal.Transform3s(world[:3, :3], world[:3, 3]),
                collider.object.bvh,
                coal.Transform3s(),
                coal.CollisionRequest(),
                result,
            )
