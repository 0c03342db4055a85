"""Point-cloud input: every format read back to the same points, a surface reconstructed through them
that matches the object it was sampled from, labels per input point, and partial views whose unseen
back gets no contact."""

from __future__ import annotations

import json
import subprocess

import numpy as np
import pytest
import trimesh
from scipy.spatial import cKDTree
from test_cli import GBC

from gbc_framework.contacts import sample_surface
from gbc_framework.errors import MeshError
from gbc_framework.meshio import load_object
from gbc_framework.parts import parts_from_segmentation
from gbc_framework.records import Segmentation

POINTS = 6000


@pytest.fixture(scope="module")
def sampled(mug_path):
    """Points and normals sampled on the generated mug, and the mug itself."""
    truth = trimesh.load(mug_path, process=False)
    points, faces = trimesh.sample.sample_surface(truth, POINTS, seed=0)
    return truth, points, truth.face_normals[faces]


def _write_ply(path, points, normals=None):
    names = ["x", "y", "z"] + (["nx", "ny", "nz"] if normals is not None else [])
    rows = points if normals is None else np.hstack([points, normals])
    header = f"ply\nformat ascii 1.0\nelement vertex {len(rows)}\n"
    header += "".join(f"property float {n}\n" for n in names) + "end_header\n"
    path.write_text(header + "".join(" ".join(f"{v:.7g}" for v in r) + "\n" for r in rows))


def _write_pcd(path, points, binary=False, viewpoint=(0, 0, 0)):
    vp = " ".join(str(v) for v in viewpoint)
    header = (
        f"# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH {len(points)}\nHEIGHT 1\n"
        f"VIEWPOINT {vp} 1 0 0 0\nPOINTS {len(points)}\nDATA {'binary' if binary else 'ascii'}\n"
    )
    body = points.astype("<f4").tobytes() if binary else "".join("%.7g %.7g %.7g\n" % tuple(p) for p in points).encode()
    path.write_bytes(header.encode() + body)


@pytest.fixture(scope="module")
def cloud_files(sampled, tmp_path_factory):
    _, points, normals = sampled
    d = tmp_path_factory.mktemp("clouds")
    np.save(d / "points.npy", points)
    np.save(d / "with_normals.npy", np.hstack([points, normals]))
    np.savetxt(d / "points.xyz", points)
    _write_ply(d / "points.ply", points)
    _write_ply(d / "with_normals.ply", points, normals)
    _write_pcd(d / "ascii.pcd", points)
    _write_pcd(d / "binary.pcd", points, binary=True)
    return d


@pytest.mark.parametrize(
    "name",
    ["points.npy", "with_normals.npy", "points.xyz", "points.ply", "with_normals.ply", "ascii.pcd", "binary.pcd"],
)
def test_every_format_gives_a_closed_surface_through_the_points(cloud_files, sampled, name):
    truth, points, _ = sampled
    obj = load_object(cloud_files / name)
    assert obj.cloud is not None and len(obj.cloud.point_faces) == POINTS and not obj.cloud.partial
    assert (obj.cloud.point_faces >= 0).all() and obj.watertight
    assert (obj.cloud.normals == "from the file") == ("normals" in name)
    diagonal = float(np.linalg.norm(truth.extents))
    ours = trimesh.sample.sample_surface(obj.mesh, 5000, seed=1)[0]
    theirs = trimesh.sample.sample_surface(truth, 5000, seed=2)[0]
    chamfer = 0.5 * (cKDTree(theirs).query(ours)[0].mean() + cKDTree(ours).query(theirs)[0].mean())
    assert chamfer < 0.01 * diagonal  # measured: 0.4 % of the diagonal
    assert abs(obj.mesh.volume - truth.volume) < 0.1 * truth.volume
    # each point's face lies under it
    _, distance, _ = trimesh.proximity.closest_point(obj.mesh, points[:500])
    centres = obj.mesh.triangles_center[obj.cloud.point_faces[:500]]
    assert np.median(distance) < 0.005 * diagonal and np.linalg.norm(centres - points[:500], axis=1).max() < 0.05


