"""Training of the ``ranker`` selector: labelled objects (real ones and the segmented catalogue, see
:mod:`.labelled`) → per-part features and vote shares → :func:`.ranker_model.fit_ranker`, then the
softmax temperature from families held out of the training (:func:`train_calibrated`)."""

from __future__ import annotations

import json
from collections import Counter
from dataclasses import dataclass, replace
from typing import Sequence

import numpy as np

from gbc_framework.errors import GBCError

from .fit_views import FIT_VIEWS
from .labelled import SegmentedObject, read_labels, segment_all, segment_catalogue_all
from .mlp import MLPParams, MLPSelector
from .ranker import competing_features_of_fits
from .ranker_model import RankerWeights, fit_ranker, fit_temperature
from .surface_fragments import surface_fragments


@dataclass(frozen=True)
class TrainingSettings:
    hidden: int = 0
    """Hidden tanh units of the score (0: linear)."""
    l2: float = 1.0
    members: int = 1
    min_area_fraction: float = 0.01
    catalogue_weight: float = 0.5
    """Total weight of the catalogue objects against the real ones (1: as much as all of them)."""
    balance_families: bool = True
    """Every family of real objects weighs the same in the loss (21 mugs do not outvote 1 pan)."""
    fit_views: bool = False
    """Every object also trains the model with its parts fitted as FIT_VIEWS say (its weight shared
    among its views): the model leans less on one fitter's artefacts."""
    seed: int = 0


@dataclass(frozen=True, eq=False)
class Featurised:
    """One segmented object as the model sees it: the competing parts' labels, features and votes."""

    name: str
    family: str
    source: str
    labels: tuple[int, ...]
    features: np.ndarray
    votes: np.ndarray
    views: tuple[np.ndarray, ...] = ()
    """The same parts' features under each of the object's other fits (SegmentedObject.views)."""
    fragments: tuple[int, ...] = ()
    """Competing parts the selector passes over as surface fragments (:mod:`.surface_fragments`); the
    training keeps them, as parts nobody grasps."""


def featurise(segs: Sequence[SegmentedObject], settings: TrainingSettings, fragments: bool = False) -> list[Featurised]:
    """Features of every object's competing parts, with the exposure rays the selector would cast
    (its context's generator for that pipeline seed), under its fits and, with ``fit_views``, its
    other fits; with ``fragments``, also the parts the selector would pass over."""
    out = []
    pair_selector = MLPSelector(MLPParams())
    for s in segs:
        fits = [s.primitives, *(s.views if settings.fit_views else ())]
        rng = np.random.default_rng([s.seed, 2])
        competing, (features, *views) = competing_features_of_fits(
            s.obj, s.face_labels, s.parts, fits, rng, settings.min_area_fraction, pair_selector
        )
        index = {p.label: k for k, p in enumerate(s.parts)}
        labels = [p.label for p in competing]
        out.append(
            Featurised(
                s.item.name,
                s.item.family,
                s.item.source,
                tuple(labels),
                features,
                np.array([s.votes[index[p.label]] for p in competing]),
                tuple(views),
                tuple(surface_fragments(s.obj.mesh, s.face_labels, labels)) if fragments else (),
            )
        )
    return out


@dataclass(frozen=True, eq=False)
class TrainingSet:
    """What the model is fitted on: per object, its parts' features, vote shares, weight in the loss
    and family; real objects first, then the catalogue's."""

    groups: list[np.ndarray]
    targets: list[np.ndarray]
    weights: np.ndarray
    families: list[str]
    synthetic: np.ndarray


def training_set(data: Sequence[Featurised], settings: TrainingSettings) -> TrainingSet:
    """The objects some competing part of which earns votes, weighted per TrainingSettings: the real
    ones sum to 1 (each family alike when balanced), the catalogue's to ``catalogue_weight``."""
    usable = [d for d in data if d.votes.sum() > 0]
    real = [d for d in usable if d.source != "catalogue"]
    synthetic = [d for d in usable if d.source == "catalogue"]
    per_family = Counter(d.family for d in real)
    w_real = np.array([1.0 / per_family[d.family] if settings.balance_families else 1.0 for d in real])
    w_real = w_real / max(w_real.sum(), 1e-12)
    w_syn = np.full(len(synthetic), settings.catalogue_weight / max(len(synthetic), 1))
    objects, weights = real + synthetic, np.r_[w_real, w_syn]
    fits = [(d.features, *(d.views if settings.fit_views else ())) for d in objects]
    return TrainingSet(
        [f for views in fits for f in views],
        [d.votes / d.votes.sum() for d, views in zip(objects, fits) for _ in views],
        np.array([w / len(views) for w, views in zip(weights, fits) for _ in views]),
        [d.family for d, views in zip(objects, fits) for _ in views],
        np.array([k >= len(real) for k, views in enumerate(fits) for _ in views], dtype=bool),
    )


def object_scores(model: RankerWeights, data: Featurised, settings: TrainingSettings) -> np.ndarray:
    """Each competing part's score; with ``fit_views``, averaged over the object's fits, as the
    selector averages a part's scores over its two fits."""
    return model.scores_of_fits([data.features, *(data.views if settings.fit_views else ())])


