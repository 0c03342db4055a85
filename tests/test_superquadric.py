"""Superquadric geometry (Barr deformations), fitting and 7-class classification."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from scipy.spatial.transform import Rotation

from gbc_framework.config import build_config
from gbc_framework.manager import PluginManager
from gbc_framework.meshio import object_from_mesh
from gbc_framework.parts import parts_from_segmentation
from gbc_framework.pipeline import Pipeline
from gbc_framework.records import PRIMITIVE_KINDS, Segmentation
from gbc_framework.stages import RunContext
from gbc_framework.superquadric import (
    bend,
    canonical_surface,
    from_canonical,
    inside_outside,
    rotation_matrices,
    rotation_vector,
    superquadric_mesh,
    taper,
    to_canonical,
    unbend,
    untaper,
)
from gbc_plugins.primitives.sq_fit import FitOptions, fit_superquadric, model_chamfer
from gbc_plugins.primitives.sq_synthetic import random_model, synthetic_points
from gbc_plugins.primitives.superquadric import SuperquadricFitter, SuperquadricParams


def _params(k=6.0, alpha=0.7, kx=0.3, ky=-0.5):
    return np.array([0.02, 0.03, 0.08, 0.4, 0.8, kx, ky, k, alpha, 0.1, -0.2, 0.3, 0.3, -0.2, 1.0])


@pytest.mark.parametrize("k", [0.0, 1e-7, 0.5, 6.0, 15.0])
def test_forward_then_inverse_is_identity(k):
    rng = np.random.default_rng(int(k * 10))
    p = _params(k=k)
    pts = rng.uniform(-1, 1, (2000, 3)) * [0.03, 0.03, 0.09]
    if k > 0:  # the bend is one-to-one on the side of the centre of curvature, within half a turn
        r = pts[:, 0] * np.cos(p[8]) + pts[:, 1] * np.sin(p[8])
        pts = pts[(r * k < 0.9) & (np.abs(pts[:, 2] * k) < 3.0)]
    np.testing.assert_allclose(untaper(taper(pts, p), p), pts, atol=1e-12)
    np.testing.assert_allclose(unbend(bend(pts, p), p), pts, atol=1e-9)
    np.testing.assert_allclose(to_canonical(from_canonical(pts, p), p), pts, atol=1e-9)


def test_the_fold_of_a_bend_has_no_answer_and_raises_no_floating_point_error():
    # on the bending line past the centre of curvature (z = 0, u > 1/k) a point is half a turn up and
    # down the axis at once: NaN, without the 0/0 the catalogue's symmetric meshes used to warn of
    k = 8.0
    p = _params(k=k, alpha=0.0, kx=0.0, ky=0.0)
    fold = np.array([[0.2, 0.0, 0.0], [0.2, 0.01, 0.0], [0.3, -0.02, 1e-12]])
    beside = np.array([[0.2, 0.0, 1e-3], [0.13, 0.0, -0.001], [0.05, 0.01, 0.02]])
    with np.errstate(all="raise"):
        assert np.isnan(unbend(fold, p)[:, 0]).all()
        flat = unbend(beside, p)
    np.testing.assert_allclose(bend(flat, p), beside, atol=1e-9)
    assert flat[0, 2] == pytest.approx(np.arctan2(1e-3, -0.075) / k)  # nearly half a turn up


def test_a_bent_start_with_a_point_on_its_fold_is_passed_over_not_the_whole_fit():
    # least_squares refuses a start whose residuals are not finite; that used to fail the part's fit
    from gbc_plugins.primitives.sq_fit import BENT, _solve

    p0 = np.array([0.02, 0.02, 0.1, 0.5, 0.5, 0.0, 0.0, 8.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    rng = np.random.default_rng(0)
    pts = np.vstack([rng.normal(0.0, 0.02, (50, 3)), [[0.2, 0.0, 0.0]]])  # the last on the fold
    params, error = _solve(p0, BENT, pts, FitOptions())
    assert error == float("inf") and np.isfinite(params).all()


def test_bending_angle_is_curvature_times_height():
    # a point on the axis at height z ends on the circle of radius 1/k, at angle γ = k·z
    k, z = 4.0, 0.1
    p = _params(k=k, alpha=0.0, kx=0.0, ky=0.0)
    out = bend(np.array([[0.0, 0.0, z]]), p)[0]
    assert out[0] == pytest.approx((1 - np.cos(k * z)) / k)
    assert out[2] == pytest.approx(np.sin(k * z) / k)
    assert np.hypot(1 / k - out[0], out[2]) == pytest.approx(1 / k)


def test_surface_points_have_f_equal_one_and_the_mesh_is_closed():
    p = _params()
    verts, _ = canonical_surface(p)
    np.testing.assert_allclose(inside_outside(to_canonical(from_canonical(verts, p), p), p), 1.0, atol=1e-9)
    mesh = superquadric_mesh(p)
    assert mesh.is_watertight and mesh.volume > 0
    box = superquadric_mesh(np.array([0.02, 0.03, 0.08, 0.1, 0.1] + [0.0] * 10))
    assert box.volume == pytest.approx(8 * 0.02 * 0.03 * 0.08, rel=0.03)


@pytest.mark.parametrize("e1", [0.1, 0.3, 1.0])
def test_long_boxy_and_bent_models_are_sampled_along_their_whole_length(e1):
    """A handle-like bent box: the mesh follows the arc (no face spans the bend as a chord)."""
    p = np.array([0.004, 0.006, 0.05, e1, 0.3] + [0.0] * 10)
    verts, _ = canonical_surface(p, 40, 64)
    z = np.unique(np.round(verts[:, 2], 12))
    assert np.diff(z).max() < 0.25 * 0.05  # no gap along the long side
    p[7] = 1.5 / 0.05  # bend k: 1.5 rad over the half-length
    mesh = superquadric_mesh(p, 40, 64)
    assert mesh.edges_unique_length.max() < 0.01
    middle = mesh.vertices[np.abs(mesh.vertices[:, 1]) < 0.002]  # the arc's crown lies on the bend circle
    assert len(middle) and np.abs(np.hypot(middle[:, 0] - 1 / p[7], middle[:, 2]) - 1 / p[7]).max() < 0.007


def test_rotation_matrices_match_scipy():
    r = np.random.default_rng(0).normal(size=(20, 3))
    np.testing.assert_allclose(rotation_matrices(r), Rotation.from_rotvec(r).as_matrix(), atol=1e-12)


def test_rotation_vector_inverts_rotation_matrices_and_returns_a_fresh_array():
    """Conversions are remembered by the matrix: a repeated pose gives the same vector, and callers
    may change the array they get without changing what the next call returns."""
    r = np.random.default_rng(1).normal(size=(10, 3))
    r *= np.minimum(1.0, 3.0 / np.linalg.norm(r, axis=1))[:, None]  # angles below π: one answer
    for want, m in zip(r, rotation_matrices(r)):
        np.testing.assert_allclose(rotation_vector(m), want, atol=1e-10)
        got = rotation_vector(m)
        got[:] = 0.0
        np.testing.assert_allclose(rotation_vector(m), want, atol=1e-10)


@pytest.mark.parametrize("kind", PRIMITIVE_KINDS)
def test_each_class_is_recovered_from_clean_points(kind):
    rng = np.random.default_rng(PRIMITIVE_KINDS.index(kind))
    for _ in range(2):
        p = random_model(kind, rng)
        fit = fit_superquadric(synthetic_points(p, 2000, rng), FitOptions(), rng)
        assert fit.kind == kind, fit.margins
        assert model_chamfer(fit.params, p) < 0.02  # surface error / diagonal (suite median: 0.02 %)
        assert fit.margins["section_margin"] >= 0 and fit.margins["profile_margin"] >= 0


def test_a_clean_cylinder_gets_its_sizes():
    rng = np.random.default_rng(5)
    mesh = trimesh.creation.cylinder(radius=0.02, height=0.12, sections=96)
    pts = trimesh.sample.sample_surface_even(mesh, 3000, seed=1)[0]
    fit = fit_superquadric(pts, FitOptions(), rng)
    assert fit.kind == "cylinder"
    np.testing.assert_allclose(np.sort(fit.params[:3]), [0.02, 0.02, 0.06], rtol=0.05)


def test_noisy_and_partial_views_still_classify():
    rng = np.random.default_rng(9)
    hits = 0
    for kind in ("box", "cylinder", "bent_cylinder", "tapered_box"):
        p = random_model(kind, rng)
        fit = fit_superquadric(synthetic_points(p, 1500, rng, noise=0.01, visible=0.7), FitOptions(), rng)
        hits += fit.kind == kind
    assert hits >= 3


def test_rigid_model_never_reports_a_deformation():
    rng = np.random.default_rng(2)
    p = random_model("bent_cylinder", rng)
    fit = fit_superquadric(synthetic_points(p, 1500, rng), FitOptions(deformable=False), rng)
    assert fit.kind in ("box", "cylinder", "sphere")


def test_fits_stay_within_the_part_extent():
    rng = np.random.default_rng(4)
    pts = rng.normal(size=(800, 3)) * [0.01, 0.02, 0.05]  # a blob, not a superquadric
    fit = fit_superquadric(pts, FitOptions(), rng)
    diag = np.linalg.norm(pts.max(axis=0) - pts.min(axis=0))
    assert fit.params[:3].max() <= 0.6 * diag + 1e-9


@pytest.mark.parametrize(
    "points,message",
    [
        (np.zeros((5, 3)), "only 5 points"),
        (np.c_[np.random.default_rng(0).random((50, 2)), np.zeros(50)], "planar or collinear"),
        (np.full((50, 3), np.nan), "finite"),
    ],
)
def test_bad_point_sets_raise_clear_errors(points, message):
    with pytest.raises(ValueError, match=message):
        fit_superquadric(points, FitOptions(), np.random.default_rng(0))


def test_plugin_marks_unfittable_parts_unknown_and_goes_on(mug):
    flat = trimesh.creation.box(extents=[0.1, 0.1, 0.1]).subdivide().subdivide()
    flat = flat.submesh([np.flatnonzero(flat.triangles_center[:, 2] > 0.049)], append=True)  # the top face only
    flat.apply_translation([0.3, 0, 0])
    obj = object_from_mesh(
        trimesh.util.concatenate([trimesh.creation.box(extents=[0.04, 0.05, 0.1]), flat]), "mixed.stl", bodies="all"
    )
    labels = np.r_[np.zeros(12, dtype=int), np.ones(len(flat.faces), dtype=int)]
    parts = parts_from_segmentation(obj, Segmentation(labels, "test"))
    ctx = RunContext(0, np.random.default_rng(0), "primitives")
    prims = SuperquadricFitter(SuperquadricParams()).fit(obj, parts, ctx)
    assert prims[0].kind == "box" and prims[1].kind == "unknown"
    assert "planar" in prims[1].reason and any("no primitive" in w for w in ctx.warnings)


def test_primitive_record_samples_and_meshes_its_surface(mug):
    pm = PluginManager(autoload=False)
    result = Pipeline(build_config({"stages": {"segmenter": {"plugin": "whole"}}}, pm), pm).run(mug)
    prim = result.primitives[0]
    assert prim.kind in PRIMITIVE_KINDS and prim.method == "superquadric/deformable"
    pts, normals = prim.sample_surface(500)
    assert pts.shape == (500, 3) and np.allclose(np.linalg.norm(normals, axis=1), 1)
    assert prim.to_mesh().is_watertight
    np.testing.assert_allclose(prim.parameters()[:3], prim.sizes)
    assert prim.chamfer_rel < 0.05 and prim.fit_seconds > 0


@pytest.mark.parametrize("kind", PRIMITIVE_KINDS)
def test_a_deformed_fit_is_never_worse_than_its_rigid_start(kind):
    """Tapered and bent models contain the rigid one (K = 0, k = 0): their gains are never negative,
    on random parts of every class, clean or noisy, whole or partly seen."""
    rng = np.random.default_rng(PRIMITIVE_KINDS.index(kind))
    for noise, visible in ((0.0, 1.0), (0.02, 1.0), (0.01, 0.7)):
        pts = synthetic_points(random_model(kind, rng), 1500, rng, noise=noise, visible=visible)
        fit = fit_superquadric(pts, FitOptions(), rng)
        assert fit.margins["taper_gain"] >= 0.0 and fit.margins["bend_gain"] >= 0.0, (kind, noise, visible, fit.margins)


def test_renaming_an_axis_z_keeps_the_model():
    from gbc_plugins.primitives.sq_fit import axis_as_z

    rng = np.random.default_rng(3)
    for axis in (0, 1):
        p = np.zeros(15)
        p[:3] = [0.05, 0.02, 0.03]
        p[3] = p[4] = 0.7  # ε1 = ε2: the shape does not depend on which axis is z
        p[9:12] = rng.normal(0, 0.1, 3)
        p[12:15] = Rotation.random(random_state=axis).as_rotvec()
        q = axis_as_z(p, axis)
        assert q[2] == p[axis]
        pts = p[9:12] + rng.normal(0, 0.04, (200, 3))
        np.testing.assert_allclose(
            inside_outside(to_canonical(pts, q), q), inside_outside(to_canonical(pts, p), p), rtol=1e-9
        )


def test_a_mirrored_bend_bends_the_other_way_over_the_same_place():
    from gbc_plugins.primitives.sq_fit import mirrored_bend

    p = _params(k=8.0, alpha=0.7, kx=0.0, ky=0.0)
    q = mirrored_bend(p)
    ends_q = from_canonical(np.array([[0.0, 0.0, -p[2]], [0.0, 0.0, p[2]]]), q)
    apex_p = from_canonical(np.zeros((1, 3)), p)[0]
    direction = rotation_matrices(p[12:15]) @ np.array([np.cos(p[8]), np.sin(p[8]), 0.0])
    # the mirror's ends lie level with the original's apex along the bend direction, and back again
    np.testing.assert_allclose((ends_q - apex_p) @ direction, 0.0, atol=1e-12)
    back = mirrored_bend(q)
    np.testing.assert_allclose(np.cos(back[8]), np.cos(p[8]), atol=1e-12)
    np.testing.assert_allclose(back[9:12], p[9:12], atol=1e-12)


def _bent_box_mesh(semi: np.ndarray, half_arc: float, turn: float, rng: np.random.Generator) -> trimesh.Trimesh:
    """A box bent along z into a circular arc (our own bend, not the fitter's), turned and posed."""
    box = trimesh.creation.box(extents=2 * semi)
    box.apply_transform(trimesh.transformations.rotation_matrix(turn, [0, 0, 1]))
    v, f = trimesh.remesh.subdivide_to_size(box.vertices, box.faces, max_edge=float(semi.min()) / 3)
    r = semi[2] / half_arc
    phi, dist = v[:, 2] / r, r - v[:, 0]
    v = np.column_stack([r - dist * np.cos(phi), v[:, 1], dist * np.sin(phi)])
    mesh = trimesh.Trimesh(v, f)
    mesh.apply_transform(
        np.r_[
            np.c_[Rotation.random(random_state=rng.integers(2**31)).as_matrix(), rng.uniform(-0.2, 0.2, 3)],
            [[0, 0, 0, 1]],
        ]
    )
    return mesh


def test_thick_bent_boxes_come_out_bent():
    """Chunky bent boxes (cross-section as wide as half the length) are found bent, whichever way the
    bend plane is turned to the cross-section: the wrong-way minimum is escaped."""
    rng = np.random.default_rng(7)
    for semi, half_arc, turn in (
        ([0.028, 0.025, 0.047], 0.97, 2.84),
        ([0.029, 0.015, 0.031], 1.16, 1.55),
        ([0.027, 0.029, 0.047], 1.4, 1.64),
    ):
        mesh = _bent_box_mesh(np.array(semi), half_arc, turn, rng)
        obj = object_from_mesh(mesh, "bent.ply")
        parts = parts_from_segmentation(obj, Segmentation(np.zeros(len(mesh.faces), dtype=np.int64), "whole"))
        prim = SuperquadricFitter(SuperquadricParams()).fit(
            obj, parts, RunContext(0, np.random.default_rng(0), "primitives")
        )[0]
        assert prim.kind == "bent_box", (semi, half_arc, prim.kind, prim.margins)


def test_fit_points_carry_the_surface_area_they_stand_for():
    from gbc_plugins.primitives.superquadric import weighted_face_points

    mesh = trimesh.creation.box(extents=[0.04, 0.05, 0.1]).subdivide()
    for faces in (np.arange(len(mesh.faces)), np.arange(10)):  # many vertices; few (centroids added)
        pts, weights = weighted_face_points(mesh, faces, 5000, np.random.default_rng(0))
        assert len(pts) == len(weights) and (weights > 0).all()
        assert weights.sum() == pytest.approx(mesh.area_faces[faces].sum())


def test_denoise_min_points_keeps_sparse_parts_as_they_are():
    """A clean CAD box of 290 vertices looks noisy to the noise estimate; with ``denoise_min_points``
    above its count the plugin fits its real vertices, and the fit lies on them."""
    obj = object_from_mesh(trimesh.creation.box(extents=[0.02, 0.03, 0.12]).subdivide().subdivide(), "box.stl")
    parts = parts_from_segmentation(obj, Segmentation(np.zeros(len(obj.mesh.faces), dtype=int), "test"))
    fits = {}
    for minimum in (0, 1000):
        ctx = RunContext(0, np.random.default_rng(0), "primitives")
        fits[minimum] = SuperquadricFitter(SuperquadricParams(denoise_min_points=minimum)).fit(obj, parts, ctx)[0]
    assert fits[0].margins["smoothed"] == 1.0 and fits[1000].margins["smoothed"] == 0.0
    assert fits[1000].kind == "box" and fits[1000].chamfer_rel < 0.01 < fits[0].chamfer_rel


def test_overreach_is_how_far_a_semi_axis_reaches_past_the_points_on_each_side():
    from gbc_plugins.primitives.sq_cost import OVERREACH_SLACK, overreach

    can = np.array([[1.0, 0.0, 0.0], [-1.0, 0.5, 0.0], [0.0, -0.5, 2.0], [0.0, 0.0, -2.0]])
    model = np.zeros(15)
    model[:3] = [1.0, 0.5, 2.0]
    within = overreach(model, can)
    assert within.shape == (6,) and not within.any()  # every semi-axis is met by a point on both sides
    model[:3] = [1.0, 2.0, 2.0]
    assert overreach(model, can) == pytest.approx([0, 2 - 0.5 * OVERREACH_SLACK, 0, 0, 2 - 0.5 * OVERREACH_SLACK, 0])


def test_overreach_weight_keeps_a_curved_sheet_within_its_points():
    """A CAD-like blade (15 × 3 × 0.2 cm, 98 vertices, sagging 5 mm): the default fit puts its points
    on one face of a box about as wide as it is long (why the option exists); with ``overreach_weight``
    the fit stays within the blade's bounding box and is as long and wide as the blade."""
    mesh = trimesh.creation.box(extents=[0.15, 0.03, 0.002]).subdivide().subdivide()
    vertices = mesh.vertices.copy()
    vertices[:, 2] += 0.005 * (vertices[:, 0] / 0.075) ** 2
    mesh.vertices = vertices
    obj = object_from_mesh(mesh, "blade.stl")
    parts = parts_from_segmentation(obj, Segmentation(np.zeros(len(obj.mesh.faces), dtype=int), "test"))
    half = np.sort(obj.mesh.extents)[::-1] / 2
    sizes = {}
    for weight in (0.0, 0.3):
        ctx = RunContext(0, np.random.default_rng(0), "primitives")
        fit = SuperquadricFitter(SuperquadricParams(overreach_weight=weight)).fit(obj, parts, ctx)[0]
        sizes[weight] = np.sort(fit.sizes)[::-1]
    assert sizes[0.0][1] > 3 * half[1]
    assert (sizes[0.3] <= 1.15 * half).all() and (sizes[0.3][:2] >= 0.85 * half[:2]).all()


def _tube_points(
    radius: float, tube: tuple[float, float], span: float, rng: np.random.Generator, count: int, noise: float = 0.0
) -> np.ndarray:
    """Points on a tube of semi-axes ``tube`` (in the arc's plane, across it) along a circular arc
    (``radius``, ``span`` rad), with Gaussian noise of σ ``noise`` (m), posed at random."""
    phi = rng.uniform(-span / 2, span / 2, count)
    theta = rng.uniform(-np.pi, np.pi, count)
    ring = radius + tube[0] * np.cos(theta)
    pts = np.column_stack([ring * np.cos(phi), ring * np.sin(phi), tube[1] * np.sin(theta)])
    pts += rng.normal(scale=noise, size=pts.shape)
    return pts @ Rotation.random(random_state=3).as_matrix().T + 0.1


def test_a_c_shaped_handle_is_fitted_as_the_tube_it_is():
    """A handle curled over 240° (a kettle's) is a bent cylinder of its own tube and arc radii and as
    long as the arc: the radial distance does not see a model run on past the points' ends."""
    rng = np.random.default_rng(0)
    pts = _tube_points(0.04, (0.007, 0.007), np.radians(240), rng, 3000)
    fit = fit_superquadric(pts, FitOptions(), np.random.default_rng(0))
    assert fit.kind == "bent_cylinder", (fit.kind, fit.margins)
    assert 0.7 * 0.007 < fit.params[0] < 1.4 * 0.007 and 0.7 * 0.007 < fit.params[1] < 1.4 * 0.007
    assert 0.75 * 0.04 < 1.0 / fit.params[7] < 1.3 * 0.04
    half_arc = 0.04 * np.radians(120)
    assert 0.8 * half_arc < fit.params[2] < 1.2 * half_arc
    assert fit.chamfer_rel < 0.02


@pytest.mark.parametrize("seed", range(4))
def test_a_sparse_flat_handle_is_a_tube_not_a_plate(seed):
    """A mug handle as a CAD model gives it: 300 vertices with 0.3 mm of noise on a 6 × 10 mm tube
    curled over 230°. The rigid and bent fits alone call it a box (the disc through the C)."""
    rng = np.random.default_rng(seed)
    pts = _tube_points(0.045, (0.006, 0.010), np.radians(230), rng, 300, noise=0.0003)
    fit = fit_superquadric(pts, FitOptions(), np.random.default_rng(0))
    assert fit.kind.startswith("bent"), (fit.kind, fit.margins)
    assert sorted(fit.params[:2]) == pytest.approx([0.006, 0.010], abs=0.002)
    assert 0.8 * 0.045 < 1.0 / fit.params[7] < 1.25 * 0.045


def test_an_open_wall_is_not_taken_for_a_tube():
    """A cup's open wall (no caps): its closed cylinder pays two-sidedly for the caps, but a tube along
    its rim describes the points worse, so the cylinder stays."""
    rng = np.random.default_rng(1)
    theta = rng.uniform(-np.pi, np.pi, 3000)
    pts = np.column_stack([0.04 * np.cos(theta), 0.04 * np.sin(theta), rng.uniform(-0.04, 0.04, 3000)])
    fit = fit_superquadric(pts, FitOptions(), np.random.default_rng(0))
    assert not fit.kind.startswith("bent"), (fit.kind, fit.margins)


def _tube_mesh(radius: float, tube: tuple[float, float], span: float, rings: int, around: int) -> trimesh.Trimesh:
    """An open tube mesh along a circular arc (a handle as a CAD model gives it: few vertices)."""
    phi = np.linspace(-span / 2, span / 2, rings)
    theta = np.linspace(-np.pi, np.pi, around, endpoint=False)
    p, t = np.meshgrid(phi, theta, indexing="ij")
    ring = radius + tube[0] * np.cos(t)
    vertices = np.column_stack([(ring * np.cos(p)).ravel(), (ring * np.sin(p)).ravel(), (tube[1] * np.sin(t)).ravel()])
    i, j = np.meshgrid(np.arange(rings - 1), np.arange(around), indexing="ij")
    a, b = i * around + j, i * around + (j + 1) % around
    c, d = a + around, b + around
    faces = np.concatenate(
        [np.column_stack([a.ravel(), b.ravel(), d.ravel()]), np.column_stack([a.ravel(), d.ravel(), c.ravel()])]
    )
    return trimesh.Trimesh(vertices, faces, process=False)


def test_the_plugin_fits_arc_tubes_unless_told_not_to():
    """`arc_tubes: false` (the ablation) gives the rigid and bent fits' own choice on a 25 × 12 vertex
    kettle handle: not the tube."""
    obj = object_from_mesh(_tube_mesh(0.045, (0.006, 0.010), np.radians(230), 25, 12), "handle.ply")
    parts = parts_from_segmentation(obj, Segmentation(np.zeros(len(obj.mesh.faces), dtype=int), "test"))
    kinds = {}
    for arc_tubes in (True, False):
        ctx = RunContext(0, np.random.default_rng(0), "primitives")
        fit = SuperquadricFitter(SuperquadricParams(arc_tubes=arc_tubes)).fit(obj, parts, ctx)[0]
        kinds[arc_tubes] = (fit.kind, 1.0 / max(fit.bend[0], 1e-9))
    assert kinds[True][0] == "bent_cylinder" and 0.8 * 0.045 < kinds[True][1] < 1.25 * 0.045, kinds
    assert kinds[False][0] != "bent_cylinder" or not 0.8 * 0.045 < kinds[False][1] < 1.25 * 0.045, kinds


def _turned(obj, turn: np.ndarray, shift) -> object:
    moved = trimesh.Trimesh(np.asarray(obj.mesh.vertices) @ turn.T + shift, obj.mesh.faces, process=False)
    return object_from_mesh(moved, "turned.ply")


def test_a_turned_object_gets_the_same_fits_along_its_own_axes(mug):
    """Fits made along the object's principal axes (``fit_frame: object``) turn with it: the same
    parts, turned, get the same classes and sizes, and models that lie where the turned ones do
    (along the file's axes, one half of the turned mug came out a bent cylinder instead of a box)."""
    from scipy.spatial import cKDTree

    turn = Rotation.from_rotvec([1.1, 0.3, -2.0]).as_matrix()
    shift = np.array([0.3, -0.7, 0.2])
    turned = _turned(mug, turn, shift)
    labels = np.asarray(mug.mesh.triangles_center[:, 0] > np.median(mug.mesh.triangles_center[:, 0]), dtype=int)
    fitter = SuperquadricFitter(SuperquadricParams(fit_frame="object"))
    fits = [
        fitter.fit(
            o, parts_from_segmentation(o, Segmentation(labels, "t")), RunContext(0, np.random.default_rng(0), "p")
        )
        for o in (mug, turned)
    ]
    for a, b in zip(*fits):
        assert a.kind == b.kind
        np.testing.assert_allclose(a.sizes, b.sizes, rtol=5e-3)
        on_a = a.sample_surface(3000)[0] @ turn.T + shift
        assert cKDTree(on_a).query(b.sample_surface(3000)[0])[0].mean() < 0.01 * a.sizes.max()


def test_the_surface_frame_turns_with_the_object_and_orders_its_spreads(mug):
    from gbc_framework.parts import surface_frame

    turn = Rotation.from_rotvec([-0.4, 2.2, 0.9]).as_matrix()
    frame, turned = surface_frame(mug.mesh), surface_frame(_turned(mug, turn, [1.0, 2.0, 3.0]).mesh)
    np.testing.assert_allclose(turn @ frame[:, 0], turned[:, 0], atol=1e-9)  # the mug is skewed along its longest axis
    np.testing.assert_allclose(np.abs(turn @ frame), np.abs(turned), atol=1e-9)  # the others' signs: its mirror plane
    assert np.isclose(np.linalg.det(frame), 1.0) and np.isclose(np.linalg.det(turned), 1.0)
    box = trimesh.creation.box(extents=[0.02, 0.3, 0.1]).subdivide()
    axes = np.abs(surface_frame(box))
    assert axes[1, 0] > 0.99 and axes[2, 1] > 0.99 and axes[0, 2] > 0.99  # longest, middle, shortest
