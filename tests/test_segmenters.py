"""Segmenters `curvature` and `spectral`: parts at concavities, robustness, and the benchmark target."""

from __future__ import annotations

import json

import numpy as np
import pytest
import trimesh
from conftest import shared_path

from gbc_framework.config import build_config
from gbc_framework.errors import ConfigError
from gbc_framework.evaluation import MeshGeometry, score_against_humans
from gbc_framework.examples import make_example
from gbc_framework.meshio import load_object, object_from_mesh
from gbc_framework.output import read_seg
from gbc_framework.stages import RunContext
from gbc_plugins.segmenters.curvature import CurvatureParams, CurvatureSegmenter
from gbc_plugins.segmenters.spectral import SpectralParams, SpectralSegmenter


def _ctx():
    return RunContext(0, np.random.default_rng(0), "segmenter")


def _segment(obj, cls=CurvatureSegmenter, params=None):
    seg = (cls or CurvatureSegmenter)(params or (CurvatureParams() if cls is CurvatureSegmenter else SpectralParams()))
    return seg.segment(obj, _ctx())


def _one_region_per_label(obj, labels):
    from gbc_framework.evaluation import split_components

    return len(np.unique(split_components(labels, MeshGeometry.of(obj.mesh)))) == len(np.unique(labels))


@pytest.mark.parametrize("name,parts", [("mug", 2), ("hammer", 2), ("wine_glass", 3)])
def test_generated_objects_split_at_their_junctions(name, parts):
    obj = object_from_mesh(make_example(name), name)
    seg = _segment(obj)
    assert seg.part_count == parts
    assert seg.face_labels.shape == (obj.face_count,)
    assert _one_region_per_label(obj, seg.face_labels)


def test_mug_handle_is_its_own_part():
    obj = object_from_mesh(make_example("mug"), "mug")
    labels = _segment(obj).face_labels
    x = obj.mesh.triangles_center[:, 0]
    handle, body = x > 0.045, x < 0.035  # the body's radius is 0.04 m
    area = obj.mesh.area_faces
    assert len(np.unique(labels[handle])) == 1
    assert area[body & (labels != labels[handle][0])].sum() > 0.95 * area[body].sum()


def _bucket_with_wire_handle() -> trimesh.Trimesh:
    """A 24 cm bucket whose 4 mm wire handle is 1.6 % of the surface (below ``min_part_fraction``)."""
    body = trimesh.creation.cylinder(0.12, 0.25, sections=96)
    wire = trimesh.creation.torus(0.115, 0.002, major_sections=128, minor_sections=16)
    wire.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))
    wire.apply_translation([0, 0, 0.125])  # its lower half lies inside the body
    return trimesh.boolean.union([body, wire], engine="manifold")


def test_thin_long_handle_below_the_area_threshold_is_kept_and_compact_knobs_are_not():
    obj = object_from_mesh(_bucket_with_wire_handle(), "bucket")
    labels = _segment(obj).face_labels
    area, z = obj.mesh.area_faces, obj.mesh.triangles_center[:, 2]
    handle = z > 0.17
    assert len(np.unique(labels[handle])) == 1
    part = labels == labels[handle][0]
    assert 0.01 < area[part].sum() / area.sum() < 0.02 and area[part & (z < 0.12)].sum() < 0.1 * area[part].sum()
    assert (
        _segment(obj, params=CurvatureParams(small_part_crease=1000.0, smoothed_retry=0)).part_count == 1
    )  # without the rule it is absorbed (and without the retry, which would segment the whole again)

    box, knob = trimesh.creation.box(extents=[0.2, 0.2, 0.2]), trimesh.creation.cylinder(0.012, 0.03, sections=48)
    knob.apply_translation([0.05, 0.05, 0.11])
    knobbed = object_from_mesh(trimesh.boolean.union([box, knob], engine="manifold"), "box-with-knob")
    assert _segment(knobbed).part_count == 2  # a 2.4 cm knob spans 11 % of the box's diagonal: kept
    assert (
        _segment(knobbed, params=CurvatureParams(min_part_span=0.2, smoothed_retry=0)).part_count == 1
    )  # not "long" at 20 %


