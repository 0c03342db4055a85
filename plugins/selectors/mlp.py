"""Selector ``mlp``: the part people would grasp, decided by a one-hidden-layer MLP trained on the
synthetic catalogue, two parts at a time (a tournament for objects of more than two parts).

Parts are considered in order of decreasing area; the first is the provisional winner and meets
each next part; the pair model's decision is made order-independent by averaging
P(A over B) and 1 − P(B over A). Parts below ``min_area_fraction`` of the surface (scan debris) do
not compete, nor do parts a hand can barely reach from outside (``min_exposure``: the inner wall
of a cup, see :mod:`gbc_framework.exposure`). A part whose fit failed (class ``unknown``) competes with a zero class vector and the
semi-axes of its bounding box (the documented fallback). A one-part object returns that part.
The score of each part is its mean probability of beating every other competing part.
"""
from __future__ import annotations

from typing import Literal, Sequence

import numpy as np
from pydantic import Field

from gbc_framework import PluginParams, StagePlugin, hookimpl
from gbc_framework.exposure import exposures
from gbc_framework.records import ObjectModel, Part, Primitive, Selection
from gbc_framework.stages import RunContext

from .class_uncertainty import class_distribution
from .features import pair_features, position_features
from .mlp_model import MLPWeights, load_weights


class MLPParams(PluginParams):
    weights: str | None = Field(None, description="weights file (.npz from 'gbc train-selector'); default: the shipped weights")
    min_area_fraction: float = Field(0.01, ge=0.0, lt=0.5, description="parts smaller than this fraction of the surface do not compete")
    aggregate: Literal["tournament", "round-robin"] = Field("tournament", description="round-robin: the part with the highest mean probability of beating every other; tournament: the paper's knockout (the winner meets the next part, in decreasing area)")
    class_uncertainty: bool = Field(True, description="average each pair's probability over the classes a doubtful fit could have had (fits near a class threshold flip with the fitter's seed); false: the fitted class only")
    min_exposure: float = Field(0.5, ge=0.0, le=1.0, description="parts a hand reaches less than this fraction of from outside (escaping rays) do not compete: a cup's inner wall; 0 disables")


def beats(kinds: Sequence[str], sizes: np.ndarray, i: np.ndarray, j: np.ndarray, w: MLPWeights,
          centroids: np.ndarray | None = None, params: np.ndarray | None = None,
          classes: Sequence[Sequence[tuple[str, float]]] | None = None) -> np.ndarray:
    """P(part i is grasped rather than part j), symmetrised over the pair order. ``centroids``
    (n, 3) and ``params`` (n, 15; NaN rows for parts without a model) give the position features;
    ``classes`` (per part, (class, probability) pairs, :func:`.class_uncertainty.class_distribution`)
    averages the probability over the classes a doubtful fit could have had instead of ``kinds``."""
    i, j = np.asarray(i, dtype=int), np.asarray(j, dtype=int)
    if classes is None:
        classes = [[(k, 1.0)] for k in kinds]
    # one row per (pair, class of i, class of j), weighted by the two classes' probabilities
    count = np.array([len(c) for c in classes])
    first = np.r_[0, np.cumsum(count)[:-1]]
    flat_kind = np.array([k for c in classes for k, _ in c])
    flat_prob = np.array([p for c in classes for _, p in c], dtype=float)
    block = count[i] * count[j]
    rows = np.repeat(np.arange(len(i)), block)
    t = np.arange(len(rows)) - np.repeat(np.cumsum(block) - block, block)
    ca = first[i[rows]] + t // count[j[rows]]
    cb = first[j[rows]] + t % count[j[rows]]
    ii, jj, ki, kj, weight = i[rows], j[rows], flat_kind[ca], flat_kind[cb], flat_prob[ca] * flat_prob[cb]
    rij = rji = aij = aji = None
    if centroids is not None and params is not None:
        rij, rji, aij, aji = position_features(centroids[ii], params[ii], centroids[jj], params[jj])
    ab = w.predict(pair_features(ki, sizes[ii], kj, sizes[jj], rij, rji, aij, aji))
    ba = w.predict(pair_features(kj, sizes[jj], ki, sizes[ii], rji, rij, aji, aij))
    return np.bincount(rows, weight * 0.5 * (ab + 1.0 - ba), minlength=len(i))


