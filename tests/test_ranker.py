"""Selector ``ranker``: per-part features, the listwise model, its training data and the plugin."""

from __future__ import annotations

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
from gbc_plugins.selectors.labelled import (
    family_of,
    part_votes,
    read_labels,
    segment_catalogue,
    segment_catalogue_all,
    segment_labelled,
)
from gbc_plugins.selectors.part_features import NAMES, PART_FEATURES, attachment
from gbc_plugins.selectors.ranker import RankerParams, RankerSelector
from gbc_plugins.selectors.ranker_model import fit_ranker, load_weights
from gbc_plugins.selectors.ranker_training import Featurised, TrainingSettings, train_from_featurised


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

    train_x, train_t = objects(200)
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
    assert back.meta["hidden"] == 4


def test_weights_of_another_feature_version_are_refused_naming_the_file(tmp_path):
    path = tmp_path / "old.npz"
    np.savez(path, mean=np.zeros(3), scale=np.ones(3), version=np.array(0), names=np.array(["a"]), members=np.array(0))
    with pytest.raises(GBCError, match=r"old\.npz: ranker weights for part features version 0"):
        load_weights(path)
    with pytest.raises(GBCError, match="missing.npz: cannot read ranker weights"):
        load_weights(tmp_path / "missing.npz")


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


@pytest.mark.slow
def test_the_training_command_trains_weights_the_plugin_loads(tmp_path):
    """``gbc train-ranker`` end to end on two real objects (the full training, on every shared
    object, is what benchmarks/selection_cv.py reproduces against the shipped weights)."""
    import json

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
    pm = PluginManager(autoload=False)
    choice = build_config({"stages": {"selector": {"plugin": "ranker", "params": {"weights": str(out)}}}}, pm).stages[
        "selector"
    ]
    assert choice.plugin.spec.factory(choice.params).weights.meta == weights.meta
    assert (
        gbc(["train-ranker", str(tmp_path / "none.json"), "-o", str(out)]) == 2
    )  # a missing labels file: one line, exit 2
