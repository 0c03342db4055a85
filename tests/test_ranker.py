"""Selector ``ranker``: per-part features, the listwise model, its training data and the plugin."""

from __future__ import annotations

import json

import numpy as np
import pytest
import trimesh
from conftest import shared_path

from gbc_framework.errors import GBCError
from gbc_framework.examples import make_example
from gbc_framework.meshio import object_from_mesh
from gbc_framework.parts import parts_from_segmentation
from gbc_framework.stages import RunContext
from gbc_plugins.primitives.superquadric import SuperquadricFitter, SuperquadricParams
from gbc_plugins.segmenters.curvature import CurvatureParams, CurvatureSegmenter
from gbc_plugins.selectors.catalogue import TEMPLATES
from gbc_plugins.selectors.fit_views import FIT_VIEWS
from gbc_plugins.selectors.labelled import (
    family_of,
    part_votes,
    read_labels,
    segment_catalogue,
    segment_catalogue_all,
    segment_labelled,
)
from gbc_plugins.selectors.part_features import FINGER_GRIP, NAMES, PART_FEATURES, attachment, part_features
from gbc_plugins.selectors.ranker import RankerParams, RankerSelector
from gbc_plugins.selectors.ranker_model import fit_ranker, fit_temperature, load_weights, softmax
from gbc_plugins.selectors.ranker_training import (
    Featurised,
    TrainingSettings,
    family_folds,
    held_out_scores,
    train_calibrated,
    train_from_featurised,
    training_set,
)


def _segmented(mesh, name):
    obj = object_from_mesh(mesh, name)
    seg = CurvatureSegmenter(CurvatureParams()).segment(obj, RunContext(0, np.random.default_rng(0), "segmenter"))
    parts = parts_from_segmentation(obj, seg)
    prims = SuperquadricFitter(SuperquadricParams()).fit(
        obj, parts, RunContext(0, np.random.default_rng(1), "primitives")
    )
    return obj, seg, parts, prims


def test_a_loop_handle_meets_its_body_twice_and_a_knob_once():
    obj, seg, parts, _ = _segmented(make_example("mug"), "mug")
    assert len(parts) == 2
    handle, body = sorted(parts, key=lambda p: p.area)
    att = attachment(obj, seg.face_labels, [handle.label, body.label])
    assert att[0, 0] == 2 and att[0, 3] == 1  # two patches with the larger body: a loop
    assert att[1, 3] == 0  # the body meets its handle twice too, but the handle is not larger
    box, knob = trimesh.creation.box(extents=[0.2, 0.2, 0.2]), trimesh.creation.cylinder(0.012, 0.03, sections=48)
    knob.apply_translation([0.05, 0.05, 0.11])
    obj, seg, parts, _ = _segmented(trimesh.boolean.union([box, knob], engine="manifold"), "knob")
    small = min(parts, key=lambda p: p.area)
    assert attachment(obj, seg.face_labels, [small.label])[0, [0, 3]].tolist() == [1.0, 0.0]


def test_a_part_whose_boundary_is_many_small_pieces_counts_no_patch():
    """Twelve one-face islands cut the rest's boundary into twelve loops, each under PATCH_SHARE of it
    (a noisy scan's part among its fragments): no patch counts and nothing fails."""
    mesh = trimesh.creation.icosphere(subdivisions=3)
    labels = np.zeros(len(mesh.faces), dtype=np.int64)
    islands = np.linspace(0, len(mesh.faces) - 1, 12).astype(int)
    labels[islands] = np.arange(1, 13)
    obj = object_from_mesh(mesh, "islands")
    att = attachment(obj, labels, [0, 1])
    assert att[0, 0] == 0 and att[0, 2] == 12 and att[0, 3] == 0  # no patch, twelve neighbours, not a loop
    assert att[1, 0] == 1 and att[1, 2] == 1


def test_the_listwise_model_learns_a_rule_and_generalises_to_new_objects():
    """Objects whose grasped part is the one with the largest feature 5: a fit must rank it first on
    objects it never saw, with probabilities that sum to one."""
    rng = np.random.default_rng(0)

    def objects(n):
        feats, targets = [], []
        for _ in range(n):
            x = rng.normal(size=(int(rng.integers(2, 6)), PART_FEATURES))
            t = np.zeros(len(x))
            t[np.argmax(x[:, 5])] = 1.0
            feats.append(x)
            targets.append(t)
        return feats, targets

    train_x, train_t = objects(800)
    test_x, test_t = objects(100)
    for hidden in (0, 4):
        w = fit_ranker(train_x, train_t, hidden=hidden, l2=0.1)
        right = np.mean([np.argmax(w.scores(x)) == np.argmax(t) for x, t in zip(test_x, test_t)])
        assert right > 0.9, (hidden, right)
        assert w.probabilities(test_x[0]).sum() == pytest.approx(1.0)