def ranked_scores(model: RankerWeights, data: Featurised, settings: TrainingSettings) -> np.ndarray:
    """:func:`object_scores` with the parts the selector passes over at −inf: what it ranks by."""
    scores = np.asarray(object_scores(model, data, settings), dtype=float)
    return np.where([label in data.fragments for label in data.labels], -np.inf, scores)


def train_from_featurised(data: Sequence[Featurised], settings: TrainingSettings) -> RankerWeights:
    """Fit on the objects some competing part of which earns votes; weights per TrainingSettings."""
    t = training_set(data, settings)
    return fit_ranker(t.groups, t.targets, settings.hidden, settings.l2, settings.members, settings.seed, t.weights)


def family_folds(families: Sequence[str], k: int = 5) -> list[np.ndarray]:
    """Boolean test masks of a grouped k-fold in which a family never straddles two folds: the
    largest family first into the lightest fold."""
    count = Counter(families)
    bins: list[list[str]] = [[] for _ in range(k)]
    load = [0] * k
    for family in sorted(count, key=lambda f: (-count[f], f)):
        i = int(np.argmin(load))
        bins[i].append(family)
        load[i] += count[family]
    return [np.array([f in b for f in families]) for b in bins if b]


def held_out_scores(data: Sequence[Featurised], settings: TrainingSettings, folds: int = 5) -> list[np.ndarray]:
    """The scores of every real object some part of which earns votes (in ``data``'s order), each by
    a model trained without its family's fold; the catalogue is in every fold's training."""
    real = [d for d in data if d.source != "catalogue" and d.votes.sum() > 0]
    others = [d for d in data if d.source == "catalogue" or d.votes.sum() == 0]
    scores: list[np.ndarray] = [np.empty(0)] * len(real)
    for test in family_folds([d.family for d in real], folds):
        model = train_from_featurised([d for d, t in zip(real, test) if not t] + others, settings)
        for i in np.flatnonzero(test):
            scores[i] = object_scores(model, real[i], settings)
    return scores


def calibrate(model: RankerWeights, data: Sequence[Featurised], settings: TrainingSettings) -> RankerWeights:
    """``model`` (trained on ``data``) with the softmax temperature that calibrates the held-out
    families' probabilities (:func:`held_out_scores`; weighted as in training). A single family
    leaves nothing to hold out: temperature 1."""
    real = [d for d in data if d.source != "catalogue" and d.votes.sum() > 0]
    if len({d.family for d in real}) < 2:
        return model
    weights = training_set(real, replace(settings, fit_views=False)).weights  # one per held-out score
    targets = [d.votes / d.votes.sum() for d in real]
    return model.with_temperature(fit_temperature(held_out_scores(data, settings), targets, weights))


def train_calibrated(data: Sequence[Featurised], settings: TrainingSettings) -> RankerWeights:
    """:func:`train_from_featurised`, then :func:`calibrate`: what the shipped weights are."""
    return calibrate(train_from_featurised(data, settings), data, settings)


SHIPPED = TrainingSettings(hidden=4, members=10, l2=1.0, catalogue_weight=1.0, fit_views=True)
"""The settings of the shipped weights (chosen by grouped cross-validation; 10 members rather than 3 since
session 19, for choices that depend less on the training seed: benchmarks/RESULTS.md)."""
PIPELINE_SEEDS = (0, 1, 2)
"""Each real object is segmented and fitted with these pipeline seeds: three views of it."""


def train_ranker(
    label_files: Sequence[str],
    settings: TrainingSettings = SHIPPED,
    seeds: Sequence[int] = PIPELINE_SEEDS,
    catalogue_variants: int = 3,
    workers: int = 1,
) -> tuple[RankerWeights, dict]:
    """Segment and fit every labelled object (and the catalogue), then fit the ranker; the weights
    and figures on the training objects (they are not evidence: see benchmarks/selection_cv.py)."""
    items = read_labels(label_files)
    if not items:
        raise GBCError(f"{', '.join(map(str, label_files))}: no usable labelled objects")
    views = FIT_VIEWS if settings.fit_views else ()
    real = featurise(segment_all(items, seeds, workers, views=views), settings)
    catalogue = (
        featurise(segment_catalogue_all(workers, catalogue_variants, views=views), settings)
        if catalogue_variants
        else []
    )
    weights = train_calibrated(real + catalogue, settings)
    right = sum(d.votes[int(np.argmax(object_scores(weights, d, settings)))] == d.votes.max() > 0 for d in real)
    answerable = sum(d.votes.max() > 0 for d in real)
    meta = {
        **weights.meta,
        "real_objects": len(items),
        "pipeline_seeds": list(seeds),
        "catalogue_objects": len(catalogue),
        "fit_views": [json.dumps(v, sort_keys=True) for v in views],
        "training_right": int(right),
        "training_answerable": int(answerable),
        "sources": sorted({i.source for i in items}),
        "temperature": weights.temperature,
    }
    return RankerWeights(weights.mean, weights.scale, weights.layers, meta, weights.temperature), meta
