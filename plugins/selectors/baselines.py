"""Baseline selectors for ablations: ``smallest``, ``most-elongated`` and ``random``."""

from __future__ import annotations

from typing import Sequence

import numpy as np

from gbc_framework import NoParams, StagePlugin, hookimpl
from gbc_framework.records import ObjectModel, Part, Primitive, Selection
from gbc_framework.stages import RunContext


def _pick(scores: dict[int, float], method: str) -> Selection:
    best = max(scores, key=lambda k: (scores[k], -k))
    return Selection(best, scores, method=method)


MIN_AREA_FRACTION = 0.01
"""Parts below this share of the surface (scan debris) do not compete in the shape baselines."""


class ShapeBaseline:
    """A baseline that scores every competing part by one shape figure and takes the highest."""

    method = ""

    def __init__(self, params: NoParams):
        pass

    def score(self, part: Part) -> float:
        raise NotImplementedError

    def select(
        self, obj: ObjectModel, parts: Sequence[Part], primitives: Sequence[Primitive], ctx: RunContext
    ) -> Selection:
        total = sum(p.area for p in parts)
        return _pick(
            {p.label: self.score(p) if p.area >= MIN_AREA_FRACTION * total else -np.inf for p in parts}, self.method
        )


class SmallestSelector(ShapeBaseline):
    """The part with the smallest area (of the parts above 1 % of the surface)."""

    method = "smallest"

    def score(self, part: Part) -> float:
        return -part.area


class MostElongatedSelector(ShapeBaseline):
    """The part whose principal extents are the most elongated (longest / middle)."""

    method = "most-elongated"

    def score(self, part: Part) -> float:
        return float(part.extents[0] / max(part.extents[1], 1e-9))


class RandomSelector:
    """A part drawn at random, weighted by nothing (the chance level)."""

    def __init__(self, params: NoParams):
        pass

    def select(
        self, obj: ObjectModel, parts: Sequence[Part], primitives: Sequence[Primitive], ctx: RunContext
    ) -> Selection:
        scores = {p.label: float(ctx.rng.random()) for p in parts}
        return _pick(scores, "random")


@hookimpl
def gbc_selectors():
    yield StagePlugin("smallest", SmallestSelector, NoParams, "the part with the smallest area (baseline)")
    yield StagePlugin("most-elongated", MostElongatedSelector, NoParams, "the most elongated part (baseline)")
    yield StagePlugin("random", RandomSelector, NoParams, "a random part (baseline)")
