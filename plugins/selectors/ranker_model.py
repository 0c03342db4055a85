"""The ``ranker`` selector's model: a score per part from its features (a small tanh MLP, or linear),
turned into the probability that people grasp it by a softmax over the object's parts, at a
temperature fitted on held-out families (:func:`fit_temperature`) so the probabilities are calibrated.

Trained listwise on labelled objects: the loss is the cross-entropy between the softmax and the
share of votes each part earns (:mod:`.labelled`), with an L2 penalty, minimised by L-BFGS. Pure
numpy and scipy: the weights are a few hundred numbers, inference is a few small products.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np
from scipy.optimize import minimize, minimize_scalar

from gbc_framework.errors import GBCError

from .part_features import NAMES, PART_FEATURE_VERSION

WEIGHTS_FILE = "ranker_selector.npz"


@dataclass(frozen=True, eq=False)
class RankerWeights:
    """Standardisation, the members' layers (``hidden`` 0 is a linear score) and the softmax's
    temperature (1: the raw scores; the ranking does not depend on it)."""

    mean: np.ndarray
    scale: np.ndarray
    layers: tuple[tuple[np.ndarray, ...], ...]
    meta: dict = field(default_factory=dict)
    temperature: float = 1.0

    def scores(self, features: np.ndarray) -> np.ndarray:
        """(n,) score of each part (the members' mean); higher is more graspable."""
        x = (np.asarray(features, dtype=float) - self.mean) / self.scale
        return np.mean([_score(layer, x) for layer in self.layers], axis=0)

    def probabilities(self, features: np.ndarray) -> np.ndarray:
        """(n,) probability that each of an object's parts is the one people grasp."""
        return softmax(self.scores(features) / self.temperature)

    def scores_of_fits(self, fits: Sequence[np.ndarray]) -> np.ndarray:
        """(n,) each part's mean score over several fits of the same parts (features in one order)."""
        return np.mean([self.scores(f) for f in fits], axis=0)

    def probabilities_of_fits(self, fits: Sequence[np.ndarray]) -> np.ndarray:
        """:meth:`probabilities` of the parts' mean scores over several fits."""
        return softmax(self.scores_of_fits(fits) / self.temperature)

    @property
    def fit_views(self) -> tuple[dict, ...]:
        """Primitives params of the second fits the model was trained on (none: the default fits only)."""
        return tuple(json.loads(v) for v in self.meta.get("fit_views", []))

    def with_temperature(self, temperature: float) -> "RankerWeights":
        return RankerWeights(self.mean, self.scale, self.layers, self.meta, float(temperature))

    def save(self, path: str | Path) -> None:
        arrays = {
            "mean": self.mean,
            "scale": self.scale,
            "version": np.array(PART_FEATURE_VERSION),
            "names": np.array(NAMES),
            "members": np.array(len(self.layers)),
            "temperature": np.array(self.temperature),
        }
        for m, layer in enumerate(self.layers):
            for k, a in enumerate(layer):
                arrays[f"m{m}_{k}"] = a
        arrays.update({f"meta_{k}": np.array(v) for k, v in self.meta.items()})
        with open(path, "wb") as fh:
            np.savez(fh, **arrays)


def default_weights_path() -> Path:
    return Path(__file__).resolve().parent / "data" / WEIGHTS_FILE


def load_weights(path: str | Path | None = None) -> RankerWeights:
    """Weights from a file written by :meth:`RankerWeights.save`; errors name the file."""
    path = Path(path) if path else default_weights_path()
    try:
        with np.load(path, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
    except (OSError, ValueError) as exc:
        raise GBCError(f"{path}: cannot read ranker weights: {exc}") from None
    if int(data.get("version", -1)) != PART_FEATURE_VERSION or tuple(data.get("names", ())) != NAMES:
        raise GBCError(
            f"{path}: ranker weights for part features version {int(data.get('version', -1))}, "
            f"this GBC computes version {PART_FEATURE_VERSION}: retrain with 'gbc train-ranker'"
        )
    layers = []
    for m in range(int(data["members"])):
        k, layer = 0, []
        while f"m{m}_{k}" in data:
            layer.append(data[f"m{m}_{k}"])
            k += 1
        layers.append(tuple(layer))
    meta = {k[5:]: v.item() if v.ndim == 0 else v.tolist() for k, v in data.items() if k.startswith("meta_")}
    temperature = float(data.get("temperature", 1.0))  # files before the calibration: the raw softmax
    if not all(
        np.isfinite(np.asarray(a, dtype=float)).all()
        for a in (data["mean"], data["scale"], *(a for layer in layers for a in layer))
    ) or not (np.isfinite(temperature) and temperature > 0):
        raise GBCError(
            f"{path}: the ranker weights hold NaN or infinite values (a corrupt file or a diverged training): "
            "retrain with 'gbc train-ranker'"
        )
    return RankerWeights(data["mean"], data["scale"], tuple(layers), meta, temperature)


def listwise_loss(scores: Sequence[np.ndarray], targets: Sequence[np.ndarray], weights: np.ndarray, t: float) -> float:
    """Weighted cross-entropy between each object's vote shares and the softmax of its scores / t."""
    total = 0.0
    for s, q, w in zip(scores, targets, weights):
        z = np.asarray(s, dtype=float) / t
        log_p = z - z.max() - np.log(np.exp(z - z.max()).sum())
        total -= w * float(q @ log_p)
    return total


def fit_temperature(scores: Sequence[np.ndarray], targets: Sequence[np.ndarray], weights: Sequence[float]) -> float:
    """The temperature (0.05 to 20) that makes softmax(score / t) best match the vote shares of
    objects whose scores come from a model that did not see them (held-out families)."""
    w = np.asarray(weights, dtype=float)
    res = minimize_scalar(
        lambda log_t: listwise_loss(scores, targets, w, float(np.exp(log_t))),
        bounds=(np.log(0.05), np.log(20.0)),
        method="bounded",
        options={"xatol": 1e-4},
    )
    return float(np.exp(res.x))


def softmax(s: np.ndarray) -> np.ndarray:
    e = np.exp(s - s.max())
    return e / e.sum()


def _score(layer: Sequence[np.ndarray], x: np.ndarray) -> np.ndarray:
    if len(layer) == 1:
        return x @ layer[0]
    w1, b1, w2 = layer
    return np.tanh(x @ w1 + b1) @ w2


def _unpack(theta: np.ndarray, hidden: int, f: int) -> tuple[np.ndarray, ...]:
    if hidden == 0:
        return (theta,)
    w1 = theta[: f * hidden].reshape(f, hidden)
    b1 = theta[f * hidden : f * hidden + hidden]
    w2 = theta[f * hidden + hidden :]
    return w1, b1, w2


def fit_ranker(
    groups: Sequence[np.ndarray],
    targets: Sequence[np.ndarray],
    hidden: int = 0,
    l2: float = 1.0,
    members: int = 1,
    seed: int = 0,
    weights: Sequence[float] | None = None,
) -> RankerWeights:
    """Fit on objects: ``groups[k]`` (n_k, features) features of object k's parts, ``targets[k]``
    (n_k,) its parts' vote shares (summing to 1), ``weights[k]`` its weight in the loss."""
    x_all = np.concatenate(groups)
    mean = x_all.mean(axis=0)
    scale = np.where(x_all.std(axis=0) > 1e-9, x_all.std(axis=0), 1.0)
    xs = [(g - mean) / scale for g in groups]
    w = np.ones(len(xs)) if weights is None else np.asarray(weights, dtype=float)
    w = w / w.sum()
    # all objects in one padded block: rows = objects, columns = parts (masked)
    width = max(len(x) for x in xs)
    n_features = x_all.shape[1]
    block = np.zeros((len(xs), width, n_features))
    mask = np.zeros((len(xs), width), dtype=bool)
    q = np.zeros((len(xs), width))
    for k, (x, t) in enumerate(zip(xs, targets)):
        block[k, : len(x)] = x
        mask[k, : len(x)] = True
        q[k, : len(x)] = t

    def loss(theta: np.ndarray) -> tuple[float, np.ndarray]:
        layer = _unpack(theta, hidden, n_features)
        if hidden == 0:
            s = block @ layer[0]
        else:
            h = np.tanh(block @ layer[0] + layer[1])
            s = h @ layer[2]
        s = np.where(mask, s, -np.inf)
        s_max = s.max(axis=1, keepdims=True)
        e = np.where(mask, np.exp(s - s_max), 0.0)
        z = e.sum(axis=1, keepdims=True)
        p = e / z
        log_p = np.where(mask, s - s_max - np.log(z), 0.0)
        value = -float((w[:, None] * q * log_p).sum()) + 0.5 * l2 * float(theta @ theta) / len(xs)
        g_s = w[:, None] * (p - q) * mask  # d loss / d score
        if hidden == 0:
            grad = np.einsum("kn,knf->f", g_s, block)
        else:
            g_w2 = np.einsum("kn,knh->h", g_s, h)
            g_h = g_s[..., None] * layer[2] * (1 - h**2)
            g_w1 = np.einsum("knh,knf->fh", g_h, block)
            g_b1 = g_h.sum(axis=(0, 1))
            grad = np.concatenate([g_w1.ravel(), g_b1, g_w2])
        return value, grad + l2 * theta / len(xs)

    size = n_features if hidden == 0 else n_features * hidden + 2 * hidden
    rng = np.random.default_rng(seed)
    layers = []
    for _ in range(members):
        theta0 = np.zeros(size) if hidden == 0 else rng.normal(0.0, 0.3, size)
        res = minimize(loss, theta0, jac=True, method="L-BFGS-B", options={"maxiter": 500})
        layers.append(_unpack(res.x, hidden, n_features))
        if hidden == 0:
            break  # convex: every member is the same
    return RankerWeights(
        mean,
        scale,
        tuple(tuple(np.asarray(a) for a in layer) for layer in layers),
        {"hidden": hidden, "l2": l2, "objects": len(xs)},
    )