def test_the_model_fits_any_number_of_features():
    """Feature variants (benchmarks/selection_tried.py) train with extra columns: the layers follow the data."""
    rng = np.random.default_rng(1)
    feats = [rng.normal(size=(3, PART_FEATURES + 2)) for _ in range(40)]
    targets = [np.eye(3)[int(np.argmax(x[:, -1]))] for x in feats]
    w = fit_ranker(feats, targets, hidden=4, l2=0.1, members=2)
    assert w.layers[0][0].shape == (PART_FEATURES + 2, 4)
    assert np.mean([np.argmax(w.scores(x)) == np.argmax(t) for x, t in zip(feats, targets)]) > 0.9


def test_templates_outside_the_catalogue_are_segmented_and_labelled_like_it():
    """segment_catalogue_all(templates=...) (the tried extra templates) votes for the template's grasp part."""
    mug = TEMPLATES["mug"]
    (seg,) = segment_catalogue_all(variants=1, templates=(mug,))
    assert seg.item.family == "mug" and seg.item.source == "catalogue"
    assert max(seg.votes) == 7.0 and ("handle",) in [seg.covers[k] for k in np.flatnonzero(seg.votes)]
    same = segment_catalogue(0, 0)  # the catalogue's own first template is the mug: the same object
    assert np.array_equal(same.face_labels, seg.face_labels)


def test_every_view_fits_the_same_parts_again_with_its_params():
    """A view of no params repeats the default fits exactly (the same context); FIT_VIEWS' fits are
    what the superquadric plugin with those params gives."""
    seg = segment_catalogue(0, 0, views=({}, *FIT_VIEWS))
    assert len(seg.views) == 2 and all(len(v) == len(seg.primitives) for v in seg.views)

    def same(a, b) -> bool:
        return a.kind == b.kind and all(
            np.array_equal(getattr(a, f), getattr(b, f)) for f in ("sizes", "pose", "epsilon", "taper", "bend")
        )

    assert all(same(a, b) for a, b in zip(seg.views[0], seg.primitives))
    fitter = SuperquadricFitter(SuperquadricParams(**FIT_VIEWS[0]))
    expected = fitter.fit(seg.obj, seg.parts, RunContext(0, np.random.default_rng([0, 0, 0, 1]), "primitives"))
    assert all(same(a, b) for a, b in zip(seg.views[1], expected))


def test_an_objects_weight_is_shared_among_its_fits_in_training():
    rng = np.random.default_rng(0)
    data = [
        Featurised(
            f"o{k}",
            "fam" + str(k % 2),
            "catalogue" if k == 3 else "src",
            (0, 1),
            rng.normal(size=(2, PART_FEATURES)),
            np.array([7.0, 0.0]),
            (rng.normal(size=(2, PART_FEATURES)),),
        )
        for k in range(4)
    ]
    one = training_set(data, TrainingSettings(catalogue_weight=0.5))
    both = training_set(data, TrainingSettings(catalogue_weight=0.5, fit_views=True))
    assert len(one.groups) == 4 and len(both.groups) == 8
    assert both.groups[1] is data[0].views[0] and both.families[:2] == ["fam0", "fam0"]
    np.testing.assert_allclose(both.weights[::2] + both.weights[1::2], one.weights)
    assert one.synthetic.tolist() == [False] * 3 + [True] and both.synthetic.tolist() == [False] * 6 + [True] * 2


def test_training_is_deterministic_and_weights_round_trip(tmp_path):
    rng = np.random.default_rng(1)
    data = [
        Featurised(
            f"o{k}",
            "fam" + str(k % 3),
            "src",
            tuple(range(3)),
            rng.normal(size=(3, PART_FEATURES)),
            np.array([7.0, 0.0, 0.0]),
        )
        for k in range(30)
    ]
    settings = TrainingSettings(hidden=4, members=2)
    a, b = train_from_featurised(data, settings), train_from_featurised(data, settings)
    assert all(np.array_equal(x, y) for la, lb in zip(a.layers, b.layers) for x, y in zip(la, lb))
    path = tmp_path / "w.npz"
    a.save(path)
    back = load_weights(path)
    np.testing.assert_array_equal(back.scores(data[0].features), a.scores(data[0].features))
    assert back.meta["hidden"] == 4 and back.temperature == 1.0
    a.with_temperature(1.7).save(path)
    assert load_weights(path).temperature == 1.7
    with np.load(path) as z:  # a file from before the calibration has no temperature: the raw softmax
        np.savez(path, **{k: z[k] for k in z.files if k != "temperature"})
    assert load_weights(path).temperature == 1.0