def test_labels_go_to_the_points_and_back(cloud_files):
    obj = load_object(cloud_files / "points.npy")
    face_labels = (obj.mesh.triangles_center[:, 2] > 0).astype(np.int64)
    per_point = obj.labels_for_input(face_labels)
    assert per_point.shape == (POINTS,)
    assert (obj.labels_from_input(per_point) == face_labels).mean() > 0.95


def test_a_grasp_from_a_point_cloud_writes_a_label_per_point(cloud_files, tmp_path):
    run = subprocess.run(
        [GBC, "grasp", str(cloud_files / "points.xyz"), "-o", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode == 0, run.stderr
    assert "point cloud of 6,000 points: surface reconstructed (Open3D screened Poisson" in run.stderr
    labels = np.loadtxt(tmp_path / "segmentation.seg", dtype=np.int64)
    assert labels.shape == (POINTS,) and len(set(labels)) >= 2
    doc = json.loads((tmp_path / "grasp.json").read_text())
    assert doc["success"] and doc["object"]["input"]["kind"] == "points"
    assert doc["object"]["input"]["points"] == POINTS and doc["object"]["input"]["partial"] is False
    for contact in doc["grasp"]["contacts"]:  # each contact names the input point nearest it
        assert 0 <= contact["input_point"] < POINTS and contact["input_point_distance"] < 0.01


@pytest.fixture(scope="module")
def partial_view(sampled, tmp_path_factory):
    """The points one camera at (0.4, 0.05, 0.1) sees: the front of the mug only."""
    truth, points, _ = sampled
    camera = np.array([0.4, 0.05, 0.1])
    rays = points - camera
    length = np.linalg.norm(rays, axis=1)
    hit, index, _ = truth.ray.intersects_location(np.repeat(camera[None], len(points), 0), rays / length[:, None])
    first = np.full(len(points), np.inf)
    first[index] = np.linalg.norm(hit - camera, axis=1)
    seen = points[length <= first + 1e-5]
    path = tmp_path_factory.mktemp("partial") / "view.pcd"
    _write_pcd(path, seen, viewpoint=camera)
    return path, seen


def test_a_partial_view_is_flagged_and_its_unseen_back_gets_no_contact(partial_view):
    path, seen = partial_view
    obj = load_object(path)
    assert obj.cloud.partial and 0.2 < obj.cloud.unseen_fraction < 0.8
    assert "oriented towards the file's viewpoint" in obj.cloud.normals
    assert any("a partial view; contacts go on the seen surface only" in w for w in obj.warnings)
    whole = parts_from_segmentation(obj, Segmentation(np.zeros(obj.face_count, dtype=np.int64), "whole"))[0]
    points, _, faces = sample_surface(obj, whole, 2000, np.random.default_rng(0))
    assert not obj.cloud.unseen_faces[faces].any()
    spacing = np.median(cKDTree(seen).query(seen, k=2)[0][:, 1])
    distance = cKDTree(seen).query(points)[0]  # a face is seen when its centre is within 3 spacings
    assert distance.max() < 5 * spacing and np.median(distance) < 2 * spacing
    far = cKDTree(seen).query(obj.mesh.triangles_center[obj.cloud.unseen_faces])[0]
    assert far.min() > 3 * spacing  # the control: what was left out is far from every input point


@pytest.mark.parametrize(
    "content, message",
    [
        (np.zeros((50, 3)), "50 usable points: a surface needs at least 100"),
        (np.zeros((200, 4)), r"needs N×3 or N×6 values \(x y z \[nx ny nz\]\), got shape \(200, 4\)"),
        (np.hstack([np.random.default_rng(0).random((200, 3)), np.zeros((200, 3))]), "200 normals have zero length"),
    ],
)
def test_unusable_clouds_are_one_line_errors_naming_the_file(tmp_path, content, message):
    path = tmp_path / "bad.npy"
    np.save(path, content)
    with pytest.raises(MeshError, match=message) as err:
        load_object(path)
    assert str(path) in str(err.value) and "\n" not in str(err.value)


def test_points_with_nan_are_left_out_with_a_warning(sampled, tmp_path):
    _, points, _ = sampled
    holey = points.copy()
    holey[::10] = np.nan  # a depth camera writes NaN where it saw nothing
    np.save(tmp_path / "holey.npy", holey)
    obj = load_object(tmp_path / "holey.npy")
    assert obj.cloud.dropped == POINTS // 10 and len(obj.cloud.point_faces) == POINTS - POINTS // 10
    assert any("600 points with NaN or infinite coordinates left out" in w for w in obj.warnings)


def test_a_compressed_pcd_is_refused_with_advice(tmp_path):
    path = tmp_path / "packed.pcd"
    path.write_bytes(
        b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA binary_compressed\n"
    )
    with pytest.raises(MeshError, match="PCD data 'binary_compressed' is not supported"):
        load_object(path)


def test_a_graspit_world_of_a_cloud_names_its_reconstructed_surface(cloud_files, tmp_path):
    out = tmp_path / "dlr"
    run = subprocess.run(
        [GBC, "grasp", str(cloud_files / "points.npy"), "--hand", "dlr", "--grasps", "1", "-o", str(out)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert run.returncode == 0, run.stderr
    world = tmp_path / "world.xml"
    run = subprocess.run(
        [GBC, "export", str(out / "grasp.json"), "--format", "graspit", "-o", str(world)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert run.returncode == 0, run.stderr
    surface = tmp_path / "world.object.ply"
    assert f"<filename>{surface}</filename>" in world.read_text()
    obj = load_object(cloud_files / "points.npy")
    written = trimesh.load(surface, process=False)
    assert np.allclose(written.extents, 1000.0 * obj.mesh.extents, rtol=1e-4)  # GraspIt!'s millimetres


def test_the_same_cloud_gives_the_same_surface(partial_view):
    path, _ = partial_view
    a, b = load_object(path), load_object(path)
    assert (a.mesh.faces == b.mesh.faces).all() and (a.mesh.vertices == b.mesh.vertices).all()
    assert (a.cloud.unseen_faces == b.cloud.unseen_faces).all()


@pytest.fixture(scope="module")
def scanned_mug_clouds(tmp_path_factory):
    """20,000 points with 0.5 mm noise on the real YCB mug scan: an XYZ file without normals and a
    PLY with the scan's normals, and the scan itself (in metres) as the truth."""
    from conftest import shared_path

    truth = load_object(shared_path("data", "objects", "ycb_025_mug.ply"), bodies="all").mesh
    points, faces = trimesh.sample.sample_surface(truth, 20000, seed=0)
    points = points + np.random.default_rng(0).normal(0.0, 0.0005, points.shape)
    d = tmp_path_factory.mktemp("scanned")
    np.savetxt(d / "mug.xyz", points)
    _write_ply(d / "mug.ply", points, truth.face_normals[faces])
    return truth, d


@pytest.mark.slow
@pytest.mark.parametrize("name", ["mug.xyz", "mug.ply"])
def test_a_hand_grasp_on_a_scanned_cloud_touches_the_true_surface(scanned_mug_clouds, tmp_path, name):
    truth, d = scanned_mug_clouds
    run = subprocess.run(
        [GBC, "grasp", str(d / name), "--hand", "dlr", "--seed", "0", "-o", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert run.returncode == 0, run.stderr
    hand = json.loads((tmp_path / "grasp.json").read_text())["hand"]
    assert hand["success"] and hand["force_closure"] and hand["epsilon"] > 0
    contacts = np.array([c["point"] for c in hand["contacts"]])
    _, distance, _ = trimesh.proximity.closest_point(truth, contacts)
    assert distance.max() < 0.003  # measured: 0.45 mm


@pytest.mark.slow
def test_a_hand_grasp_on_a_scanned_cloud_from_python(scanned_mug_clouds):
    import gbc_framework

    _, d = scanned_mug_clouds
    found = gbc_framework.grasp(d / "mug.xyz", hand="dlr", grasps=1, seed=0)
    assert found.success and found.hand_grasps[0].force_closure
