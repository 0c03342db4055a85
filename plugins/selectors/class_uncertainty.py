"""How sure a fit's class is: the classes a part could have taken, with probabilities.

The fitter's class is a chain of threshold decisions (cross-section ε2 and profile ε1 against
``ROUND``; a taper or bend kept when its gain and size pass the fitter's thresholds), and a part near
a threshold flips class with the fitter's random point subset: a spatula's handle came out as a
cylinder on two seeds and as a tapered cylinder on the third, which flipped the selector's choice.
Each decision is softened over the fitter's own seed-to-seed spread (``SPREAD``, measured on
catalogue meshes with 0.3 mm scan noise by ``benchmarks/selection.py``, rounded): a margin of 0 is
a coin flip, a margin of one spread or more is certain. The selector averages its pair probabilities over these classes.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from gbc_plugins.primitives.sq_fit import ROUND


@dataclass(frozen=True)
class FitSpread:
    """Seed-to-seed spread (one standard deviation) of the fitter's decision quantities."""

    epsilon: float = 0.11  # ε1, ε2
    gain: float = 0.12  # taper and bend gains (fraction of the rigid fit's distance)
    taper: float = 0.08  # |K|
    bend: float = 0.2  # bend angle k·a3 (rad)


SPREAD = FitSpread()
MIN_PROBABILITY = 0.02
"""Classes less likely than this are dropped (and the rest renormalised)."""


def _sure(margin: float, spread: float) -> float:
    """Probability that a decision whose quantity lies ``margin`` above its threshold is 'above':
    linear from 0.5 at the threshold to 1 one spread above (0 one spread below)."""
    return float(np.clip(0.5 + 0.5 * margin / spread, 0.0, 1.0))


def class_distribution(
    kind: str, epsilon: tuple[float, float], margins: Mapping[str, float], spread: FitSpread = SPREAD
) -> list[tuple[str, float]]:
    """(class, probability) pairs for a fitted part, most likely first. A fit without the
    decision figures (another fitter, a failed fit) keeps its class with probability 1."""
    needed = ("taper_gain_margin", "taper_margin", "bend_gain_margin", "bend_margin")
    if kind == "unknown" or not all(k in margins for k in needed):
        return [(kind, 1.0)]
    e1, e2 = float(epsilon[0]), float(epsilon[1])
    taper_ok = _sure(margins["taper_gain_margin"], spread.gain) * _sure(margins["taper_margin"], spread.taper)
    bend_ok = _sure(margins["bend_gain_margin"], spread.gain) * _sure(margins["bend_margin"], spread.bend)
    # when both qualify, the fitter keeps the one with the larger gain
    taper_first = margins["taper_gain_margin"] >= margins["bend_gain_margin"]
    if taper_first:
        p_taper, p_bend = taper_ok, (1.0 - taper_ok) * bend_ok
    else:
        p_taper, p_bend = (1.0 - bend_ok) * taper_ok, bend_ok
    deformations = {"": 1.0 - p_taper - p_bend, "tapered_": p_taper, "bent_": p_bend}
    p_box = _sure(ROUND - e2, spread.epsilon)
    p_sphere = _sure(e1 - ROUND, spread.epsilon)
    probs: dict[str, float] = {}
    for prefix, pd in deformations.items():
        probs[prefix + "box"] = pd * p_box
        if prefix:
            probs[prefix + "cylinder"] = pd * (1.0 - p_box)
        else:
            probs["cylinder"] = pd * (1.0 - p_box) * (1.0 - p_sphere)
            probs["sphere"] = pd * (1.0 - p_box) * p_sphere
    kept = {k: p for k, p in probs.items() if p >= MIN_PROBABILITY}  # never empty: 12 classes at most
    total = sum(kept.values())
    return sorted(((k, p / total) for k, p in kept.items()), key=lambda kp: -kp[1])
