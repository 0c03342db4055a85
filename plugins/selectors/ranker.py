"""Selector ``ranker``: every part scored from its own features (:mod:`.part_features`) by a model
trained on real labelled objects and the segmented catalogue (:mod:`.ranker_model`); the parts are
ranked by the probability, a softmax over the object's parts, that people grasp them.

Parts below ``min_area_fraction`` of the surface (scan debris) do not compete. Weights trained on
second fits too (fits kept within their points) rank each competing part by its mean score over its
fit and a second one, made only where its fit reaches past its points (:mod:`.fit_views`), over
``fit_draws`` random draws of the fits' points, so that a choice does not hang on one draw. Parts that
lie on a larger neighbour's model (:mod:`.surface_fragments`: patches a noisy scan cut from a wall)
are passed over: they get no probability and come last in the selection's ``ranking``, which lists
the competing parts best first for stages that fall back to the next part when the first cannot be
grasped (a piece of a wall is still the object's surface).
"""

from __future__ import annotations

import copy
from typing import Collection, Sequence

import numpy as np
from pydantic import Field

from gbc_framework import PluginParams, StagePlugin, hookimpl
from gbc_framework.errors import GBCError
from gbc_framework.exposure import exposures
from gbc_framework.records import ObjectModel, Part, Primitive, Selection
from gbc_framework.stages import RunContext

from .fit_views import redraw, refit_reaching, view_fitter
from .mlp import MLPParams, MLPSelector
from .part_features import part_features
from .ranker_model import RankerWeights, load_weights, softmax
from .surface_fragments import surface_fragments


class RankerParams(PluginParams):
    weights: str | None = None
    """weights file (.npz from 'gbc train-ranker'); default: the shipped weights"""
    min_area_fraction: float = Field(0.01, ge=0.0, lt=0.5)
    """parts smaller than this fraction of the surface do not compete"""
    second_fits: bool = True
    """with weights trained on second fits: fit again the competing parts whose fit reaches past their points, and
    rank by the mean score over both fits (false: the pipeline's fits alone)"""
    fit_draws: int = Field(3, ge=1, le=10)
    """random draws of every competing part's fit (the first is the pipeline's, the others the default primitives
    stage's on other points), each with its second fits; parts are ranked by their mean score over all (1: the
    pipeline's draw alone)"""
    pass_over_fragments: bool = True
    """parts that lie on the model of a larger neighbour they share a boundary with (pieces of its surface) are not
    ranked"""


def competing_parts(parts: Sequence[Part], min_area_fraction: float) -> list[Part]:
    """Parts of at least ``min_area_fraction`` of the surface, largest first (the largest always)."""
    total = sum(p.area for p in parts)
    out = [p for p in parts if p.area >= min_area_fraction * total] or [max(parts, key=lambda p: p.area)]
    return sorted(out, key=lambda p: -p.area)


def competing_features_of_fits(
    obj: ObjectModel,
    face_labels: np.ndarray,
    parts: Sequence[Part],
    fits: Sequence[Sequence[Primitive]],
    rng: np.random.Generator,
    min_area_fraction: float,
    pair_selector: MLPSelector,
) -> tuple[list[Part], list[np.ndarray]]:
    """The competing parts and their features under each of several fits of the same parts (what the
    model sees, at run time and in training): the exposure rays are cast once for all the fits."""
    competing = competing_parts(parts, min_area_fraction)
    exposure = exposures(obj, competing, rng) if len(competing) > 1 else np.ones(len(competing))
    measured = dict(zip((p.label for p in competing), exposure.tolist()))
    out = []
    for primitives in fits:
        ctx = RunContext(0, copy.deepcopy(rng), "selector")  # every fit sees the generator as left by the rays
        pair = pair_selector.select(obj, parts, primitives, ctx, measured).scores
        out.append(
            part_features(
                obj, face_labels, competing, primitives, exposure, np.array([pair[p.label] for p in competing])
            )
        )
    return competing, out


def rank(
    weights: RankerWeights, competing: Sequence[Part], scores: np.ndarray, passed_over: Collection[int] = ()
) -> list[tuple[int, float]]:
    """(part label, probability) of the competing parts, most probable first (ties: larger part), but
    for those ``passed_over``; ``scores``: their mean scores over the fits (RankerWeights.scores_of_fits),
    the probabilities a softmax over the parts ranked (the largest part is never passed over)."""
    kept = [k for k, p in enumerate(competing) if p.label not in passed_over]
    prob = softmax(scores[kept] / weights.temperature)
    order = sorted(range(len(kept)), key=lambda i: -prob[i])
    return [(competing[kept[i]].label, float(prob[i])) for i in order]