@pytest.mark.parametrize(
    "mesh",
    [
        trimesh.creation.box(extents=[0.1, 0.06, 0.04]),
        trimesh.creation.icosphere(3, 0.05),
        trimesh.creation.cylinder(0.02, 0.15, sections=64),
    ],
)
def test_shapes_without_concavity_are_one_part(mesh):
    assert _segment(object_from_mesh(mesh, "convex.stl")).part_count == 1


def test_disconnected_pieces_and_open_surfaces():
    a = trimesh.creation.icosphere(3, 0.05)
    b = trimesh.creation.icosphere(3, 0.03)
    b.apply_translation([0.2, 0, 0])
    both = trimesh.util.concatenate([a, b])
    seg = _segment(object_from_mesh(both, "two.stl", bodies="all"))
    assert seg.part_count == 2
    opened = trimesh.Trimesh(a.vertices, a.faces[a.triangles_center[:, 2] < 0.03], process=False)
    assert _segment(object_from_mesh(opened, "open.stl")).part_count == 1


def test_degenerate_duplicate_isolated_and_non_manifold_input_does_not_crash():
    mug = make_example("mug")
    v = np.vstack([mug.vertices, mug.vertices[:5], [[1.0, 1.0, 1.0]]])  # duplicate and isolated vertices
    f = np.vstack([mug.faces, [[0, 0, 1]], [[0, 1, len(mug.vertices)]], mug.faces[:3]])  # degenerate, duplicate faces
    fin = trimesh.Trimesh(
        mug.vertices[[0, 1]].tolist() + [[0.0, 0.0, 0.2]], [[0, 1, 2]], process=False
    )  # a fin: non-manifold edge
    f = np.vstack([f, fin.faces + len(v)])
    v = np.vstack([v, fin.vertices])
    obj = object_from_mesh(trimesh.Trimesh(v, f, process=False), "messy.ply")
    seg = _segment(obj)
    assert seg.face_labels.shape == (obj.face_count,) and seg.part_count >= 1


@pytest.mark.parametrize(
    "params", [{"ring_radius": 0}, {"merge_threshold": -1}, {"min_part_fraction": 0.7}, {"typo": 1}]
)
def test_out_of_range_parameters_are_rejected(params, manager):
    with pytest.raises(ConfigError) as info:
        build_config({"stages": {"segmenter": {"plugin": "curvature", "params": params}}}, manager)
    assert f"stages.segmenter.params.{next(iter(params))}" in str(info.value)


def test_spectral_segmenter_finds_the_mug_handle_and_is_deterministic():
    obj = object_from_mesh(make_example("mug"), "mug")
    a = _segment(obj, SpectralSegmenter).face_labels
    b = _segment(obj, SpectralSegmenter).face_labels
    assert np.array_equal(a, b) and len(np.unique(a)) >= 2
    assert _one_region_per_label(obj, a)


def _axial_pieces(mesh: trimesh.Trimesh, cuts: int) -> np.ndarray:
    """Labels cutting a mesh into ``cuts`` + 1 slabs along z (connected pieces of a straight part)."""
    z = mesh.triangles_center[:, 2]
    return np.digitize(z, np.linspace(z.min(), z.max(), cuts + 2)[1:-1])