def test_the_temperature_recovers_how_overconfident_scores_are():
    """Vote shares drawn as softmax(score / 2.5): the fitted temperature is 2.5, whatever the weights."""
    rng = np.random.default_rng(2)
    scores = [rng.normal(0.0, 3.0, int(rng.integers(2, 6))) for _ in range(200)]
    targets = [softmax(s / 2.5) for s in scores]
    assert fit_temperature(scores, targets, np.full(200, 1 / 200)) == pytest.approx(2.5, rel=1e-3)
    assert fit_temperature(scores, targets, rng.uniform(0.1, 1.0, 200)) == pytest.approx(2.5, rel=1e-3)


def _featurised(n: int, families: int, rng, noise: float = 0.0) -> list[Featurised]:
    """Objects whose grasped part has the largest feature 0 (when ``noise`` lets it be seen)."""
    out = []
    for k in range(n):
        x = rng.normal(size=(3, PART_FEATURES))
        votes = np.zeros(3)
        votes[int(np.argmax(x[:, 0] + noise * rng.normal(size=3)))] = 7.0
        out.append(Featurised(f"o{k}", f"fam{k % families}", "src", (0, 1, 2), x, votes))
    return out


def test_family_folds_never_split_a_family_and_cover_every_object():
    families = ["mug"] * 7 + ["knife"] * 3 + ["pan"] * 2 + ["cup"] * 2 + ["bowl"] + ["jug"]
    masks = family_folds(families, 5)
    assert len(masks) == 5 and np.array_equal(np.sum(masks, axis=0), np.ones(len(families)))
    for m in masks:
        assert all(
            not (m[i] and not m[j])
            for i in range(len(families))
            for j in range(len(families))
            if families[i] == families[j]
        )


def test_calibration_keeps_the_ranking_and_softens_an_overconfident_model():
    """Noisy labels: the raw softmax is overconfident on held-out families, so the temperature is
    above 1; the choices are those of the uncalibrated model; held-out scores come from models that
    never saw the object's family."""
    rng = np.random.default_rng(3)
    data = _featurised(60, 6, rng, noise=1.0)
    settings = TrainingSettings(hidden=4, members=1, l2=0.01)
    raw, calibrated = train_from_featurised(data, settings), train_calibrated(data, settings)
    assert calibrated.temperature > 1.2
    for d in data:
        assert np.argmax(raw.probabilities(d.features)) == np.argmax(calibrated.probabilities(d.features))
        assert calibrated.probabilities(d.features).max() <= raw.probabilities(d.features).max() + 1e-12
    held = held_out_scores(data, settings)
    (first_fold, *_) = family_folds([d.family for d in data], 5)
    unseen = train_from_featurised([d for d, t in zip(data, first_fold) if not t], settings)
    k = int(np.flatnonzero(first_fold)[0])
    np.testing.assert_array_equal(held[k], unseen.scores(data[k].features))
    assert train_calibrated(_featurised(20, 1, rng), settings).temperature == 1.0  # one family: nothing held out


def test_weights_of_another_feature_version_are_refused_naming_the_file(tmp_path):
    path = tmp_path / "old.npz"
    np.savez(path, mean=np.zeros(3), scale=np.ones(3), version=np.array(0), names=np.array(["a"]), members=np.array(0))
    with pytest.raises(GBCError, match=r"old\.npz: ranker weights for part features version 0"):
        load_weights(path)
    with pytest.raises(GBCError, match="missing.npz: cannot read ranker weights"):
        load_weights(tmp_path / "missing.npz")


def test_a_shaft_too_thin_to_wrap_is_far_from_a_comfortable_grip_and_its_handle_near():
    # a screwdriver: a 15 mm handle and a 3 mm shaft, each 10 cm long, end to end
    handle = trimesh.creation.cylinder(0.015, 0.1, sections=64)
    shaft = trimesh.creation.cylinder(0.003, 0.1, sections=32)
    shaft.apply_translation([0.0, 0.0, 0.095])
    obj, seg, parts, prims = _segmented(trimesh.boolean.union([handle, shaft], engine="manifold"), "screwdriver")
    assert len(parts) == 2
    thick, thin = sorted(parts, key=lambda p: -p.area)
    x = part_features(obj, seg.face_labels, [thick, thin], prims, np.ones(2), np.zeros(2))
    grip = x[:, NAMES.index("grip_distance")]
    assert grip[0] == pytest.approx(abs(np.log(0.015 / FINGER_GRIP)), abs=0.1)
    assert grip[1] == pytest.approx(abs(np.log(0.003 / FINGER_GRIP)), abs=0.2)
    # the width against a grip, either way: the magnitude of the signed size feature
    assert grip.tolist() == np.abs(x[:, NAMES.index("log_width")]).tolist()