def tournament(kinds: Sequence[str], sizes: np.ndarray, w: MLPWeights, order: Sequence[int] | None = None,
               centroids: np.ndarray | None = None, params: np.ndarray | None = None,
               classes: Sequence[Sequence[tuple[str, float]]] | None = None) -> tuple[int, np.ndarray]:
    """Winner index and the round-robin score of every part."""
    n = len(kinds)
    if n == 1:
        return 0, np.ones(1)
    order = list(range(n)) if order is None else list(order)
    ii, jj = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    off = ii != jj
    p = np.full((n, n), 0.5)
    p[off] = beats(kinds, sizes, ii[off], jj[off], w, centroids, params, classes)
    winner = order[0]
    for challenger in order[1:]:
        if p[challenger, winner] > 0.5:
            winner = challenger
    return winner, p.sum(axis=1) / (n - 1) - 0.5 / (n - 1)


def part_description(part: Part, prim: Primitive | None) -> tuple[str, np.ndarray]:
    if prim is None or prim.kind == "unknown":
        return "unknown", np.maximum(part.extents / 2.0, 1e-6)
    return prim.kind, np.asarray(prim.sizes, dtype=float)


def _model_or_nan(prim: Primitive | None) -> np.ndarray:
    if prim is None or prim.kind == "unknown":
        return np.full(15, np.nan)
    return prim.parameters()


class MLPSelector:
    def __init__(self, params: MLPParams):
        self.params = params
        self.weights = load_weights(params.weights)

    def select(self, obj: ObjectModel, parts: Sequence[Part], primitives: Sequence[Primitive], ctx: RunContext) -> Selection:
        by_label = {p.part_label: p for p in primitives}
        total = sum(p.area for p in parts)
        competing = [p for p in parts if p.area >= self.params.min_area_fraction * total] or [max(parts, key=lambda p: p.area)]
        exposure = {}
        if self.params.min_exposure > 0 and len(competing) > 1:
            exposure = dict(zip((p.label for p in competing), exposures(obj, competing, ctx.rng).tolist()))
            competing = [p for p in competing if exposure[p.label] >= self.params.min_exposure] or [max(competing, key=lambda p: exposure[p.label])]
        competing.sort(key=lambda p: -p.area)
        fits = [by_label.get(p.label) for p in competing]
        desc = [part_description(p, f) for p, f in zip(competing, fits)]
        kinds = [d[0] for d in desc]
        sizes = np.array([d[1] for d in desc])
        centroids = np.array([p.centroid for p in competing])
        params = np.array([_model_or_nan(f) for f in fits])
        classes = [class_distribution(k, f.epsilon, f.margins) if self.params.class_uncertainty and f is not None else [(k, 1.0)]
                   for f, k in zip(fits, kinds)]
        winner, scores = tournament(kinds, sizes, self.weights, centroids=centroids, params=params, classes=classes)
        if self.params.aggregate == "round-robin":
            winner = int(np.argmax(scores))
        table = {p.label: 0.0 for p in parts}
        table.update({p.label: float(s) for p, s in zip(competing, scores)})
        info = {"competing": [p.label for p in competing], "kinds": kinds, "order": "decreasing area", "aggregate": self.params.aggregate, "exposure": exposure,
                "classes": {p.label: [[k, round(float(q), 4)] for k, q in c] for p, c in zip(competing, classes)}}
        return Selection(competing[winner].label, table, method="mlp", info=info)


@hookimpl
def gbc_selectors():
    yield StagePlugin("mlp", MLPSelector, MLPParams, "one-hidden-layer MLP trained on synthetic objects, pairwise tournament (the paper's selector)")