def test_fit_merge_joins_pieces_of_one_shaft_and_keeps_a_neck_and_a_handle_apart():
    from gbc_plugins.segmenters.curvature_fields import object_radius
    from gbc_plugins.segmenters.fit_merge import merge_by_fit

    shaft = trimesh.creation.cylinder(0.004, 0.12, sections=48)
    shaft = trimesh.Trimesh(*trimesh.remesh.subdivide_to_size(shaft.vertices, shaft.faces, 0.004))
    tol = CurvatureParams().fit_merge  # the default tolerance, a fraction of the radius
    labels, merges = merge_by_fit(shaft, _axial_pieces(shaft, 3), tol * object_radius(shaft), 1.5)
    assert merges == 3 and labels.max() == 0

    body = trimesh.creation.cylinder(0.035, 0.16, sections=64)
    neck = trimesh.creation.cylinder(0.012, 0.05, sections=64)
    neck.apply_translation([0, 0, 0.1])
    bottle = trimesh.boolean.union([body, neck], engine="manifold")
    bottle = trimesh.Trimesh(*trimesh.remesh.subdivide_to_size(bottle.vertices, bottle.faces, 0.006))
    two = (bottle.triangles_center[:, 2] > 0.0801).astype(np.int64)
    labels, merges = merge_by_fit(bottle, two, tol * object_radius(bottle), 1.5)
    assert merges == 0 and np.array_equal(labels, two)

    mug = object_from_mesh(make_example("mug"), "mug")
    plain = _segment(mug, params=CurvatureParams(fit_merge=0)).face_labels
    checked = _segment(mug)
    assert np.array_equal(checked.face_labels, plain) and checked.info["fit_merges"] == 0


def _fluted_screwdriver() -> tuple[trimesh.Trimesh, np.ndarray]:
    """A fluted handle (8 flutes, ±10 % of its radius) with a thin shaft on top, and labels: 0 the
    handle, 1 a side patch of the handle, 2 the shaft."""
    handle = trimesh.creation.cylinder(0.016, 0.09, sections=96)
    handle = trimesh.Trimesh(*trimesh.remesh.subdivide_to_size(handle.vertices, handle.faces, 0.003))
    theta = np.arctan2(handle.vertices[:, 1], handle.vertices[:, 0])
    handle.vertices[:, :2] *= (1.0 + 0.1 * np.cos(8.0 * theta))[:, None]
    shaft = trimesh.creation.cylinder(0.003, 0.08, sections=32)
    shaft.apply_translation([0, 0, 0.083])
    tool = trimesh.boolean.union([handle, shaft], engine="manifold")
    tool = trimesh.Trimesh(*trimesh.remesh.subdivide_to_size(tool.vertices, tool.faces, 0.003))
    c = tool.triangles_center
    labels = np.where(c[:, 2] > 0.0451, 2, 0)
    side = (
        (labels == 0)
        & (np.abs(c[:, 2]) < 0.02)
        & (np.abs(np.arctan2(c[:, 1], c[:, 0])) < 0.7)
        & (np.hypot(c[:, 0], c[:, 1]) > 0.012)
    )
    labels[side] = 1
    return tool, labels


def test_fit_merge_lets_a_fluted_handle_absorb_its_side_patch_but_not_its_shaft():
    """The handle alone is fitted worse than the tolerance (its flutes); a patch cut from its side is
    absorbed, since the union is fitted no worse than the handle, while the shaft stays apart."""
    from gbc_plugins.segmenters.curvature_fields import object_radius
    from gbc_plugins.segmenters.fit_merge import ABSORB_LIMIT, FIT_CHECK_OPTIONS, fit_distance, merge_by_fit

    tool, labels = _fluted_screwdriver()
    tolerance = CurvatureParams().fit_merge * object_radius(tool)
    handle_fit = fit_distance(tool, np.flatnonzero(labels == 0), FIT_CHECK_OPTIONS)
    assert tolerance < handle_fit < ABSORB_LIMIT * tolerance  # the case the absorb rule is for
    merged, merges = merge_by_fit(tool, labels, tolerance, 1.5)
    assert merges == 1 and merged.max() == 1
    assert np.unique(merged[labels < 2]).size == 1 and np.unique(merged[labels == 2]).size == 1
    assert merged[labels == 2][0] != merged[labels == 0][0]


