"""Attachment by proximity (:mod:`gbc_plugins.selectors.proximity_contacts`): a handle that pierces
its body as a separate surface (as CAD and PartNet models build it) is attached as it would be were
the two joined by a union, and the ranker's features count it so."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from gbc_framework.meshio import object_from_mesh
from gbc_framework.parts import parts_from_segmentation
from gbc_framework.records import ObjectModel, Primitive, Segmentation
from gbc_plugins.selectors.part_features import NAMES, attachment, part_features
from gbc_plugins.selectors.proximity_contacts import CONTACT_GAP, proximity_contacts, proximity_patches

TUBE_RADIUS = 0.006


def body_and_handle(offset: float = 0.0) -> tuple[trimesh.Trimesh, trimesh.Trimesh]:
    """A can (r 4 cm) and a ring handle (tube r 6 mm) whose ends pierce its wall, ``offset`` m out."""
    body = trimesh.creation.cylinder(radius=0.04, height=0.12, sections=64)
    ring = trimesh.creation.torus(major_radius=0.03, minor_radius=TUBE_RADIUS, major_sections=64, minor_sections=24)
    ring.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))
    ring.apply_translation([0.04 + offset, 0.0, 0.0])
    return body, ring


def separate(body: trimesh.Trimesh, ring: trimesh.Trimesh) -> tuple[trimesh.Trimesh, np.ndarray]:
    mesh = trimesh.util.concatenate([body, ring])
    return mesh, np.r_[np.zeros(len(body.faces), np.int64), np.ones(len(ring.faces), np.int64)]


def as_object(mesh: trimesh.Trimesh) -> ObjectModel:
    return object_from_mesh(mesh, "can-with-handle.stl", bodies="all")


def test_a_piercing_handle_touches_its_body_in_two_patches_as_long_as_its_tube_is_round():
    mesh, labels = separate(*body_and_handle())
    patches = proximity_patches(mesh, labels)
    handle = [p for p in patches if p.label == 1]
    assert [p.neighbour for p in handle] == [0, 0]
    for p in handle:  # the tube meets the wall square on: its outline there is the tube's circumference
        assert p.length == pytest.approx(2 * np.pi * TUBE_RADIUS, rel=0.1)
    assert sorted(p.neighbour for p in patches if p.label == 0) == [1, 1]


def test_separate_pieces_are_attached_as_their_boolean_union_is():
    body, ring = body_and_handle()
    mesh, labels = separate(body, ring)
    joined = trimesh.boolean.union([body, ring], engine="manifold")
    # each face of the union belongs to the piece whose surface it lies on
    near_ring = trimesh.proximity.closest_point(ring, joined.triangles_center)[1]
    near_body = trimesh.proximity.closest_point(body, joined.triangles_center)[1]
    joined_labels = (near_ring < near_body).astype(np.int64)
    apart = attachment(as_object(mesh), labels, [0, 1], proximity_contacts(mesh, labels))
    together = attachment(as_object(joined), joined_labels, [0, 1])
    # patches, neighbours and loop agree exactly; the boundary's length (feature 1 is its log over
    # √area, and the pieces' hidden insides add area the union drops) within 10 %
    np.testing.assert_array_equal(apart[:, [0, 2, 3]], together[:, [0, 2, 3]])
    assert apart[1, 0] == 2 and apart[1, 3] == 1.0  # the handle is a loop on its body

    def boundary(attach: np.ndarray, mesh: trimesh.Trimesh, face_labels: np.ndarray) -> np.ndarray:
        return np.exp(attach[:, 1]) * np.sqrt(np.bincount(face_labels, mesh.area_faces))

    np.testing.assert_allclose(boundary(apart, mesh, labels), boundary(together, joined, joined_labels), rtol=0.1)
    np.testing.assert_allclose(boundary(together, joined, joined_labels), 2 * 2 * np.pi * TUBE_RADIUS, rtol=0.02)


def test_pieces_apart_by_more_than_the_gap_do_not_touch():
    mesh, labels = separate(*body_and_handle(offset=0.03 + TUBE_RADIUS + 2 * CONTACT_GAP))  # its ring clears the wall
    assert proximity_patches(mesh, labels) == []
    assert attachment(as_object(mesh), labels, [0, 1], proximity_contacts(mesh, labels)).tolist() == [[0.0] * 4] * 2


def test_a_single_surface_has_no_proximity_contacts():
    body, ring = body_and_handle()
    joined = trimesh.boolean.union([body, ring], engine="manifold")
    assert proximity_patches(joined, np.arange(len(joined.faces)) % 2) == []


def test_the_rankers_features_count_a_piercing_handle_as_a_loop():
    """part_features sees the separate handle's two contact patches, as it would see a union's."""
    mesh, labels = separate(*body_and_handle())
    obj = as_object(mesh)
    parts = parts_from_segmentation(obj, Segmentation(labels, "test"))
    fits = [Primitive(k, "unknown", np.zeros(3), np.eye(4)) for k in (0, 1)]
    features = part_features(obj, labels, parts, fits, np.ones(2), np.zeros(2))
    assert features[1, NAMES.index("patches")] == 2 and features[1, NAMES.index("loop")] == 1.0
    assert features[0, NAMES.index("neighbours")] == 1 and features[0, NAMES.index("loop")] == 0.0


def test_a_band_between_two_caps_of_one_surface_is_no_loop():
    """A band between two caps of one closed surface has two contact patches, one with each cap: it
    meets no part twice, so it is no loop (and neither cap is)."""
    capsule = trimesh.creation.capsule(height=0.1, radius=0.02, count=[32, 32])
    z = capsule.triangles_center[:, 2]
    labels = np.digitize(z, [-0.02, 0.02]).astype(np.int64)  # bottom 0, band 1, top 2
    attach = attachment(as_object(capsule), labels, [0, 1, 2])
    assert attach[1, 0] == 2 and attach[:, 3].tolist() == [0.0, 0.0, 0.0]
