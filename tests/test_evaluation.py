"""Segmentation metrics: the benchmark's reference scores reproduced, plus small exact cases."""

from __future__ import annotations

import json

import numpy as np
import pytest
import trimesh
from conftest import shared_path

from gbc_framework.evaluation import (
    METRICS,
    MeshGeometry,
    compare,
    human_leave_one_out,
    rand_index_error,
    score_against_humans,
    split_components,
)
from gbc_framework.meshio import load_object
from gbc_framework.output import read_seg


def _two_boxes():
    a = trimesh.creation.box(extents=[1, 1, 1])
    b = trimesh.creation.box(extents=[1, 1, 1])
    b.apply_translation([3, 0, 0])
    return trimesh.util.concatenate([a, b])


def test_identical_segmentations_score_zero():
    mesh = trimesh.creation.icosphere(subdivisions=2)
    geom = MeshGeometry.of(mesh)
    labels = (mesh.triangles_center[:, 0] > 0).astype(int)
    scores = compare(labels, labels, geom)
    assert all(scores[m] == pytest.approx(0.0, abs=1e-12) for m in METRICS)


def test_rand_index_of_a_small_case():
    # 4 faces: {0,1},{2,3} vs {0,1,2},{3}: disagreeing pairs (1,2) (0,2)... = 3 of 6
    assert rand_index_error(np.array([0, 0, 1, 1]), np.array([0, 0, 0, 1])) == pytest.approx(3 / 6)


def test_labels_are_split_into_connected_components():
    mesh = _two_boxes()
    geom = MeshGeometry.of(mesh)
    assert len(np.unique(split_components(np.zeros(len(mesh.faces), dtype=int), geom))) == 2


def test_one_segment_has_no_cut_and_zero_consistency_error():
    mesh = trimesh.creation.icosphere(subdivisions=2)
    geom = MeshGeometry.of(mesh)
    human = (mesh.triangles_center[:, 2] > 0.3).astype(int)
    s = compare(np.zeros(len(mesh.faces), dtype=int), human, geom)
    assert s["CD"] is None and s["GCE"] == 0 and s["LCE"] == 0 and s["Rm"] == 0 and s["Rf"] > 0


@pytest.mark.slow
def test_reference_scores_are_reproduced():
    """Human leave-one-out and one-segment figures of every shared benchmark mesh, to 1e-3."""
    root = shared_path("data", "psb")
    ref = json.loads((root / "reference_scores.json").read_text())
    for mid, expected in ref.items():
        obj = load_object(root / "off" / f"{mid}.off")
        geom = MeshGeometry.of(obj.mesh)
        humans = [read_seg(p) for p in sorted((root / "seg" / mid).glob("*.seg"))]
        got = {
            "human_leave_one_out": human_leave_one_out(humans, geom),
            "one_segment": score_against_humans(np.zeros(obj.face_count, dtype=int), humans, geom),
        }
        for kind in got:
            for m in METRICS:
                want, have = expected[kind][m], got[kind][m]
                if want is None:
                    assert have is None, (mid, kind, m)
                else:
                    assert have == pytest.approx(want, abs=1e-3), (mid, kind, m)
