"""The pair model of the ``mlp`` selector, numpy only: its weights file, the description of a part it
sees, P(part A is grasped rather than part B), and the tournament over an object's parts.

The shipped model averages a few one-hidden-layer MLPs (``members``) trained from different draws
and initialisations (:mod:`.mlp_training`)."""

from __future__ import annotations

import json
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Sequence

import numpy as np

from gbc_framework.errors import GBCError
from gbc_framework.records import Part, Primitive

from .features import FEATURE_VERSION, PAIR_FEATURES, pair_features, position_features

WEIGHTS_NAME = "mlp_selector.npz"
WEIGHT_ARRAYS = ("w1", "b1", "w2", "b2", "mean", "scale")
"""The arrays of :class:`MLPWeights`, in field order."""


@dataclass(frozen=True)
class MLPWeights:
    """Weights of the pair model (M one-hidden-layer members: w1 (M, F, H), b1 (M, H), w2 (M, H),
    b2 (M,)) and what they were trained with."""

    w1: np.ndarray
    b1: np.ndarray
    w2: np.ndarray
    b2: np.ndarray
    mean: np.ndarray
    scale: np.ndarray
    meta: dict

    def __post_init__(self):  # a single network (2-D w1) is an ensemble of one
        if np.ndim(self.w1) == 2:
            object.__setattr__(self, "w1", np.asarray(self.w1)[None])
            object.__setattr__(self, "b1", np.asarray(self.b1)[None])
            object.__setattr__(self, "w2", np.asarray(self.w2)[None])
            object.__setattr__(self, "b2", np.atleast_1d(np.asarray(self.b2, dtype=float)))

    @property
    def members(self) -> int:
        return int(self.w1.shape[0])

    def predict(self, features: np.ndarray) -> np.ndarray:
        """P(first part of each pair is the grasp part), (N,): the members' mean."""
        x = (features - self.mean) / self.scale
        h = np.tanh(np.einsum("nf,mfh->mnh", x, self.w1) + self.b1[:, None, :])
        logits = np.einsum("mnh,mh->mn", h, self.w2) + self.b2[:, None]
        return (1.0 / (1.0 + np.exp(-logits))).mean(axis=0)

    def arrays(self) -> dict[str, np.ndarray | str]:
        """What :meth:`save` writes: the arrays by name, and the metadata as JSON."""
        return {name: getattr(self, name) for name in WEIGHT_ARRAYS} | {"meta": json.dumps(self.meta)}

    def save(self, path: str | Path) -> None:
        np.savez(path, **self.arrays())


def default_weights_path() -> Path:
    return Path(str(resources.files("gbc_plugins.selectors").joinpath("data", WEIGHTS_NAME)))


def load_weights(path: str | Path | None = None) -> MLPWeights:
    """Load a weights file; a missing file or another feature version is a clear error."""
    p = Path(path) if path else default_weights_path()
    if not p.exists():
        raise GBCError(f"{p}: selector weights not found (train them with 'gbc train-selector -o {p}')")
    try:
        data = np.load(p, allow_pickle=False)
        meta = json.loads(str(data["meta"]))
        weights = MLPWeights(*(data[name] for name in WEIGHT_ARRAYS), meta)
    except Exception as exc:
        raise GBCError(f"{p}: not a GBC selector weights file ({type(exc).__name__}: {exc})") from None
    if meta.get("feature_version") != FEATURE_VERSION or weights.w1.shape[1] != PAIR_FEATURES:
        raise GBCError(
            f"{p}: weights for feature version {meta.get('feature_version')} ({weights.w1.shape[1]} inputs); "
            f"this GBC expects version {FEATURE_VERSION} ({PAIR_FEATURES} inputs): retrain with 'gbc train-selector'"
        )
    if not all(np.isfinite(getattr(weights, name)).all() for name in WEIGHT_ARRAYS):
        raise GBCError(
            f"{p}: the weights hold NaN or infinite values (a corrupt file or a diverged training): retrain with "
            "'gbc train-selector'"
        )
    return weights


def beats(
    kinds: Sequence[str],
    sizes: np.ndarray,
    i: np.ndarray,
    j: np.ndarray,
    w: MLPWeights,
    centroids: np.ndarray | None = None,
    params: np.ndarray | None = None,
    classes: Sequence[Sequence[tuple[str, float]]] | None = None,
) -> np.ndarray:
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


def tournament(
    kinds: Sequence[str],
    sizes: np.ndarray,
    w: MLPWeights,
    order: Sequence[int] | None = None,
    centroids: np.ndarray | None = None,
    params: np.ndarray | None = None,
    classes: Sequence[Sequence[tuple[str, float]]] | None = None,
) -> tuple[int, np.ndarray]:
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
    """(class, semi-axes) the pair model sees: a failed fit is ``unknown`` with the bounding box's half extents."""
    if prim is None or prim.kind == "unknown":
        return "unknown", np.maximum(part.extents / 2.0, 1e-6)
    return prim.kind, np.asarray(prim.sizes, dtype=float)


def fitted_parameters(prim: Primitive | None) -> np.ndarray:
    """The 15 model parameters of a fit, NaN for a part without one."""
    if prim is None or prim.kind == "unknown":
        return np.full(15, np.nan)
    return prim.parameters()
