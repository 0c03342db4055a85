"""The baseline plugins: components, whole, obb, largest."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from gbc_framework import NoParams
from gbc_framework.meshio import object_from_mesh
from gbc_framework.parts import parts_from_segmentation
from gbc_framework.stages import RunContext
from gbc_plugins.primitives.obb import OBBFitter, box_surface_distance, principal_box
from gbc_plugins.segmenters.components import ComponentsParams, ComponentsSegmenter
from gbc_plugins.segmenters.whole import WholeSegmenter


def _ctx():
    return RunContext(seed=0, rng=np.random.default_rng(0), stage="test")


def _three_pieces():
    big = trimesh.creation.box(extents=[0.2, 0.1, 0.1])
    mid = trimesh.creation.box(extents=[0.05, 0.05, 0.05])
    mid.apply_translation([0.3, 0, 0])
    crumb = trimesh.creation.box(extents=[0.005, 0.005, 0.005])
    crumb.apply_translation([0.0, 0.2, 0])
    return object_from_mesh(trimesh.util.concatenate([big, mid, crumb]), "pieces.stl", bodies="all")


def test_components_finds_each_piece():
    obj = _three_pieces()
    seg = ComponentsSegmenter(ComponentsParams()).segment(obj, _ctx())
    assert seg.part_count == 3


def test_small_components_join_the_nearest_larger_one():
    obj = _three_pieces()
    seg = ComponentsSegmenter(ComponentsParams(min_area_fraction=0.01)).segment(obj, _ctx())
    assert seg.part_count == 2
    crumb = obj.mesh.triangles_center[:, 1] > 0.15
    big = np.abs(obj.mesh.triangles_center[:, 0]) <= 0.1
    assert (seg.face_labels[crumb] == seg.face_labels[big][0]).all()


def test_whole_is_one_part(mug):
    assert WholeSegmenter(NoParams()).segment(mug, _ctx()).part_count == 1


def test_obb_recovers_a_rotated_box():
    box = trimesh.creation.box(extents=[0.02, 0.04, 0.12])
    rot = trimesh.transformations.random_rotation_matrix(np.random.default_rng(3).random(3))
    rot[:3, 3] = [0.1, -0.2, 0.3]
    box.apply_transform(rot)
    half, pose = principal_box(box.vertices)
    np.testing.assert_allclose(half, [0.01, 0.02, 0.06], atol=1e-9)
    np.testing.assert_allclose(pose[:3, 3], [0.1, -0.2, 0.3], atol=1e-9)
    assert abs(np.linalg.det(pose[:3, :3]) - 1) < 1e-9
    assert box_surface_distance(box.vertices, half, pose).max() < 1e-9
    obj = object_from_mesh(box, "box.stl")
    parts = parts_from_segmentation(obj, WholeSegmenter(NoParams()).segment(obj, _ctx()))
    (prim,) = OBBFitter(NoParams()).fit(obj, parts, _ctx())
    assert prim.kind == "box" and prim.chamfer_rel < 1e-9


def test_parts_have_areas_and_extents(mug):
    parts = parts_from_segmentation(mug, WholeSegmenter(NoParams()).segment(mug, _ctx()))
    assert parts[0].area == pytest.approx(mug.mesh.area)
    assert parts[0].extents[0] >= parts[0].extents[1] >= parts[0].extents[2] > 0
