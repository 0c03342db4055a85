"""Selector ``largest``: grasp the part with the largest surface area (ablation baseline)."""

from __future__ import annotations

from typing import Sequence

from gbc_framework import NoParams, StagePlugin, hookimpl
from gbc_framework.records import ObjectModel, Part, Primitive, Selection
from gbc_framework.stages import RunContext


class LargestSelector:
    """Scores each part by its area (m²)."""

    def __init__(self, params: NoParams):
        self.params = params

    def select(
        self, obj: ObjectModel, parts: Sequence[Part], primitives: Sequence[Primitive], ctx: RunContext
    ) -> Selection:
        scores = {p.label: float(p.area) for p in parts}
        best = max(scores, key=lambda k: (scores[k], -k))
        return Selection(best, scores, method="largest")


@hookimpl
def gbc_selectors():
    yield StagePlugin("largest", LargestSelector, NoParams, "the part with the largest surface area (baseline)")
