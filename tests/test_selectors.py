"""Selectors: the MLP (features, weights, tournament, training) and the baselines."""

from __future__ import annotations

import json
from collections import Counter

import numpy as np
import pytest
import trimesh

from gbc_framework.config import build_config
from gbc_framework.errors import GBCError
from gbc_framework.manager import PluginManager
from gbc_framework.meshio import object_from_mesh
from gbc_framework.parts import parts_from_segmentation
from gbc_framework.pipeline import Pipeline
from gbc_framework.records import Part, Primitive, Segmentation
from gbc_framework.stages import RunContext
from gbc_plugins.selectors.catalogue import CATALOGUE, TEMPLATES, catalogue_table
from gbc_plugins.selectors.catalogue_objects import object_mesh, place_parts, sample_object
from gbc_plugins.selectors.features import FEATURE_VERSION, PAIR_FEATURES, pair_features, radial_position
from gbc_plugins.selectors.mlp import MLPParams, MLPSelector
from gbc_plugins.selectors.mlp_training import make_pairs, train, validate
from gbc_plugins.selectors.pair_model import load_weights, tournament


def _ctx():
    return RunContext(0, np.random.default_rng(0), "selector")


def test_catalogue_spans_the_seven_classes_and_is_documented():
    from pathlib import Path

    from gbc_framework.records import PRIMITIVE_KINDS

    assert len(CATALOGUE) >= 24
    assert {p.kind for t in CATALOGUE for p in t.parts} == set(PRIMITIVE_KINDS)
    assert all(set(t.grasp) <= {p.name for p in t.parts} for t in CATALOGUE)
    docs = (Path(__file__).resolve().parents[1] / "docs" / "catalogue.md").read_text()
    assert docs.strip() == catalogue_table().strip()  # regenerate with: gbc example --catalogue > docs/catalogue.md


def test_features_do_not_depend_on_scale_or_axis_order():
    a, b = np.array([[0.04, 0.04, 0.05]]), np.array([[0.005, 0.005, 0.04]])
    f = pair_features(["cylinder"], a, ["bent_cylinder"], b)
    assert f.shape == (1, PAIR_FEATURES)
    np.testing.assert_allclose(pair_features(["cylinder"], 3 * a[:, ::-1], ["bent_cylinder"], 3 * b), f)
    unknown = pair_features(["unknown"], a, ["box"], b)
    assert unknown[0, :7].sum() == 0
    assert pair_features([], np.zeros((0, 3)), [], np.zeros((0, 3))).shape == (0, PAIR_FEATURES)  # no pairs: no rows


def test_shipped_weights_pick_the_human_choice_on_held_back_variants():
    w = load_weights()
    figures = validate(w, seed=123)
    assert figures["pair_accuracy"] >= 0.97 and figures["object_accuracy"] >= 0.97


