"""Mesh input: formats, face order, and one-line errors for bad input."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from gbc_framework.errors import MeshError
from gbc_framework.meshio import load_object, object_from_mesh


def test_stl_vertices_are_merged_and_faces_keep_file_order(tmp_path):
    box = trimesh.creation.box(extents=[0.1, 0.2, 0.3])
    path = tmp_path / "box.stl"
    box.export(path)
    raw = trimesh.load(path, process=False)
    obj = load_object(path)
    assert obj.face_count == len(raw.faces) == 12
    assert obj.vertex_count == 8  # STL stores 36 corners; merged for connectivity
    np.testing.assert_allclose(obj.mesh.triangles_center, raw.triangles_center, atol=1e-7)
    assert obj.watertight
    np.testing.assert_allclose(obj.center_of_mass, 0.0, atol=1e-9)
    assert obj.torque_scale == pytest.approx(np.linalg.norm([0.05, 0.1, 0.15]))


@pytest.mark.parametrize("suffix", [".obj", ".ply", ".off", ".glb"])
def test_every_supported_format_loads(tmp_path, suffix, mug_path):
    mesh = trimesh.load(mug_path, process=False)
    path = tmp_path / f"mug{suffix}"
    mesh.export(path)
    obj = load_object(path)
    assert obj.face_count == len(mesh.faces)
    assert obj.watertight


def test_scene_with_two_meshes_is_merged_in_order(tmp_path):
    a = trimesh.creation.box(extents=[0.1, 0.1, 0.1])
    b = trimesh.creation.icosphere(radius=0.05)
    b.apply_translation([0.3, 0, 0])
    scene = trimesh.Scene([a, b])
    path = tmp_path / "scene.glb"
    scene.export(path)
    obj = load_object(path, bodies="all")
    assert obj.face_count == len(a.faces) + len(b.faces)
    assert any("2 separate bodies" in w and "centre of mass may lie between them" in w for w in obj.warnings)


def test_separate_bodies_grasp_the_largest_and_say_so(tmp_path):
    a = trimesh.creation.box(extents=[0.1, 0.1, 0.1])
    b = trimesh.creation.icosphere(radius=0.03)
    b.apply_translation([0.3, 0, 0])
    path = tmp_path / "scene.glb"
    trimesh.Scene([b, a]).export(path)
    obj = load_object(path)
    assert obj.face_count == len(a.faces) and obj.input_face_count == len(a.faces) + len(b.faces)
    np.testing.assert_allclose(obj.center_of_mass, 0.0, atol=1e-12)  # the box's, not a point between the two
    (warning,) = [w for w in obj.warnings if "separate bodies" in w]
    assert f"the largest ({len(a.faces)} faces) is the object" in warning
    full = obj.labels_for_input(np.arange(obj.face_count))
    assert (full == -1).sum() == len(b.faces) and (full[obj.input_faces] == np.arange(len(a.faces))).all()
    np.testing.assert_array_equal(obj.labels_from_input(full), np.arange(obj.face_count))


def test_touching_pieces_are_one_body():
    cup = trimesh.creation.box(extents=[0.1, 0.1, 0.1])
    handle = trimesh.creation.box(extents=[0.02, 0.02, 0.06])
    handle.apply_translation([0.06, 0, 0])  # a separate piece, set against the side
    obj = object_from_mesh(trimesh.util.concatenate([cup, handle]), "cup.stl")
    assert obj.face_count == 24 and obj.input_faces is None and not any("bodies" in w for w in obj.warnings)


def test_inconsistent_winding_is_repaired_and_said():
    box = trimesh.creation.box(extents=[0.05, 0.06, 0.15])
    faces = box.faces.copy()
    faces[:6] = faces[:6, ::-1]
    obj = object_from_mesh(trimesh.Trimesh(box.vertices, faces, process=False), "box.ply")
    assert obj.watertight and obj.mesh.volume > 0
    outward = np.einsum("ij,ij->i", obj.mesh.face_normals, obj.mesh.triangles_center - obj.center_of_mass)
    assert (outward > 0).all()
    assert any("6 of 12 faces were wound" in w and "winding repaired" in w for w in obj.warnings)
    assert not any("not watertight" in w for w in obj.warnings)


def test_inverted_mesh_gets_outward_normals():
    box = trimesh.creation.box(extents=[0.1, 0.1, 0.1])
    box.invert()
    obj = object_from_mesh(box, "inverted.stl")
    assert obj.mesh.volume > 0
    outward = np.einsum("ij,ij->i", obj.mesh.face_normals, obj.mesh.triangles_center - obj.center_of_mass)
    assert (outward > 0).all()


def test_open_surface_is_accepted_with_a_warning():
    box = trimesh.creation.box(extents=[0.1, 0.1, 0.1])
    open_box = trimesh.Trimesh(box.vertices, box.faces[2:], process=False)
    obj = object_from_mesh(open_box, "open.stl")
    assert not obj.watertight
    assert any("not watertight" in w for w in obj.warnings)


def test_a_mesh_in_millimetres_is_refused_with_advice_unless_its_unit_is_given():
    box = trimesh.creation.box(extents=[100.0, 50.0, 20.0])  # a 100 mm box
    with pytest.raises(MeshError, match=r"mm.stl: .*probably in millimetres; give --units mm"):
        object_from_mesh(box, "mm.stl")
    obj = object_from_mesh(box, "mm.stl", units="mm")
    assert obj.units == "mm" and obj.diagonal == pytest.approx(np.linalg.norm([0.1, 0.05, 0.02]))
    assert any("scaled by 0.001 to metres" in w for w in obj.warnings)
    big = object_from_mesh(box, "mm.stl", units="m")  # the user says metres: taken as it is, with a warning
    assert big.diagonal > 100 and any("GBC expects metres" in w for w in big.warnings)
    assert object_from_mesh(box, "cm.stl", units="cm").diagonal == pytest.approx(10 * obj.diagonal)


def test_a_unit_the_file_declares_is_honoured(tmp_path):
    box = trimesh.creation.box(extents=[100.0, 50.0, 20.0])
    box.units = "millimeters"
    path = tmp_path / "declared.glb"
    box.export(path)
    obj = load_object(path)
    assert obj.diagonal == pytest.approx(np.linalg.norm([0.1, 0.05, 0.02]))
    assert obj.units == "millimeters" and any("declares units" in w for w in obj.warnings)
    assert load_object(path, units="m").diagonal > 100  # an explicit unit wins


def test_units_from_the_command_line(tmp_path):
    from test_cli import gbc

    box = trimesh.creation.box(extents=[100.0, 50.0, 20.0])
    box.export(tmp_path / "mm.ply")
    refused = gbc("segment", str(tmp_path / "mm.ply"), "-o", str(tmp_path / "a.seg"))
    assert refused.returncode == 2 and "--units mm" in refused.stderr
    done = gbc("segment", str(tmp_path / "mm.ply"), "--units", "mm", "-o", str(tmp_path / "a.seg"))
    assert done.returncode == 0, done.stderr


def _write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return p


@pytest.mark.parametrize(
    "name,content,message",
    [
        ("empty.ply", "", "empty file"),
        ("cloud.off", "OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n", "no faces"),
        ("nan.off", "OFF\n3 1 0\n0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n", "NaN"),
        ("flat.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n2 0 0\n3 0 1 2\n", "degenerate"),
        ("point.off", "OFF\n3 1 0\n0 0 0\n0 0 0\n0 0 0\n3 0 1 2\n", "zero size"),
        ("mesh.xyz", "0 0 0\n", "1 usable points: a surface needs at least 100"),
        ("mesh.dae", "0 0 0\n", "unsupported format '.dae'; meshes: .obj"),
        ("garbage.ply", "this is not a ply file\n", "cannot read"),
    ],
)
def test_bad_files_give_one_line_errors_naming_the_file(tmp_path, name, content, message):
    path = _write(tmp_path, name, content)
    with pytest.raises(MeshError) as info:
        load_object(path)
    text = str(info.value)
    assert str(path) in text and message in text and "\n" not in text


def test_missing_file(tmp_path):
    with pytest.raises(MeshError, match="file not found"):
        load_object(tmp_path / "nope.ply")


def test_too_many_faces_is_rejected(mug_path):
    with pytest.raises(MeshError, match="too large"):
        load_object(mug_path, max_faces=100)


def test_out_of_range_face_index_is_rejected():
    mesh = trimesh.Trimesh(np.eye(3), np.array([[0, 1, 5]]), process=False, validate=False)
    with pytest.raises(MeshError, match="does not exist"):
        object_from_mesh(mesh, "bad.off")
