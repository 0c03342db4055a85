"""Surface fragments: parts lying on a larger neighbour's model, which the ranker passes over."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from test_segmenters import _bucket_with_wire_handle

from gbc_framework.examples import make_example
from gbc_framework.meshio import object_from_mesh
from gbc_framework.parts import parts_from_segmentation
from gbc_framework.records import Segmentation
from gbc_framework.stages import RunContext
from gbc_plugins.primitives.superquadric import SuperquadricFitter, SuperquadricParams
from gbc_plugins.segmenters.curvature import CurvatureParams, CurvatureSegmenter
from gbc_plugins.selectors.ranker import RankerParams, RankerSelector
from gbc_plugins.selectors.surface_fragments import surface_fragments


def test_a_patch_of_a_bucket_wall_is_a_fragment_and_its_wire_handle_of_the_same_size_is_not():
    mesh = _bucket_with_wire_handle()
    mesh = trimesh.Trimesh(*trimesh.remesh.subdivide_to_size(mesh.vertices, mesh.faces, 0.01))
    c = mesh.triangles_center
    labels = (c[:, 2] > 0.127).astype(np.int64)  # 0 the body, 1 the wire handle
    side = (labels == 0) & (np.hypot(c[:, 0], c[:, 1]) > 0.119) & (np.abs(np.arctan2(c[:, 1], c[:, 0])) < 0.14)
    labels[side & (np.abs(c[:, 2]) < 0.06)] = 2  # a patch of the side wall
    share = np.bincount(labels, mesh.area_faces) / mesh.area.sum()
    assert 0.01 < share[1] < 0.02 and 0.01 < share[2] < 0.02  # alike in size: only their places differ
    assert surface_fragments(mesh, labels, [0, 1, 2]) == {2: 0}
    assert surface_fragments(mesh, labels, [0, 1]) == {}  # only the candidates are judged
    # a double-sided CAD mesh (every face twice, as PartNet's are): every edge is non-manifold
    twice = trimesh.Trimesh(mesh.vertices, np.vstack([mesh.faces, mesh.faces[:, ::-1]]), process=False)
    assert surface_fragments(twice, np.r_[labels, labels], [0, 1, 2]) == {2: 0}
    apart = trimesh.util.concatenate([trimesh.creation.icosphere(3, 0.05), trimesh.creation.icosphere(2, 0.01)])
    pieces = (np.arange(len(apart.faces)) >= 1280).astype(np.int64)
    assert surface_fragments(apart, pieces, [0, 1]) == {}  # a separate piece shares no boundary


def _mug_with_a_wall_patch():
    mug = make_example("mug")
    obj = object_from_mesh(trimesh.Trimesh(*trimesh.remesh.subdivide_to_size(mug.vertices, mug.faces, 0.004)), "mug")
    labels = CurvatureSegmenter(CurvatureParams()).segment(obj, RunContext(0, np.random.default_rng(0), "segmenter"))
    labels = labels.face_labels.copy()
    c = obj.mesh.triangles_center
    handle = int(np.bincount(labels[c[:, 0] > 0.047]).argmax())
    body = 1 - handle
    z = c[:, 2]
    patch = (labels == body) & (c[:, 0] < -0.036) & (np.abs(c[:, 1]) < 0.012) & (np.abs(z - np.median(z)) < 0.015)
    labels[patch] = 2
    parts = parts_from_segmentation(obj, Segmentation(labels, method="test"))
    prims = SuperquadricFitter(SuperquadricParams()).fit(
        obj, parts, RunContext(0, np.random.default_rng(1), "primitives")
    )
    return obj, parts, prims, handle, body


@pytest.mark.parametrize("pass_over", [True, False])
def test_the_ranker_passes_over_a_patch_of_the_mugs_wall(pass_over):
    obj, parts, prims, handle, body = _mug_with_a_wall_patch()
    assert len(parts) == 3 and min(p.area for p in parts) > 0.01 * sum(p.area for p in parts)  # the patch competes
    selector = RankerSelector(RankerParams(pass_over_fragments=pass_over))
    sel = selector.select(obj, parts, prims, RunContext(0, np.random.default_rng(2), "selector"))
    assert sel.part_label == handle
    assert sum(sel.scores.values()) == pytest.approx(1.0)
    if pass_over:
        assert sel.info["surface_fragments"] == {"2": body}
        ranked = tuple(label for label, _ in sel.info["ranking"])
        assert 2 not in ranked and sel.ranked() == (*ranked, 2)  # the fragment is the last fallback
        assert sel.scores[2] == 0.0
    else:
        assert sel.info["surface_fragments"] == {} and set(sel.ranked()) == {0, 1, 2}
