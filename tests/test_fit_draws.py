"""Redrawn fits (:func:`gbc_plugins.selectors.fit_views.redraw`): the ranker scores every competing
part under ``fit_draws`` random draws of its fit's points, so that its choice does not hang on one."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import trimesh
from two_bodies import two_body_object

from gbc_framework.stages import RunContext
from gbc_plugins.primitives.superquadric import SuperquadricParams
from gbc_plugins.selectors.fit_views import redraw, view_fitter
from gbc_plugins.selectors.ranker import RankerParams, RankerSelector, competing_features_of_fits
from gbc_plugins.selectors.ranker_model import load_weights, softmax


def _mug_like():
    """A cylinder body and a torus handle beside it: two parts with far more points than the fitter's
    fit_points, so each fit draws a random subset of them."""
    body = trimesh.creation.cylinder(radius=0.04, height=0.1, sections=96).subdivide().subdivide()
    handle = trimesh.creation.torus(major_radius=0.03, minor_radius=0.007, major_sections=64, minor_sections=24)
    handle.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))
    handle.apply_translation([0.075, 0.0, 0.0])
    return two_body_object(body, handle, "mug.stl")


def test_a_redraw_fits_every_part_again_on_other_points_and_is_reproducible():
    obj, parts, fits = _mug_like()
    assert all(len(np.unique(obj.mesh.faces[p.face_ids])) > 3 * SuperquadricParams().fit_points for p in parts)
    fitter = view_fitter({})
    ctx = RunContext(4, np.random.default_rng(0), "selector")
    first, second = (redraw(fitter, obj, parts, fits, ctx, d) for d in (1, 2))
    for a, b, c in zip(fits, first, second):
        assert a is not b and b is not c and a.kind != "unknown" and b.kind != "unknown"
        assert not np.array_equal(a.sizes, b.sizes) and not np.array_equal(b.sizes, c.sizes)
        assert b.sizes == pytest.approx(a.sizes, rel=0.2)  # another draw of the same surface
    again = redraw(fitter, obj, parts, fits, RunContext(4, np.random.default_rng(99), "selector"), 1)
    for b, b2 in zip(first, again):  # its generator is the run's seed, the draw and the part, not the caller's
        np.testing.assert_array_equal(b.sizes, b2.sizes)
        np.testing.assert_array_equal(b.pose, b2.pose)


def test_a_fit_made_by_another_method_is_not_redrawn():
    obj, parts, fits = _mug_like()
    foreign = [dataclasses.replace(f, method="someone-elses/fitter") for f in fits]
    out = redraw(view_fitter({}), obj, parts, foreign, RunContext(0, None, "selector"), 1)
    assert all(a is b for a, b in zip(out, foreign))


def test_the_ranker_scores_every_part_by_its_mean_over_all_draws_and_their_second_fits():
    obj, parts, fits = _mug_like()
    ranker = RankerSelector(RankerParams(fit_draws=3))
    ctx = RunContext(0, np.random.default_rng(2), "selector")
    all_fits = ranker.fits(obj, parts, fits, ctx)
    per_draw = 1 + len(ranker.refitters)
    assert len(all_fits) == 3 * per_draw and all_fits[0] == tuple(fits)
    one = RankerSelector(RankerParams(fit_draws=1)).fits(obj, parts, fits, ctx)
    assert len(one) == per_draw and all(
        np.array_equal(a.sizes, b.sizes) for fa, fb in zip(one, all_fits) for a, b in zip(fa, fb)
    )  # the first draw is what a one-draw ranker scores
    sel = ranker.select(obj, parts, fits, RunContext(0, np.random.default_rng(2), "selector"))
    assert sel.info["fit_draws"] == 3
    face_labels = np.zeros(len(obj.mesh.faces), dtype=np.int64)
    for p in parts:
        face_labels[p.face_ids] = p.label
    competing, features = competing_features_of_fits(
        obj, face_labels, parts, all_fits, np.random.default_rng(2), 0.01, ranker.pair_selector
    )
    weights = load_weights()
    expected = softmax(np.mean([weights.scores(f) for f in features], axis=0) / weights.temperature)
    assert [sel.scores[p.label] for p in competing] == pytest.approx(expected.tolist(), abs=1e-12)


def test_fit_draws_is_bounded():
    with pytest.raises(ValueError):
        RankerParams(fit_draws=0)
    with pytest.raises(ValueError):
        RankerParams(fit_draws=11)
