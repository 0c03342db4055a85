"""Second fits (:mod:`gbc_plugins.selectors.fit_views`): which parts the ranker fits again at run
time, and how it ranks a part over its two fits."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from two_bodies import two_body_object

from gbc_framework.errors import GBCError
from gbc_framework.stages import RunContext
from gbc_plugins.selectors.fit_views import FIT_VIEWS, reaches_past, refit_reaching, view_fitter
from gbc_plugins.selectors.ranker import RankerParams, RankerSelector, competing_features_of_fits
from gbc_plugins.selectors.ranker_model import RankerWeights, load_weights, softmax


def _blade_and_handle():
    """Two bodies, one part each: a CAD-like sagging blade (15 × 3 × 0.2 cm), whose default fit is a
    box about as wide as it is long, and a 10 × 2 × 2 cm handle a box fits."""
    blade = trimesh.creation.box(extents=[0.15, 0.03, 0.002]).subdivide().subdivide()
    vertices = blade.vertices.copy()
    vertices[:, 2] += 0.005 * (vertices[:, 0] / 0.075) ** 2
    blade.vertices = vertices
    handle = trimesh.creation.box(extents=[0.1, 0.02, 0.02]).subdivide().subdivide()
    handle.apply_translation([-0.14, 0.0, 0.0])
    return two_body_object(blade, handle, "knife.stl")


def test_only_a_fit_that_reaches_past_its_part_is_made_again_and_within_it():
    obj, parts, fits = _blade_and_handle()
    blade, handle = parts
    assert reaches_past(obj, blade, fits[0]) and not reaches_past(obj, handle, fits[1])
    ctx = RunContext(0, np.random.default_rng(2), "selector")
    second = refit_reaching(view_fitter(FIT_VIEWS[0]), obj, parts, fits, ctx)
    assert second[1] is fits[1]  # the handle keeps its fit
    blade_half = np.sort(np.ptp(obj.mesh.vertices[np.unique(obj.mesh.faces[blade.face_ids])], axis=0))[::-1] / 2
    assert np.sort(fits[0].sizes)[::-1][1] > 3 * blade_half[1]
    assert (np.sort(second[0].sizes)[::-1] <= 1.15 * blade_half).all()
    assert not reaches_past(obj, blade, second[0])


def test_a_parts_second_fit_does_not_depend_on_the_other_parts_or_the_callers_generator():
    obj, parts, fits = _blade_and_handle()
    fitter = view_fitter(FIT_VIEWS[0])
    both = refit_reaching(fitter, obj, parts, fits, RunContext(0, np.random.default_rng(2), "selector"))
    alone = refit_reaching(fitter, obj, parts[:1], fits, RunContext(0, np.random.default_rng(9), "selector"))
    np.testing.assert_array_equal(both[0].sizes, alone[0].sizes)
    np.testing.assert_array_equal(both[0].pose, alone[0].pose)


def test_the_ranker_ranks_by_the_mean_score_over_both_fits_and_says_which_parts_it_fitted_again():
    obj, parts, fits = _blade_and_handle()
    weights = load_weights()
    assert weights.fit_views == FIT_VIEWS
    face_labels = np.zeros(len(obj.mesh.faces), dtype=np.int64)
    for p in parts:
        face_labels[p.face_ids] = p.label
    ranker = RankerSelector(RankerParams(fit_draws=1))  # the pipeline's draw alone (tests/test_fit_draws.py: more)
    sel = ranker.select(obj, parts, fits, RunContext(0, np.random.default_rng(2), "selector"))
    assert sel.info["second_fits"] == [parts[0].label]
    second = refit_reaching(view_fitter(FIT_VIEWS[0]), obj, parts, fits, RunContext(0, None, "selector"))
    competing, features = competing_features_of_fits(
        obj, face_labels, parts, [fits, second], np.random.default_rng(2), 0.01, ranker.pair_selector
    )
    expected = softmax((weights.scores(features[0]) + weights.scores(features[1])) / 2 / weights.temperature)
    assert [sel.scores[p.label] for p in competing] == pytest.approx(expected.tolist(), abs=1e-12)
    alone = RankerSelector(RankerParams(second_fits=False, fit_draws=1)).select(
        obj, parts, fits, RunContext(0, np.random.default_rng(2), "selector")
    )
    assert alone.info["second_fits"] == []
    assert [alone.scores[p.label] for p in competing] == pytest.approx(weights.probabilities(features[0]).tolist())


def test_the_mean_over_fits_of_one_fit_is_that_fits_probabilities():
    weights = load_weights()
    x = np.random.default_rng(0).normal(size=(3, len(weights.mean)))
    np.testing.assert_allclose(weights.probabilities_of_fits([x]), weights.probabilities(x))
    np.testing.assert_allclose(weights.probabilities_of_fits([x, x]), weights.probabilities(x))


@pytest.mark.parametrize("views", [["{not json"], ['{"overreach_weight": -1}'], ['["a list"]']])
def test_weights_naming_unusable_second_fits_are_refused_in_one_line(tmp_path, views):
    w = load_weights()
    path = tmp_path / "bad.npz"
    RankerWeights(w.mean, w.scale, w.layers, {**w.meta, "fit_views": views}, w.temperature).save(path)
    with pytest.raises(GBCError, match="unusable fit_views") as info:
        RankerSelector(RankerParams(weights=str(path)))
    assert "\n" not in str(info.value)
    RankerSelector(RankerParams(weights=str(path), second_fits=False))  # the pipeline's fits alone need none