def passed_over_order(competing: Sequence[Part], scores: np.ndarray, passed_over: Collection[int]) -> list[int]:
    """The labels of the competing parts ``passed_over``, best mean score first (ties: larger part):
    the fallbacks after the ranked parts."""
    order = sorted(range(len(competing)), key=lambda k: -scores[k])
    return [competing[k].label for k in order if competing[k].label in passed_over]


class RankerSelector:
    def __init__(self, params: RankerParams):
        self.params = params
        self.weights = load_weights(params.weights)
        self.pair_selector = MLPSelector(MLPParams())
        try:
            views = self.weights.fit_views if params.second_fits else ()
            self.refitters = [view_fitter(view) for view in views]
        except (ValueError, TypeError, GBCError) as exc:
            raise GBCError(f"ranker weights {params.weights or 'shipped'}: unusable fit_views ({exc})") from None
        self.redrawer = view_fitter({})

    def second_fits(
        self, obj: ObjectModel, parts: Sequence[Part], primitives: Sequence[Primitive], ctx: RunContext, draw: int = 0
    ) -> list[tuple[Primitive, ...]]:
        """The primitives under each second fit the weights were trained on: the competing parts whose
        fit reaches past their points fitted again (none with ``second_fits: false``)."""
        competing = competing_parts(parts, self.params.min_area_fraction)
        return [refit_reaching(fitter, obj, competing, primitives, ctx, draw) for fitter in self.refitters]

    def fits(
        self, obj: ObjectModel, parts: Sequence[Part], primitives: Sequence[Primitive], ctx: RunContext
    ) -> list[tuple[Primitive, ...]]:
        """Every fit the parts are scored under: the pipeline's, then ``fit_draws`` − 1 redraws of the
        competing parts, each followed by its second fits."""
        competing = competing_parts(parts, self.params.min_area_fraction)
        draws = [tuple(primitives)]
        draws += [redraw(self.redrawer, obj, competing, primitives, ctx, d) for d in range(1, self.params.fit_draws)]
        return [fit for d, drawn in enumerate(draws) for fit in (drawn, *self.second_fits(obj, parts, drawn, ctx, d))]

    def select(
        self, obj: ObjectModel, parts: Sequence[Part], primitives: Sequence[Primitive], ctx: RunContext
    ) -> Selection:
        face_labels = np.empty(len(obj.mesh.faces), dtype=np.int64)
        for p in parts:
            face_labels[p.face_ids] = p.label
        fits = self.fits(obj, parts, primitives, ctx)
        competing, features = competing_features_of_fits(
            obj, face_labels, parts, fits, ctx.rng, self.params.min_area_fraction, self.pair_selector
        )
        fragments = (
            surface_fragments(obj.mesh, face_labels, [p.label for p in competing])
            if self.params.pass_over_fragments
            else {}
        )
        scores = self.weights.scores_of_fits(features)
        ranking = rank(self.weights, competing, scores, fragments)
        fallbacks = passed_over_order(competing, scores, fragments)
        table = {p.label: 0.0 for p in parts}
        table.update(dict(ranking))
        first_draw = fits[1 : 1 + len(self.refitters)]  # the pipeline's draw's second fits
        refitted = sorted({p.part_label for fit in first_draw for p, q in zip(fit, primitives) if p is not q})
        info = {
            "competing": [p.label for p in competing],
            "ranking": [[label, round(prob, 4)] for label, prob in ranking],
            "second_fits": refitted,
            "fit_draws": self.params.fit_draws,
            "surface_fragments": {str(k): v for k, v in sorted(fragments.items())},
        }
        ordered = (*(label for label, _ in ranking), *fallbacks)
        return Selection(ranking[0][0], table, method="ranker", info=info, ranking=ordered)


@hookimpl
def gbc_selectors():
    yield StagePlugin(
        "ranker",
        RankerSelector,
        RankerParams,
        "per-part scores from size, shape, position and attachment, trained on real labelled objects; a ranked list",
    )
