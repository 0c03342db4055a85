"""coal collision checks of hand boxes against an object, including links wholly inside it."""

from __future__ import annotations

import numpy as np
import trimesh

from gbc_framework.hands.collision import ObjectCollider
from gbc_framework.hands.dh import hand_urdf, link_boxes
from gbc_plugins.hands.models import dlr_hand


def _pose(x, y=0.0, z=0.0):
    m = np.eye(4)
    m[:3, 3] = [x, y, z]
    return m


def test_boxes_outside_touching_and_inside_the_object():
    collider = ObjectCollider(trimesh.creation.icosphere(subdivisions=3, radius=0.05))
    half = np.full((3, 3), 0.005)
    check = collider.check_boxes(["far", "touching", "inside"], half, np.stack([_pose(0.2), _pose(0.052), _pose(0.0)]))
    assert check.colliding.tolist() == [False, True, True]  # 'inside' is caught by containment, not by the BVH
    assert check.distance[0] > 0.14 and check.distance[2] == 0.0


def test_every_link_has_a_collision_box_placed_after_its_dh_transform():
    spec = dlr_hand()
    boxes = link_boxes(spec)
    assert len(boxes) == 1 + 4 * 3
    text = hand_urdf(spec)
    assert text.count("<box") == 2 * len(boxes)  # each box is the link's visual and collision
    assert text.count("<sphere") == 2 * 4  # a rounded fingertip per finger (the pad sphere)
    # the index proximal box reaches back 88 mm from the end of its 100.35 mm link
    name, half, place = next(b for b in boxes if b[0] == "index_link1")
    assert np.isclose(place[0, 3], (100.35 + (-88.0 + 10.3) / 2) * 1e-3)


def test_the_object_collider_is_shared_while_the_mesh_is_unchanged():
    """The hand stage and each grasp's approach check against one BVH; a mesh edited in place gets a new one."""
    mesh = trimesh.creation.icosphere(subdivisions=3, radius=0.05)
    first = ObjectCollider.of(mesh)
    assert ObjectCollider.of(mesh) is first
    mesh.vertices += [0.1, 0.0, 0.0]  # moved in place: the old BVH would be wrong
    moved = ObjectCollider.of(mesh)
    assert moved is not first
    half = np.full((1, 3), 0.005)
    assert moved.check_boxes(["at the moved centre"], half, np.stack([_pose(0.1 + 0.052)])).colliding.tolist() == [True]
    assert ObjectCollider.of(trimesh.creation.icosphere(subdivisions=3, radius=0.05)) is not moved
