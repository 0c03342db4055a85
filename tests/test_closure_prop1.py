"""Closure `prop1`: Proposition 1 checked against the exact LP test, and the plugin's behaviour."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from gbc_framework.config import build_config
from gbc_framework.errors import ConfigError
from gbc_framework.manager import PluginManager
from gbc_framework.meshio import object_from_mesh
from gbc_framework.parts import parts_from_segmentation
from gbc_framework.pipeline import Pipeline
from gbc_framework.records import Segmentation
from gbc_framework.stages import RunContext
from gbc_framework.wrench import contact_wrenches, force_closure, friction_cone_edges, grasp_wrenches
from gbc_plugins.closure.prop1 import Prop1Closure, Prop1Params
from gbc_plugins.closure.wrench_basis import (
    basis_inverses,
    certify_grasps,
    cone_margins,
    greedy_bases,
    single_basis_throughput_test,
)


def _ctx(seed=0):
    return RunContext(seed=seed, rng=np.random.default_rng(seed), stage="closure")


def _whole(obj):
    return parts_from_segmentation(obj, Segmentation(np.zeros(obj.face_count, dtype=int), "whole"))[0]


def random_grasps(mesh: trimesh.Trimesh, count: int, n: int, seed: int, mu: float = 0.5, m: int = 8) -> np.ndarray:
    pts, faces = trimesh.sample.sample_surface(mesh, count * n, seed=seed)
    com = mesh.center_mass
    rho = np.linalg.norm(mesh.vertices - com, axis=1).max()
    cones = friction_cone_edges(mesh.face_normals[faces], mu, m)
    return contact_wrenches(pts, cones, com, rho).reshape(count, n, m, 6)


def test_greedy_basis_volume_is_the_determinant():
    w = np.random.default_rng(0).normal(size=(50, 24, 6))
    idx, vol = greedy_bases(w)
    basis = np.take_along_axis(w, idx[:, :, None], axis=1)
    np.testing.assert_allclose(vol, np.abs(np.linalg.det(basis)), rtol=1e-9)
    assert (np.sort(idx, axis=1)[:, 1:] != np.sort(idx, axis=1)[:, :-1]).all()  # distinct wrenches


def test_proposition_1_on_a_constructed_basis():
    rng = np.random.default_rng(1)
    basis = rng.normal(size=(6, 6))
    inv = np.linalg.inv(basis)
    inside = -basis @ rng.uniform(0.1, 1.0, 6)  # β = B⁻¹γ < 0 by construction
    outside = basis @ np.array([0.5, -1, -1, -1, -1, -1.0])
    beta = np.stack([inv @ inside, inv @ outside])[:, None, :]
    margins = cone_margins(beta, pairs=False)
    assert margins[0] > 0 > margins[1]
    # the verdict is a real force-closure certificate: the basis and γ positively span R^6
    assert force_closure(np.vstack([basis.T, inside]))
    assert not force_closure(np.vstack([basis.T, outside]))


def test_edge_pairs_certify_what_single_edges_miss():
    # two edges, each with one positive β, whose midpoint has all β < 0
    beta = np.array([[[0.6, -1, -1, -1, -1, -1.0], [-1.0, -1, -1, -1, -1, 0.6]]])
    assert cone_margins(beta, pairs=False)[0] < 0
    assert cone_margins(beta, pairs=True)[0] == pytest.approx(0.2)


SHAPES = {
    "box": trimesh.creation.box(extents=[0.05, 0.08, 0.2]),
    "cylinder": trimesh.creation.cylinder(radius=0.03, height=0.2, sections=48),
    "sphere": trimesh.creation.icosphere(subdivisions=3, radius=0.05),
}


@pytest.mark.parametrize("shape", sorted(SHAPES))
def test_no_certified_grasp_fails_the_exact_test(shape, mug):
    """Soundness on thousands of random 4- and 5-finger grasps, every variant."""
    mesh = SHAPES[shape]
    for n, count in ((4, 700), (5, 300)):
        w = random_grasps(mesh, count, n, seed=len(shape) + n)
        certified = certify_grasps(w, 4, pairs=True, all_roles=True) | certify_grasps(
            w, 1, pairs=False, all_roles=False
        )
        assert certified.any()
        for grasp in w[certified]:
            assert force_closure(grasp.reshape(-1, 6))


def test_no_certified_grasp_fails_on_the_mug(mug):
    w = random_grasps(mug.mesh, 800, 4, seed=3)
    certified = certify_grasps(w, 2, pairs=True, all_roles=True)
    assert certified.sum() > 100
    assert all(force_closure(g.reshape(-1, 6)) for g in w[certified])


def test_extensions_raise_recall_over_the_paper_test():
    w = random_grasps(SHAPES["cylinder"], 600, 4, seed=11)
    exact = np.array([force_closure(g.reshape(-1, 6)) for g in w])
    paper = certify_grasps(w, 1, pairs=False, all_roles=False)[exact].mean()
    extended = certify_grasps(w, 1, pairs=True, all_roles=True)[exact].mean()
    assert paper < 0.15 and extended > 0.4


def test_throughput_kernel_matches_the_margin_test():
    w = random_grasps(SHAPES["sphere"], 300, 4, seed=5)
    inv, vol = basis_inverses(w[:1, :3].reshape(1, 24, 6), 1)
    cands = w[:, 3]  # (300, 8, 6)
    fast = single_basis_throughput_test(inv[0, 0], cands.reshape(-1, 6).T, 8)
    unit = cands / np.linalg.norm(cands, axis=-1, keepdims=True)
    slow = cone_margins(np.einsum("ij,nmj->nmi", inv[0, 0], unit), False) > 1e-9
    assert (fast == slow).mean() > 0.99 and fast.any()


def _plan(obj, seed=0, **params):
    return Prop1Closure(Prop1Params(**params)).plan(obj, _whole(obj), None, _ctx(seed))


@pytest.mark.parametrize("fingers", [4, 5])
@pytest.mark.parametrize("variant", ["paper", "extended"])
def test_plugin_finds_exactly_verified_grasps(mug, fingers, variant):
    result = _plan(mug, fingers=fingers, variant=variant, stop_after=5)
    assert result.found and result.stats["prop1_applied"] and result.stats["exact_rejections"] == 0
    for g in result.grasps:
        assert g.fingers == fingers and g.force_closure and g.epsilon > 0
        assert force_closure(grasp_wrenches(g.points, g.normals, g.mu, 8, mug.center_of_mass, mug.torque_scale))
    eps = [g.epsilon for g in result.grasps]
    assert eps == sorted(eps, reverse=True)


def test_plugin_is_deterministic_for_a_seed(mug):
    a, b, c = _plan(mug, seed=3), _plan(mug, seed=3), _plan(mug, seed=4)
    np.testing.assert_array_equal(a.best.points, b.best.points)
    assert not np.array_equal(a.best.points, c.best.points)


def test_vertices_as_candidates_and_random_placement(mug):
    result = _plan(mug, candidate_source="vertices", placement="random")
    assert result.found and result.stats["candidates"] == mug.vertex_count


@pytest.mark.parametrize("fingers", [2, 3])
def test_fewer_than_four_fingers_fall_back_to_sampling_and_say_so(mug, fingers):
    result = _plan(mug, fingers=fingers, max_iterations=500)
    assert result.method == "prop1 (sampling fallback)"
    assert result.stats["prop1_applied"] is False and "does not apply" in result.stats["note"]
    if fingers == 3:
        assert result.found


def test_flat_part_gives_a_reason_not_a_hang():
    square = trimesh.Trimesh(
        [[0, 0, 0], [0.1, 0, 0], [0.1, 0.1, 0], [0, 0.1, 0]], [[0, 1, 2], [0, 2, 3]], process=False
    )
    obj = object_from_mesh(square, "square.stl")
    result = _plan(obj, max_seconds=2.0)
    assert not result.found and "no force-closure" in result.reason
    assert result.stats["seconds"] < 3.0


def test_too_few_candidate_points_is_a_recorded_reason():
    tri = trimesh.Trimesh([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0]], [[0, 1, 2]], process=False)
    obj = object_from_mesh(tri, "tri.stl")
    result = _plan(obj, candidate_source="vertices")
    assert not result.found and "only 3 candidate points" in result.reason


@pytest.mark.parametrize(
    "params,key",
    [({"mu": 0}, "mu"), ({"cone_edges": 2}, "cone_edges"), ({"fingers": 1}, "fingers"), ({"bases": 0}, "bases")],
)
def test_bad_parameters_are_rejected_at_validation(params, key, manager):
    with pytest.raises(ConfigError, match=f"stages.closure.params.{key}"):
        build_config({"stages": {"closure": {"plugin": "prop1", "params": params}}}, manager)


def test_prop1_is_the_default_closure_and_runs_in_the_pipeline(mug):
    pm = PluginManager(autoload=False)
    result = Pipeline(build_config({}, pm), pm).run(mug)
    assert result.closure.method == "prop1/extended" and result.success


@pytest.mark.parametrize("plugin", ["prop1", "sampling"])
def test_a_zero_area_part_is_a_recorded_reason(plugin, mug):
    from gbc_framework.records import Part

    tri = trimesh.Trimesh(
        [[0, 0, 0], [0.1, 0, 0], [0.2, 0, 0], [0, 0, 0.1], [0, 0.1, 0.1], [0, 0.2, 0.1]],
        [[0, 1, 2], [3, 4, 5]],
        process=False,
    )
    obj = object_from_mesh(
        trimesh.util.concatenate([trimesh.creation.box(extents=[0.05, 0.05, 0.05]), tri]), "debris.ply", bodies="all"
    )
    part = Part(1, np.array([12, 13]), 0.0, np.zeros(3), np.zeros(3))
    pm = PluginManager(autoload=False)
    choice = build_config({"stages": {"closure": {"plugin": plugin}}}, pm).stages["closure"]
    result = choice.plugin.spec.factory(choice.params).plan(obj, part, None, _ctx())
    assert not result.found and "zero surface area" in result.reason
