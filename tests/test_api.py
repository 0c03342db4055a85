"""The Python API: ``gbc_framework.grasp`` and ``load_pipeline`` give what ``gbc grasp`` gives."""

from __future__ import annotations

import json
import subprocess

import numpy as np
import pytest
import trimesh
from test_cli import GBC

import gbc_framework
from gbc_framework.errors import ConfigError, MeshError


def _without_run_details(doc: dict) -> dict:
    doc = json.loads(json.dumps(doc))
    for key in ("timings", "provenance"):
        doc.pop(key)
    doc["object"].pop("source")
    for p in doc["primitives"]:
        p.pop("fit_seconds")
    doc["closure"].pop("stats")
    doc["segmentation"].pop("file")  # the command line wrote segmentation.seg beside grasp.json
    return doc


def test_grasp_from_python_is_the_grasp_of_the_command_line(mug_path, tmp_path):
    mesh = mug_path
    run = subprocess.run([GBC, "grasp", str(mesh), "-o", str(tmp_path), "--seed", "2"], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    found = gbc_framework.grasp(mesh, seed=2)
    assert found.success and found.grasp is not None and found.grasp.force_closure
    assert found.hand_grasps == ()
    cli = json.loads((tmp_path / "grasp.json").read_text())
    assert _without_run_details(found.to_json()) == _without_run_details(cli)


def test_a_mesh_in_memory_and_vertices_with_faces_are_accepted(mug_path):
    path = mug_path
    mesh = trimesh.load(path, force="mesh")
    pipeline = gbc_framework.load_pipeline(seed=0)
    from_mesh = gbc_framework.grasp(mesh, pipeline)
    from_arrays = gbc_framework.grasp((np.asarray(mesh.vertices), np.asarray(mesh.faces)), pipeline)
    assert from_mesh.success and from_arrays.success
    assert np.allclose(from_mesh.grasp.points, from_arrays.grasp.points)


def test_stage_choices_and_params_are_applied(mug_path):
    mesh = mug_path
    found = gbc_framework.grasp(mesh, selector="largest", closure={"params": {"fingers": 3}})
    assert found.result.selection.method == "largest"
    assert found.grasp.fingers == 3


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"grasper": "x"}, "grasper: not a stage"),
        ({"selector": "nope"}, "unknown selector 'nope'"),
        ({"closure": {"params": {"mu": -1}}}, "stages.closure.params.mu"),
        ({"grasps": 3}, r"--grasps: hand plugin 'none' has no 'grasps' parameter \(put a hand on the object"),
        ({"hand": "dlr", "grasps": 0}, "stages.hand.params.grasps"),
    ],
)
def test_bad_choices_are_one_line_config_errors(mug_path, kwargs, message):
    mesh = mug_path
    with pytest.raises(ConfigError, match=message):
        gbc_framework.grasp(mesh, **kwargs)


def test_a_hand_grasp_from_python(mug_path):
    mesh = mug_path
    found = gbc_framework.grasp(mesh, hand="dlr", grasps=2, seed=0)
    assert found.success and found.hand_grasps[0] is found.result.hand and 1 <= len(found.hand_grasps) <= 2
    hand = found.hand_grasps[0]
    assert hand.hand == "dlr" and hand.force_closure and len(hand.contacts) >= 3
    assert found.result.approach is not None and found.result.approach.found


def test_points_in_memory_are_a_point_cloud(mug_path):
    mesh = trimesh.load(mug_path, process=False)
    points, _ = trimesh.sample.sample_surface(mesh, 5000, seed=0)
    found = gbc_framework.grasp(np.asarray(points))
    assert found.success and found.result.object.cloud is not None
    assert found.to_json()["object"]["input"]["points"] == 5000
    with pytest.raises(MeshError, match="<points>: a point cloud needs N×3 or N×6 values"):
        gbc_framework.grasp(np.zeros((200, 2)))