@pytest.mark.slow
def test_the_readme_training_command_reproduces_the_shipped_weights(tmp_path):
    """The documented `gbc train-selector` command, run as written (test_readme leaves it to this
    test), writes weights that decide as the shipped ones do, and bit for bit on the CPU model that trained
    them (when the weights record it). The vector unit's name alone does not settle
    the rounding: an AVX-512 AMD EPYC rounds otherwise than the AVX-512 machine that trained the
    shipped weights."""
    import shlex
    import subprocess

    from test_cli import GBC
    from test_readme import readme_commands

    (command,) = [c for c in readme_commands() if c.startswith(".venv/bin/gbc train-selector")]
    argv = shlex.split(command)
    run = subprocess.run([GBC, *argv[1:]], cwd=tmp_path, capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, run.stderr
    shipped = load_weights()
    again = load_weights(tmp_path / argv[argv.index("-o") + 1])
    assert again.members == shipped.members == shipped.meta["members"]
    assert {k: again.meta[k] for k in ("seed", "variants", "epochs", "realistic", "members")} == {
        k: shipped.meta[k] for k in ("seed", "variants", "epochs", "realistic", "members")
    }
    same_cpu = again.meta["cpu_capability"] == shipped.meta.get("cpu_capability") and again.meta[
        "cpu_model"
    ] == shipped.meta.get("cpu_model")
    if same_cpu:  # the same rounding: bit for bit
        for name in ("w1", "b1", "w2", "b2", "mean", "scale"):
            np.testing.assert_allclose(getattr(again, name), getattr(shipped, name), atol=1e-6, err_msg=name)
    # 60 epochs amplify a vector unit's rounding; whatever the CPU, the decisions are the same
    from gbc_plugins.selectors.mlp_training import CATALOGUE, make_pairs

    x, _, _ = make_pairs(CATALOGUE, 20, np.random.default_rng(12345), noise=1.0)
    p_again, p_shipped = again.predict(x), shipped.predict(x)
    assert ((p_again > 0.5) == (p_shipped > 0.5)).mean() >= 0.99
    assert np.abs(p_again - p_shipped).mean() < 0.01
    for figure in ("pair_accuracy", "pair_accuracy_perturbed", "object_accuracy"):
        assert abs(again.meta[figure] - shipped.meta[figure]) <= 0.01, figure


@pytest.mark.slow
def test_training_gives_the_same_weights_whatever_the_worker_count():
    """Every piece of the training (a template's meshes, a member's draw and network) has its own
    seed: spread over two processes it gives the weights one process does."""
    kwargs = dict(seed=3, variants=20, epochs=3, realistic=1, members=2, templates=CATALOGUE[:4], log=None)
    one, _ = train(workers=1, **kwargs)
    two, _ = train(workers=2, **kwargs)
    for name in ("w1", "b1", "w2", "b2", "mean", "scale"):
        np.testing.assert_array_equal(getattr(one, name), getattr(two, name))
    assert one.meta["samples"] == two.meta["samples"] > 2 * 20 * 4


def test_fragments_cut_a_long_non_grasp_part_into_pieces_that_tile_it():
    """A screwdriver's shaft cut as a segmentation cuts it: collinear pieces of the same class and
    cross-section, end to end over the shaft's length; the handle (grasped) stays whole."""
    from gbc_framework.superquadric import rotation_matrices
    from gbc_plugins.selectors.fragments import fragment_parts

    t = TEMPLATES["screwdriver"]
    rng = np.random.default_rng(3)
    for _ in range(10):
        placed = place_parts(t, rng)
        handle, shaft = placed
        out = fragment_parts(placed, t.grasp, rng, rate=1.0)
        assert out[0] is handle
        pieces = out[1:]
        assert 2 <= len(pieces) <= 4 and all(
            p.part.name.startswith("shaft#") and p.part.kind == shaft.part.kind for p in pieces
        )
        axis = rotation_matrices(shaft.params[12:15][None])[0][:, 2]
        halves = np.array([p.part.sizes[2] for p in pieces])
        np.testing.assert_allclose(halves.sum(), shaft.part.sizes[2])
        np.testing.assert_allclose([p.part.sizes[:2] for p in pieces], np.tile(shaft.part.sizes[:2], (len(pieces), 1)))
        along = np.array([(p.centroid - shaft.centroid) @ axis for p in pieces])
        np.testing.assert_allclose(along[:-1] + halves[:-1], along[1:] - halves[1:], atol=1e-12)  # end to end
        np.testing.assert_allclose(
            [along[0] - halves[0], along[-1] + halves[-1]], [-shaft.part.sizes[2], shaft.part.sizes[2]], atol=1e-12
        )
        off_axis = np.array([p.centroid - shaft.centroid for p in pieces]) - along[:, None] * axis
        assert np.abs(off_axis).max() < 1e-12
        np.testing.assert_allclose([p.params[9:12] for p in pieces], [p.centroid for p in pieces])
    state = rng.bit_generator.state
    assert fragment_parts(placed, t.grasp, rng, rate=0.0) == placed
    assert rng.bit_generator.state == state  # --fragments 0 trains on the same draws as before cut parts


def test_fragments_leave_short_and_grasped_parts_whole():
    from gbc_plugins.selectors.fragments import fragment_parts

    rng = np.random.default_rng(4)
    for name in ("mug", "can", "wine_glass", "ladle"):  # short bodies and feet, grasped stems and handles
        t = TEMPLATES[name]
        placed = place_parts(t, rng)
        assert fragment_parts(placed, t.grasp, rng, rate=1.0) == placed, name


def test_training_pairs_meet_the_pieces_of_a_cut_part():
    t = TEMPLATES["screwdriver"]
    whole = make_pairs((t,), 20, np.random.default_rng(0), fragment_rate=0.0)[0]
    cut = make_pairs((t,), 20, np.random.default_rng(0), fragment_rate=1.0)[0]
    assert len(whole) == 2 * 20 and 2 * 2 * 20 <= len(cut) <= 2 * 4 * 20


def test_the_model_is_the_mean_of_its_member_networks(tmp_path):
    w = load_weights()
    assert w.members > 1
    x = make_pairs(CATALOGUE[:4], 3, np.random.default_rng(5))[0]
    singles = []
    for m in range(w.members):  # each member saved as a plain one-network file (2-D w1) loads as an ensemble of one
        path = tmp_path / f"member{m}.npz"
        np.savez(
            path, w1=w.w1[m], b1=w.b1[m], w2=w.w2[m], b2=w.b2[m], mean=w.mean, scale=w.scale, meta=json.dumps(w.meta)
        )
        one = load_weights(path)
        assert one.members == 1
        singles.append(one.predict(x))
    np.testing.assert_allclose(w.predict(x), np.mean(singles, axis=0), atol=1e-12)
    assert np.ptp(np.array(singles), axis=0).max() > 0  # the members differ


def test_plain_fit_sizes_span_the_bent_part():
    """The sizes a plain fit of a bent handle takes: its chord and depth (or more) and its thickness."""
    from gbc_framework.parts import principal_extents
    from gbc_framework.superquadric import superquadric_mesh
    from gbc_plugins.selectors.mlp_training import plain_fit_sizes

    for name in ("mug", "bucket", "pot"):
        bent = [p for p in place_parts(TEMPLATES[name], np.random.default_rng(4)) if p.part.kind.startswith("bent")][0]
        box = np.sort(principal_extents(superquadric_mesh(bent.params, 30, 48).vertices) / 2)[::-1]
        sizes = [plain_fit_sizes(bent.params, np.random.default_rng(s)) for s in range(20)]
        for got in sizes:
            assert got[0] == pytest.approx(box[0], rel=0.05) and got[2] == pytest.approx(box[2], rel=0.05)
            assert box[1] * 0.95 <= got[1] <= got[0] * 1.0001  # from the arc's depth up to its half-chord
        assert np.ptp([g[1] for g in sizes]) > 0
    straight = np.array([0.01, 0.02, 0.05] + [0.0] * 12)
    np.testing.assert_allclose(plain_fit_sizes(straight, np.random.default_rng(0)), [0.01, 0.02, 0.05])


def test_training_descriptions_confuse_classes_at_the_documented_rates():
    """A perturbed description keeps its class, becomes ``unknown`` (3 %) or takes a confused class
    at its CONFUSION_RATE, drawn by the CONFUSIONS shares: a round part is taken for an ellipsoid or
    a box four times as often as for a tapered or bent cylinder."""
    from gbc_plugins.selectors.mlp_training import (
        CONFUSION_RATE,
        CONFUSIONS,
        DEFAULT_CONFUSION_RATE,
        perturb_description,
    )

    rng = np.random.default_rng(0)
    draws = 40_000
    counts = {}
    for kind in ("cylinder", "box", "bent_cylinder"):
        got = counts[kind] = Counter(
            perturb_description(kind, np.array([0.01, 0.01, 0.05]), rng, 1.0)[0] for _ in range(draws)
        )
        rate = CONFUSION_RATE.get(kind, DEFAULT_CONFUSION_RATE)
        shares = CONFUSIONS[kind]
        assert got["unknown"] / draws == pytest.approx(0.03, abs=0.005)
        assert got[kind] / draws == pytest.approx(1.0 - 0.03 - rate, abs=0.01)
        for other, share in shares.items():
            assert got[other] / draws == pytest.approx(rate * share / sum(shares.values()), abs=0.01), (kind, other)
    cylinder = counts["cylinder"]
    assert cylinder["sphere"] > 3 * cylinder["tapered_cylinder"] and cylinder["box"] > 3 * cylinder["bent_cylinder"]
    assert Counter(perturb_description("cylinder", np.ones(3), rng, 0.0)[0] for _ in range(100)) == {
        "cylinder": 100
    }  # noise 0: exact


def test_missing_or_mismatched_weights_are_clear_errors(tmp_path):
    with pytest.raises(GBCError, match="selector weights not found"):
        load_weights(tmp_path / "none.npz")
    bad = tmp_path / "old.npz"
    w = load_weights()
    np.savez(bad, w1=w.w1[:, :5], b1=w.b1, w2=w.w2, b2=w.b2, mean=w.mean, scale=w.scale, meta='{"feature_version": 0}')
    with pytest.raises(GBCError, match=f"feature version 0.*expects version {FEATURE_VERSION}"):
        load_weights(bad)
    junk = tmp_path / "junk.npz"
    junk.write_text("not numpy")
    with pytest.raises(GBCError, match="not a GBC selector weights file"):
        load_weights(junk)


def test_tournament_one_part_and_multi_part():
    w = load_weights()
    assert tournament(["box"], np.array([[0.1, 0.05, 0.02]]), w)[0] == 0
    wine = TEMPLATES["wine_glass"]
    parts = sample_object(wine, np.random.default_rng(3))
    winner, scores = tournament([p.kind for p in parts], np.array([p.sizes for p in parts]), w)
    assert parts[winner].name == "stem" and scores.shape == (3,)


def _part(label, area, extents):
    return Part(label, np.arange(3) + 3 * label, area, np.zeros(3), np.array(extents))


def test_unknown_parts_compete_with_their_bounding_box_and_tiny_parts_are_ignored(mug):
    parts = [
        _part(0, 0.02, [0.1, 0.08, 0.08]),
        _part(1, 0.004, [0.09, 0.012, 0.01]),
        _part(2, 1e-6, [0.001, 0.001, 0.001]),
    ]
    prims = [
        Primitive(0, "cylinder", [0.04, 0.04, 0.05], np.eye(4)),
        Primitive(1, "unknown", np.zeros(3), np.eye(4)),
        Primitive(2, "sphere", [0.0005] * 3, np.eye(4)),
    ]
    sel = MLPSelector(MLPParams()).select(mug, parts, prims, _ctx())
    assert sel.info["competing"] == [0, 1] and sel.scores[2] == 0.0
    assert sel.part_label in (0, 1)


@pytest.mark.parametrize("name,grasp", [("mug", "handle"), ("hammer", "handle"), ("pan", "handle")])
def test_full_chain_on_catalogue_objects_picks_the_human_choice(name, grasp):
    mesh, parts = object_mesh(TEMPLATES[name], np.random.default_rng(1))
    obj = object_from_mesh(mesh, name)
    pm = PluginManager(autoload=False)
    result = Pipeline(
        build_config({"stages": {"closure": {"plugin": "prop1", "params": {"max_seconds": 1}}}}, pm), pm
    ).run(obj)
    chosen = result.selected_part
    # the chosen segment lies where the grasp part was placed: compare with the main part's axis
    main = parts[0].sizes
    centre = chosen.centroid
    if grasp == "handle" and name in ("mug", "pan"):
        assert centre[0] > main[0] * 0.9  # the handle sits on the +x side of the body
    else:
        assert abs(centre[2]) < main[2]  # the hammer's handle is the main part, around the origin
    assert result.selection.method == "ranker"


@pytest.mark.parametrize("name", ["smallest", "most-elongated", "random", "largest"])
def test_baseline_selectors(name, manager, two_boxes_path):
    from gbc_framework.meshio import load_object

    obj = load_object(two_boxes_path, bodies="all")
    result = Pipeline(
        build_config(
            {
                "stages": {
                    "segmenter": {"plugin": "components"},
                    "selector": {"plugin": name},
                    "closure": {"plugin": "prop1", "params": {"max_seconds": 1}},
                }
            },
            manager,
        ),
        manager,
    ).run(obj)
    areas = {p.label: p.area for p in result.parts}
    if name == "smallest":
        assert result.selection.part_label == min(areas, key=areas.get)
    if name in ("largest", "most-elongated"):  # the 0.1 × 0.05 box is both larger and more elongated
        assert result.selection.part_label == max(areas, key=areas.get)
    assert result.selection.method == name


def test_position_features_tell_a_handle_from_a_rim():
    mug = place_parts(TEMPLATES["mug"], np.random.default_rng(0))
    can = place_parts(TEMPLATES["tin_can"], np.random.default_rng(0))
    handle_in_body = radial_position(mug[1].centroid[None], mug[0].params[None])[0]
    rim_in_body = radial_position(can[1].centroid[None], can[0].params[None])[0]
    assert handle_in_body > 0 > rim_in_body
    assert radial_position(np.zeros((1, 3)), np.full((1, 15), np.nan))[0] == 0.0


def test_axial_position_tells_a_neck_from_a_handle():
    from gbc_plugins.selectors.features import axial_position

    mug = place_parts(TEMPLATES["mug"], np.random.default_rng(0))
    bottle = place_parts(TEMPLATES["bottle"], np.random.default_rng(0))
    handle = axial_position(mug[1].centroid[None], mug[0].params[None])[0]
    neck = axial_position(bottle[1].centroid[None], bottle[0].params[None])[0]
    assert neck > 0.95 and handle < 0.3
    assert axial_position(np.zeros((1, 3)), np.full((1, 15), np.nan))[0] == 0.0


def test_axial_position_follows_a_box_along_its_length_whichever_axis_the_fit_calls_z():
    """A screwdriver's rod-shaped handle fitted as a box 43 × 16 × 16 mm with its length along the
    model's x: the shaft on its end is on its axis, a knob on its side is not (feature versions 4 and 5)."""
    from gbc_framework.superquadric import model_parameters
    from gbc_plugins.selectors.features import axial_position, symmetry_axes

    tilt = np.eye(4)
    tilt[:3, :3] = trimesh.transformations.rotation_matrix(0.4, [0, 0, 1])[:3, :3]
    rod_x = model_parameters(np.array([0.043, 0.016, 0.016]), (0.77, 0.5), (0.0, 0.0), (0.0, 0.0), tilt)
    length = tilt[:3, 0]
    np.testing.assert_allclose(np.abs(symmetry_axes(rod_x[None])[0] @ length), 1.0, atol=1e-9)
    shaft, knob = 0.09 * length, 0.03 * tilt[:3, 1]
    on_end, on_side = axial_position(np.array([shaft, knob]), np.array([rod_x, rod_x]))
    assert on_end > 0.99 and on_side < 0.01
    # a cylinder's axis is its z, even when it is short and wide (a can's body, a dish), and so is
    # a box's that is not rod-shaped
    dish = model_parameters(np.array([0.1, 0.1, 0.02]), (0.1, 1.0), (0.0, 0.0), (0.0, 0.0), np.eye(4))
    plate = model_parameters(np.array([0.05, 0.04, 0.005]), (0.1, 0.1), (0.0, 0.0), (0.0, 0.0), np.eye(4))
    np.testing.assert_allclose(symmetry_axes(np.array([dish, plate])), [[0.0, 0.0, 1.0]] * 2, atol=1e-9)
    # an ellipsoid with two near-equal semi-axes (a cup's body, 40 × 61 × 41 mm) has its distinct one
    # as its axis, whichever of the others the fit called z; a flat box standing on edge its normal
    cup = model_parameters(np.array([0.040, 0.061, 0.041]), (0.83, 0.65), (0.0, 0.0), (0.0, 0.0), np.eye(4))
    blade = model_parameters(np.array([0.035, 0.002, 0.045]), (0.1, 0.1), (0.0, 0.0), (0.0, 0.0), np.eye(4))
    np.testing.assert_allclose(np.abs(symmetry_axes(np.array([cup, blade]))), [[0.0, 1.0, 0.0]] * 2, atol=1e-9)


def test_realistic_pairs_come_from_segmented_and_fitted_meshes():
    from gbc_plugins.selectors.realistic import realistic_samples

    x, y, tid = realistic_samples((TEMPLATES["hammer"],), variants=1, seed=0)
    assert x.shape[1] == PAIR_FEATURES and len(x) >= 2 and set(y) == {0.0, 1.0}
    assert (tid == 0).all()


def _tube_parts():
    """An open thick-walled tube (a cup without bottom): its inner wall, outer wall and rims as parts."""
    mesh = trimesh.creation.annulus(r_min=0.03, r_max=0.035, height=0.1, sections=48)
    obj = object_from_mesh(mesh, "tube")
    radial = mesh.triangles_center[:, :2] / np.linalg.norm(mesh.triangles_center[:, :2], axis=1, keepdims=True)
    facing = np.einsum("ij,ij->i", mesh.face_normals[:, :2], radial)
    labels = np.where(np.abs(mesh.face_normals[:, 2]) > 0.9, 2, np.where(facing < 0, 0, 1))  # 0 inner, 1 outer, 2 rims
    return obj, parts_from_segmentation(obj, Segmentation(labels, "by normals", {}))


def test_exposure_tells_a_cups_inner_wall_from_its_outside():
    from gbc_framework.exposure import exposures

    obj, parts = _tube_parts()
    e = dict(zip((p.label for p in parts), exposures(obj, parts, np.random.default_rng(0))))
    assert e[0] < 0.5 < e[1]  # inner wall: most rays hit the other side; outer wall: they escape
    assert e[1] > 0.9 and e[2] > 0.9


def test_exposure_turns_with_the_object():
    """The rays' tilts are set in the object's principal frame, so the same object turned and moved
    gets the same exposures from the same generator (they once followed the file's axes)."""
    from scipy.spatial.transform import Rotation

    from gbc_framework.exposure import exposures

    obj, parts = _tube_parts()
    mesh = trimesh.creation.annulus(r_min=0.03, r_max=0.035, height=0.1, sections=48)
    turn = Rotation.from_rotvec([0.7, -1.9, 0.5]).as_matrix()
    moved = object_from_mesh(trimesh.Trimesh(mesh.vertices @ turn.T + 0.2, mesh.faces, process=False), "tube")
    labels = np.empty(len(mesh.faces), dtype=np.int64)
    for p in parts:
        labels[p.face_ids] = p.label
    turned = parts_from_segmentation(moved, Segmentation(labels, "by normals", {}))
    a = exposures(obj, parts, np.random.default_rng(4))
    b = exposures(moved, turned, np.random.default_rng(4))
    np.testing.assert_allclose(b, a, atol=1e-9)
    assert a[0] < 0.5 < a[1]


def test_exposure_of_a_double_sided_surface_counts_the_side_that_faces_out():
    """Every face repeated with the other winding (a CAD export): not watertight, so each sample
    escapes on its better side; the outer wall stays reachable and the inner wall still is not."""
    from gbc_framework.exposure import exposures

    obj, parts = _tube_parts()
    mesh = obj.mesh
    double = object_from_mesh(
        trimesh.Trimesh(mesh.vertices, np.vstack([mesh.faces, mesh.faces[:, ::-1]]), process=False), "double"
    )
    assert not double.watertight
    n = len(mesh.faces)
    labels = np.concatenate([np.empty(n, dtype=np.int64)] * 2)
    for p in parts:
        labels[p.face_ids] = labels[np.asarray(p.face_ids) + n] = p.label
    doubled = parts_from_segmentation(double, Segmentation(labels, "by normals", {}))
    e = dict(zip((p.label for p in doubled), exposures(double, doubled, np.random.default_rng(0))))
    assert e[0] < 0.5 and e[1] > 0.9 and e[2] > 0.9


def test_parts_a_hand_cannot_reach_from_outside_do_not_compete():
    obj, parts = _tube_parts()
    prims = [Primitive(p.label, "cylinder", [0.03, 0.03, 0.05], np.eye(4)) for p in parts]
    sel = MLPSelector(MLPParams()).select(obj, parts, prims, _ctx())
    assert 0 not in sel.info["competing"] and sel.part_label != 0
    assert sel.info["exposure"][0] < 0.5
    everything = MLPSelector(MLPParams(min_exposure=0.0)).select(obj, parts, prims, _ctx())
    assert 0 in everything.info["competing"] and everything.info["exposure"] == {}


def test_round_robin_takes_the_part_with_the_best_mean_score():
    w = load_weights()
    kinds = ["cylinder", "bent_cylinder", "box", "sphere"]
    sizes = np.array([[0.04, 0.04, 0.05], [0.005, 0.005, 0.035], [0.01, 0.004, 0.05], [0.02, 0.02, 0.02]])
    winner, scores = tournament(kinds, sizes, w)
    assert scores.argmax() in range(4) and np.all((0 <= scores) & (scores <= 1))
    obj, parts = _tube_parts()
    prims = [Primitive(p.label, k, s, np.eye(4)) for p, k, s in zip(parts, kinds, sizes)]
    rr = MLPSelector(MLPParams(aggregate="round-robin", min_exposure=0.0)).select(obj, parts, prims, _ctx())
    assert rr.part_label == max(rr.scores, key=rr.scores.get)
    assert rr.info["aggregate"] == "round-robin"


def _margins(taper_gain=-0.2, taper=-0.1, bend_gain=-0.2, bend=-0.2):
    return {"taper_gain_margin": taper_gain, "taper_margin": taper, "bend_gain_margin": bend_gain, "bend_margin": bend}


def test_a_clear_fit_keeps_its_class_and_a_doubtful_one_spreads_over_its_neighbours():
    from gbc_plugins.selectors.class_uncertainty import SPREAD, class_distribution

    assert class_distribution("cylinder", (0.1, 1.0), _margins()) == [("cylinder", 1.0)]
    assert class_distribution("box", (0.1, 0.1), _margins()) == [("box", 1.0)]
    # ε2 at the cut: half box, half cylinder
    d = dict(class_distribution("cylinder", (0.1, 0.6), _margins()))
    assert d.keys() == {"box", "cylinder"} and d["box"] == pytest.approx(0.5)
    # a taper kept by a hair: tapered cylinder or cylinder, about evenly
    d = dict(class_distribution("tapered_cylinder", (0.3, 0.9), _margins(taper_gain=0.01, taper=0.5)))
    assert (
        d.keys() == {"tapered_cylinder", "cylinder"}
        and 0.5 < d["tapered_cylinder"] < 0.5 + 0.5 * 0.01 / SPREAD.gain + 1e-9
    )
    # both decisions doubtful: every combination, the fitted class the likeliest
    d = class_distribution("tapered_box", (0.3, 0.58), _margins(taper_gain=0.02, taper=0.3))
    assert d[0][0] == "tapered_box" and {k for k, _ in d} == {"tapered_box", "tapered_cylinder", "box", "cylinder"}
    assert sum(p for _, p in d) == pytest.approx(1.0)
    # fits without the fitter's decision figures (another fitter) and failed fits keep their class
    assert class_distribution("sphere", (0.6, 0.6), {}) == [("sphere", 1.0)]
    assert class_distribution("unknown", (1.0, 1.0), _margins()) == [("unknown", 1.0)]


def test_the_fitters_recorded_margins_give_back_its_class():
    from gbc_framework.records import PRIMITIVE_KINDS
    from gbc_plugins.primitives.sq_fit import FitOptions, fit_superquadric
    from gbc_plugins.primitives.sq_synthetic import random_model, synthetic_points
    from gbc_plugins.selectors.class_uncertainty import class_distribution

    rng = np.random.default_rng(4)
    for kind in PRIMITIVE_KINDS:
        fit = fit_superquadric(synthetic_points(random_model(kind, rng), 1500, rng, noise=0.004), FitOptions(), rng)
        m = fit.margins
        taper, bend = (
            m["taper_gain_margin"] > 0 and m["taper_margin"] > 0,
            m["bend_gain_margin"] > 0 and m["bend_margin"] > 0,
        )
        tapered = taper and (not bend or m["taper_gain"] >= m["bend_gain"])
        assert fit.kind.startswith("tapered") == tapered, (kind, fit.kind, m)
        assert fit.kind.startswith("bent") == (bend and not tapered), (kind, fit.kind, m)
        assert class_distribution(fit.kind, (fit.params[3], fit.params[4]), m)[0][0] == fit.kind, (kind, fit.kind, m)


def test_the_selector_averages_pair_probabilities_over_a_doubtful_fits_classes():
    from gbc_plugins.selectors.class_uncertainty import class_distribution
    from gbc_plugins.selectors.pair_model import beats

    w = load_weights()
    kinds = ["tapered_cylinder", "sphere", "box"]
    sizes = np.array([[0.013, 0.009, 0.057], [0.036, 0.008, 0.006], [0.01, 0.004, 0.05]])
    classes = [
        class_distribution("tapered_cylinder", (0.31, 0.88), _margins(taper_gain=0.02, taper=0.01)),
        [("sphere", 1.0)],
        class_distribution("box", (0.3, 0.55), _margins()),
    ]
    assert len(classes[0]) == 2 and len(classes[2]) == 2
    i, j = np.array([0, 0, 1, 1, 2, 2]), np.array([1, 2, 0, 2, 0, 1])
    mixed = beats(kinds, sizes, i, j, w, classes=classes)

    def alone(ka, kb, a, b):
        return beats([ka, kb], sizes[[a, b]], np.array([0]), np.array([1]), w)[0]

    expected = [
        sum(pa * pb * alone(ka, kb, a, b) for ka, pa in classes[a] for kb, pb in classes[b]) for a, b in zip(i, j)
    ]
    assert mixed == pytest.approx(expected)
    hard = beats(kinds, sizes, i, j, w, classes=[[(k, 1.0)] for k in kinds])
    assert hard == pytest.approx(beats(kinds, sizes, i, j, w))
    assert hard[0] == pytest.approx(alone("tapered_cylinder", "sphere", 0, 1))


def test_the_classes_each_part_competed_with_are_in_the_selection_info():
    obj, parts = _tube_parts()
    prims = [
        Primitive(parts[0].label, "cylinder", [0.03, 0.03, 0.05], np.eye(4), epsilon=(0.1, 1.0), margins=_margins()),
        Primitive(
            parts[1].label,
            "tapered_cylinder",
            [0.035, 0.035, 0.05],
            np.eye(4),
            epsilon=(0.3, 0.62),
            margins=_margins(taper_gain=0.01, taper=0.2),
        ),
        Primitive(parts[2].label, "box", [0.035, 0.035, 0.002], np.eye(4)),
    ]  # no fitter figures: its class stands
    sure = MLPSelector(MLPParams(min_exposure=0.0)).select(obj, parts, prims, _ctx())
    classes = {label: dict(c) for label, c in sure.info["classes"].items()}
    assert classes[parts[0].label] == {"cylinder": 1.0} and classes[parts[2].label] == {"box": 1.0}
    assert set(classes[parts[1].label]) == {"tapered_cylinder", "cylinder", "tapered_box", "box"}
    json.dumps(sure.info)
    hard = MLPSelector(MLPParams(min_exposure=0.0, class_uncertainty=False)).select(obj, parts, prims, _ctx())
    assert all(len(c) == 1 for c in hard.info["classes"].values())
    assert hard.scores != sure.scores