@pytest.mark.slow
@pytest.mark.parametrize("params", [{}, {"fit_merge": 0}], ids=["default", "no-fit-check"])
def test_curvature_segmenter_meets_the_benchmark_target(params):
    """Mean Rand error ≤ 0.18 on the shared benchmark meshes, no category above 0.25; the default
    fit check (benchmarks/RESULTS.md: 0.132 without it, 0.127 with it) keeps it at most 0.13."""
    root = shared_path("data", "psb")
    ref = json.loads((root / "reference_scores.json").read_text())
    per_cat: dict[str, list[float]] = {}
    for mid, entry in ref.items():
        obj = load_object(root / "off" / f"{mid}.off")
        labels = _segment(obj, params=CurvatureParams(**params)).face_labels
        humans = [read_seg(p) for p in sorted((root / "seg" / mid).glob("*.seg"))]
        per_cat.setdefault(entry["category"], []).append(
            score_against_humans(labels, humans, MeshGeometry.of(obj.mesh))["RI"]
        )
    scores = [s for v in per_cat.values() for s in v]
    assert np.mean(scores) <= (0.13 if not params else 0.18)
    assert max(np.mean(v) for v in per_cat.values()) <= 0.25


def test_face_graph_of_a_manifold_mesh_is_trimeshs_and_non_manifold_edges_join_their_faces():
    from gbc_framework.surface import edge_adjacency

    sphere = trimesh.creation.icosphere(2)
    pairs, edges = edge_adjacency(sphere.faces)
    assert {tuple(p) for p in np.sort(pairs, axis=1)} == {tuple(p) for p in np.sort(sphere.face_adjacency, axis=1)}
    shared = np.sort(sphere.faces[pairs[:, 0]], axis=1)
    assert all(set(e) <= set(f) for e, f in zip(edges.tolist(), shared.tolist()))
    # three fins on one edge: trimesh sees no adjacency, the face graph chains all three
    fins = np.array([[0, 1, 2], [0, 1, 3], [0, 1, 4]])
    assert len(trimesh.Trimesh(np.random.default_rng(0).random((5, 3)), fins, process=False).face_adjacency) == 0
    assert len(edge_adjacency(fins)[0]) == 2


