"""Selector ``mlp``: the part people would grasp, decided by a one-hidden-layer MLP trained on the
synthetic catalogue, two parts at a time (a tournament for objects of more than two parts).

Parts are considered in order of decreasing area; the first is the provisional winner and meets
each next part; the pair model's decision is made order-independent by averaging
P(A over B) and 1 − P(B over A). Parts below ``min_area_fraction`` of the surface (scan debris) do
not compete, nor do parts a hand can barely reach from outside (``min_exposure``: the inner wall
of a cup, see :mod:`gbc_framework.exposure`). A part whose fit failed (class ``unknown``) competes
with a zero class vector and the semi-axes of its bounding box (the documented fallback). A
one-part object returns that part. The score of each part is its mean probability of beating every other competing part.
"""

from __future__ import annotations

from typing import Literal, Mapping, Sequence

import numpy as np
from pydantic import Field

from gbc_framework import PluginParams, StagePlugin, hookimpl
from gbc_framework.exposure import exposures
from gbc_framework.records import ObjectModel, Part, Primitive, Selection
from gbc_framework.stages import RunContext

from .class_uncertainty import class_distribution
from .pair_model import fitted_parameters, load_weights, part_description, tournament


class MLPParams(PluginParams):
    weights: str | None = None
    """weights file (.npz from 'gbc train-selector'); default: the shipped weights"""
    min_area_fraction: float = Field(0.01, ge=0.0, lt=0.5)
    """parts smaller than this fraction of the surface do not compete"""
    aggregate: Literal["tournament", "round-robin"] = "tournament"
    """round-robin: the part with the highest mean probability of beating every other; tournament: the paper's knockout
    (the winner meets the next part, in decreasing area)"""
    class_uncertainty: bool = True
    """average each pair's probability over the classes a doubtful fit could have had (fits near a class threshold flip
    with the fitter's seed); false: the fitted class only"""
    min_exposure: float = Field(0.5, ge=0.0, le=1.0)
    """parts a hand reaches less than this fraction of from outside (escaping rays) do not compete: a cup's inner wall;
    0 disables"""


class MLPSelector:
    def __init__(self, params: MLPParams):
        self.params = params
        self.weights = load_weights(params.weights)

    def select(
        self,
        obj: ObjectModel,
        parts: Sequence[Part],
        primitives: Sequence[Primitive],
        ctx: RunContext,
        known_exposure: Mapping[int, float] | None = None,
    ) -> Selection:
        """``known_exposure``: exposures a caller already measured, by part label (the others are cast)."""
        by_label = {p.part_label: p for p in primitives}
        total = sum(p.area for p in parts)
        competing = [p for p in parts if p.area >= self.params.min_area_fraction * total] or [
            max(parts, key=lambda p: p.area)
        ]
        exposure = {}
        if self.params.min_exposure > 0 and len(competing) > 1:
            known = dict(known_exposure or {})
            missing = [p for p in competing if p.label not in known]
            if missing:
                known.update(zip((p.label for p in missing), exposures(obj, missing, ctx.rng).tolist()))
            exposure = {p.label: float(known[p.label]) for p in competing}
            competing = [p for p in competing if exposure[p.label] >= self.params.min_exposure] or [
                max(competing, key=lambda p: exposure[p.label])
            ]
        competing.sort(key=lambda p: -p.area)
        fits = [by_label.get(p.label) for p in competing]
        desc = [part_description(p, f) for p, f in zip(competing, fits)]
        kinds = [d[0] for d in desc]
        sizes = np.array([d[1] for d in desc])
        centroids = np.array([p.centroid for p in competing])
        params = np.array([fitted_parameters(f) for f in fits])
        classes = [
            class_distribution(k, f.epsilon, f.margins)
            if self.params.class_uncertainty and f is not None
            else [(k, 1.0)]
            for f, k in zip(fits, kinds)
        ]
        winner, scores = tournament(kinds, sizes, self.weights, centroids=centroids, params=params, classes=classes)
        if self.params.aggregate == "round-robin":
            winner = int(np.argmax(scores))
        table = {p.label: 0.0 for p in parts}
        table.update({p.label: float(s) for p, s in zip(competing, scores)})
        info = {
            "competing": [p.label for p in competing],
            "kinds": kinds,
            "order": "decreasing area",
            "aggregate": self.params.aggregate,
            "exposure": exposure,
            "classes": {p.label: [[k, round(float(q), 4)] for k, q in c] for p, c in zip(competing, classes)},
        }
        return Selection(competing[winner].label, table, method="mlp", info=info)


@hookimpl
def gbc_selectors():
    yield StagePlugin(
        "mlp",
        MLPSelector,
        MLPParams,
        "one-hidden-layer MLP trained on synthetic objects, pairwise tournament (the paper's selector)",
    )
