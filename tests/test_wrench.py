"""Wrench tools: cones, the exact LP force-closure test (checked against Qhull) and ε."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import sphere_points
from scipy.spatial import ConvexHull, QhullError

from gbc_framework.wrench import (
    contact_wrenches,
    epsilon_l1,
    force_closure,
    force_closure_margin,
    friction_cone_edges,
    grasp_wrenches,
    hull_quality,
    tangent_frames,
)


def test_friction_cone_edges_have_unit_normal_part_and_mu_tangent():
    normals = sphere_points(50, np.random.default_rng(1))
    cones = friction_cone_edges(normals, 0.4, 6)
    assert cones.shape == (50, 6, 3)
    normal_part = np.einsum("nmk,nk->nm", cones, normals)
    np.testing.assert_allclose(normal_part, -1.0, atol=1e-12)
    tangential = cones + normals[:, None, :]
    np.testing.assert_allclose(np.linalg.norm(tangential, axis=2), 0.4, atol=1e-12)


def test_tangent_frames_are_orthonormal_and_right_handed():
    n = sphere_points(100, np.random.default_rng(2))
    n[0] = [1.0, 0.0, 0.0]
    t1, t2 = tangent_frames(n)
    np.testing.assert_allclose(np.einsum("ij,ij->i", t1, n), 0, atol=1e-12)
    np.testing.assert_allclose(np.einsum("ij,ij->i", t2, n), 0, atol=1e-12)
    np.testing.assert_allclose(np.cross(t1, t2), n, atol=1e-12)


@pytest.mark.parametrize("mu,edges", [(0.0, 8), (-1.0, 8), (0.5, 2)])
def test_bad_cone_parameters_are_rejected(mu, edges):
    with pytest.raises(ValueError):
        friction_cone_edges(np.array([[0.0, 0.0, 1.0]]), mu, edges)


def _sphere_grasp(points, mu=0.5, edges=8):
    return grasp_wrenches(points, points, mu, edges, np.zeros(3), 1.0)


def test_two_point_contacts_are_never_force_closure():
    # Two frictional point contacts cannot resist torque about the line joining them.
    p = np.array([[1.0, 0, 0], [-1.0, 0, 0]])
    assert not force_closure(_sphere_grasp(p, mu=1.0))


def test_contacts_at_the_six_face_centres_of_a_cube_are_force_closure():
    n = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1.0]])
    w = grasp_wrenches(0.5 * n, n, 0.3, 8, np.zeros(3), 1.0)
    assert force_closure(w)
    # symmetric grasp: the uniform combination is optimal, so the LP margin is 1 / (6 * 8)
    assert force_closure_margin(w) == pytest.approx(1.0 / 48.0, rel=1e-6)
    assert epsilon_l1(w) > 0


def test_offset_face_contacts_that_qhull_rejects_are_not_force_closure():
    n = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1.0]])
    p = 0.5 * n + 0.2 * np.array([[0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1], [1, 0, 0], [-1, 0, 0.0]])
    w = grasp_wrenches(p, n, 0.3, 8, np.zeros(3), 1.0)
    assert ConvexHull(w).equations[:, -1].max() > 1e-3
    assert not force_closure(w)


def test_contacts_on_one_side_are_not_force_closure():
    p = np.array([[0.1, 0, 1], [-0.1, 0, 1], [0, 0.1, 1], [0, -0.1, 1.0]])
    n = np.tile([0.0, 0.0, 1.0], (4, 1))
    assert not force_closure(grasp_wrenches(p, n, 0.5, 8, np.zeros(3), 1.0))


def test_lp_verdict_agrees_with_qhull_on_random_grasps():
    """Independent reference: the origin is strictly inside the hull iff every facet offset < 0."""
    rng = np.random.default_rng(7)
    agree = checked = 0
    for _ in range(400):
        n = int(rng.integers(2, 6))
        p = sphere_points(n, rng)
        w = _sphere_grasp(p, mu=float(rng.uniform(0.2, 1.0)), edges=6)
        try:
            offsets = ConvexHull(w).equations[:, -1]
        except QhullError:
            assert not force_closure(w)
            continue
        if abs(offsets.max()) < 1e-7:
            continue  # origin on the boundary: either answer is within tolerance
        checked += 1
        agree += force_closure(w) == bool(offsets.max() < 0)
    assert checked > 250
    assert agree == checked


def test_rank_deficient_wrenches_are_not_force_closure():
    w = np.random.default_rng(0).normal(size=(40, 6))
    w[:, 5] = 0.0
    assert force_closure_margin(w) == 0.0
    assert not force_closure(w)
    assert hull_quality(w) == (0.0, 0.0)


def test_epsilon_is_invariant_to_rotation_and_object_scale():
    rng = np.random.default_rng(3)
    p = sphere_points(4, rng)
    w = _sphere_grasp(p)
    assert force_closure(w)
    eps = epsilon_l1(w)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    rotated = contact_wrenches(p @ q.T, friction_cone_edges(p, 0.5, 8) @ q.T, np.zeros(3), 1.0)
    scaled = grasp_wrenches(3.0 * p, p, 0.5, 8, np.zeros(3), 3.0)
    assert epsilon_l1(rotated) == pytest.approx(eps, rel=1e-9)
    assert epsilon_l1(scaled) == pytest.approx(eps, rel=1e-9)


def test_epsilon_is_zero_when_origin_is_outside():
    p = np.array([[0.1, 0, 1], [-0.1, 0, 1], [0, 0.1, 1], [0, -0.1, 1.0]])
    n = np.tile([0.0, 0.0, 1.0], (4, 1))
    assert epsilon_l1(grasp_wrenches(p, n, 0.5, 8, np.zeros(3), 1.0)) == 0.0


def test_separation_screen_never_rejects_a_force_closure_grasp():
    from gbc_framework.wrench import separated_from_origin

    rng = np.random.default_rng(12)
    sets = np.stack([_sphere_grasp(sphere_points(4, rng), mu=0.4, edges=6) for _ in range(600)])
    exact = np.array([force_closure(w) for w in sets])
    separated = separated_from_origin(sets)
    assert not (separated & exact).any()
    assert separated[~exact].mean() > 0.5  # and it catches most of the others