def test_the_shipped_ranker_takes_the_mugs_handle_and_ranks_every_competing_part():
    obj, seg, parts, prims = _segmented(make_example("mug"), "mug")
    sel = RankerSelector(RankerParams()).select(obj, parts, prims, RunContext(0, np.random.default_rng(2), "selector"))
    handle = min(parts, key=lambda p: p.area)
    assert sel.part_label == handle.label and sel.method == "ranker"
    assert sel.ranked() == tuple(label for label, _ in sel.info["ranking"]) and set(sel.ranked()) == {
        p.label for p in parts
    }
    assert sum(sel.scores.values()) == pytest.approx(1.0) and len(NAMES) == PART_FEATURES


def test_families_group_near_copies():
    assert family_of("tankard (beer mug)") == family_of("cup with handle (teacup)") == family_of("kettle") == "mug"
    assert family_of("bottle (glass, long neck)") == "bottle" and family_of("stacking cup (no handle)") == "container"
    assert family_of("pliers") == family_of("screwdriver") == "tool"


def test_a_part_earns_the_votes_of_the_one_labelled_part_it_covers():
    entry = {
        "parts": [
            {"part": "handle", "votes": 7, "face_ids": [0, 1, 2]},
            {"part": "body", "votes": 0, "face_ids": [3, 4, 5]},
        ]
    }
    labels = np.array([0, 0, 0, 1, 1, 1, 2])

    class P:
        def __init__(self, label):
            self.label = label

    votes, covers = part_votes(entry, labels, [P(0), P(1), P(2)])
    assert votes.tolist() == [7.0, 0.0, 0.0] and covers == (("handle",), ("body",), ())
    merged, _ = part_votes(entry, np.zeros(7, dtype=int), [P(0)])
    assert merged.tolist() == [0.0]  # a segment covering two labelled parts is never right


def test_a_real_labelled_object_is_segmented_as_the_pipeline_does():
    labels = shared_path("data", "objects", "labels.json")
    item = next(i for i in read_labels([labels]) if i.name == "graspit_mug")
    seg = segment_labelled(item, seed=0)
    assert item.family == "mug" and item.source == "graspit" and seg.answerable
    handle = [p for p, c in zip(seg.parts, seg.covers) if c == ("handle",)]
    assert len(handle) == 1 and seg.votes[list(seg.parts).index(handle[0])] == 7


def test_objects_are_segmented_for_training_even_when_the_rankers_weights_are_of_other_features(tmp_path):
    # after a change of the part features the shipped weights are refused: retraining must not need them
    old = tmp_path / "old.npz"
    np.savez(old, mean=np.zeros(3), scale=np.ones(3), version=np.array(0), names=np.array(["a"]), members=np.array(0))
    labels = shared_path("data", "objects", "labels.json")
    item = next(i for i in read_labels([labels]) if i.name == "graspit_mug")
    config = {"stages": {"selector": {"plugin": "ranker", "params": {"weights": str(old)}}}}
    seg = segment_labelled(item, seed=0, pipeline_config=config)
    assert seg.answerable and seg.parts and len(seg.primitives) == len(seg.parts)


@pytest.mark.slow
def test_the_training_command_trains_weights_the_plugin_loads(tmp_path):
    """``gbc train-ranker`` end to end on two real objects (the full training, on every shared
    object, is what benchmarks/selection_cv.py reproduces against the shipped weights)."""

    from gbc_framework.cli import main as gbc
    from gbc_framework.config import build_config
    from gbc_framework.manager import PluginManager

    root = shared_path("data", "objects")
    entries = [
        e for e in json.loads((root / "labels.json").read_text()) if e["name"] in ("graspit_mug", "ycb_032_knife")
    ]
    for e in entries:
        e["file"] = str(root / e["file"])
    labels = tmp_path / "labels.json"
    labels.write_text(json.dumps(entries))
    out = tmp_path / "ranker.npz"
    assert gbc(["train-ranker", str(labels), "--catalogue-variants", "0", "--workers", "1", "-o", str(out)]) == 0
    weights = load_weights(out)
    assert weights.meta["real_objects"] == 2 and weights.meta["catalogue_objects"] == 0
    assert [json.loads(v) for v in weights.meta["fit_views"]] == list(FIT_VIEWS)
    pm = PluginManager(autoload=False)
    choice = build_config({"stages": {"selector": {"plugin": "ranker", "params": {"weights": str(out)}}}}, pm).stages[
        "selector"
    ]
    assert choice.plugin.spec.factory(choice.params).weights.meta == weights.meta
    assert (
        gbc(["train-ranker", str(tmp_path / "none.json"), "-o", str(out)]) == 2
    )  # a missing labels file: one line, exit 2