@pytest.mark.parametrize("base", [50, 3_000_000])
def test_row_ids_is_numpys_unique_over_rows(base):
    """One int64 key per row gives numpy's unique rows, first indices and inverse; a base whose key
    would overflow (3 million³ > 2⁶³) takes numpy's own path."""
    from gbc_framework.surface import row_ids

    rows = np.random.default_rng(0).integers(0, 50, size=(2000, 3)) * (base // 50)
    expected = np.unique(rows, axis=0, return_index=True, return_inverse=True)
    got = row_ids(rows, base)
    for a, b in zip(expected, got):
        np.testing.assert_array_equal(a.reshape(b.shape), b)


def test_a_double_sided_cad_mesh_segments_like_its_single_sided_surface():
    """Every face repeated with the other winding (as PartNet exports are): trimesh's face graph has
    no edge left, so without the duplicate-free surface each face was a part of its own."""
    mug = make_example("mug")
    double = trimesh.Trimesh(mug.vertices, np.vstack([mug.faces, mug.faces[:, ::-1]]), process=False)
    single_obj, double_obj = object_from_mesh(mug, "mug.ply"), object_from_mesh(double, "double.ply")
    assert any("repeat another face" in w for w in double_obj.warnings)
    single, twice = _segment(single_obj), _segment(double_obj)
    assert twice.part_count == single.part_count == 2
    n = len(mug.faces)
    np.testing.assert_array_equal(twice.face_labels[:n], twice.face_labels[n:])  # a copy takes its face's label
    np.testing.assert_array_equal(twice.face_labels[:n], single.face_labels)


def test_the_fit_check_fits_sparse_clean_pieces_as_they_are():
    """A clean CAD box of 290 vertices looks noisy to the local-quadric noise estimate (its edges);
    fitted to smoothed points it misses its own vertices by several mm and its halves stay apart.
    The fit check smooths only segments of 1,000 points or more, so the halves are one part."""
    from gbc_plugins.primitives.sq_fit import FitOptions, fit_superquadric
    from gbc_plugins.primitives.superquadric import face_points
    from gbc_plugins.segmenters.curvature_fields import object_radius
    from gbc_plugins.segmenters.fit_merge import FIT_CHECK_OPTIONS, SMOOTHED_MIN_POINTS, fit_distance, merge_by_fit

    box = trimesh.creation.box((0.02, 0.03, 0.12)).subdivide().subdivide()
    every = np.arange(len(box.faces))
    pts = face_points(box, every, 2000, np.random.default_rng(0))
    assert len(pts) < SMOOTHED_MIN_POINTS
    assert fit_superquadric(pts, FitOptions(deformable=False), np.random.default_rng(0)).margins["smoothed"] == 1.0
    assert fit_superquadric(pts, FIT_CHECK_OPTIONS, np.random.default_rng(0)).margins["smoothed"] == 0.0
    assert fit_distance(box, every, FIT_CHECK_OPTIONS) < 1e-3
    assert fit_distance(box, every, FitOptions(deformable=False)) > 5e-3

    halves = (box.triangles_center[:, 2] > 0).astype(np.int64)
    tolerance = CurvatureParams().fit_merge * object_radius(box)
    merged, merges = merge_by_fit(box, halves, tolerance, CurvatureParams().fit_merge_ratio)
    assert merges == 1 and merged.max() == 0
    kept, none = merge_by_fit(box, halves, tolerance, CurvatureParams().fit_merge_ratio, FitOptions(deformable=False))
    assert none == 0 and kept.max() == 1


def test_a_noisy_mesh_that_comes_out_whole_is_segmented_again_smoothed():
    """Vertex noise of 0.1 % of the diagonal on a finely meshed wine glass bends every edge: no crease
    stands out and the glass comes out whole. Segmented again after Taubin smoothing, its bowl and
    foot come apart; a convex shape stays whole either way (test_shapes_without_concavity_are_one_part)."""
    glass = make_example("wine_glass")
    glass = trimesh.Trimesh(*trimesh.remesh.subdivide_to_size(glass.vertices, glass.faces, 0.004))
    sigma = 0.001 * np.linalg.norm(np.ptp(glass.vertices, axis=0))
    noisy = np.random.default_rng(0).normal(scale=sigma, size=glass.vertices.shape)
    obj = object_from_mesh(trimesh.Trimesh(glass.vertices + noisy, glass.faces, process=False), "noisy-glass")
    assert _segment(obj, params=CurvatureParams(smoothed_retry=0)).part_count == 1  # the case the retry is for
    seg = _segment(obj)
    assert seg.part_count >= 3 and seg.info["smoothed_passes"] == CurvatureParams().smoothed_retry
    z = obj.mesh.triangles_center[:, 2]
    bowl, foot = np.bincount(seg.face_labels[z > 0.15]).argmax(), np.bincount(seg.face_labels[z < 0.005]).argmax()
    assert bowl != foot and _one_region_per_label(obj, seg.face_labels)


@pytest.mark.parametrize("name", ["ag_bottle_244894af", "ag_scissors_7269bfab"])
def test_a_turned_and_moved_object_is_segmented_as_it_was(name):
    """The same CAD model in another frame gets the same parts. Both once came out otherwise: the
    bottle's flat faces had Gaussian curvatures whose sign was rounding, and the scissors' finger
    loop was measured with a box along the file's axes."""
    from scipy.spatial.transform import Rotation

    mesh = trimesh.load(shared_path("data", "objects2", f"{name}.ply"), process=False)
    turn = Rotation.from_rotvec([1.1, 0.3, -2.0]).as_matrix()
    moved = trimesh.Trimesh(np.asarray(mesh.vertices) @ turn.T + [0.3, -0.7, 0.2], mesh.faces, process=False)
    labels = [
        o.labels_for_input(_segment(o).face_labels)
        for o in (object_from_mesh(mesh, name), object_from_mesh(moved, name))
    ]
    assert len(np.unique(labels[0])) > 1
    pairs = {(int(a), int(b)) for a, b in zip(*labels)}
    assert len(pairs) == len(np.unique(labels[0])) == len(np.unique(labels[1]))  # the same parts, renamed at most
