"""Segmenter ``whole``: the whole object is one part (ablation baseline)."""

from __future__ import annotations

import numpy as np

from gbc_framework import NoParams, StagePlugin, hookimpl
from gbc_framework.records import ObjectModel, Segmentation
from gbc_framework.stages import RunContext


class WholeSegmenter:
    """Labels every face 0."""

    def __init__(self, params: NoParams):
        self.params = params

    def segment(self, obj: ObjectModel, ctx: RunContext) -> Segmentation:
        return Segmentation(np.zeros(obj.face_count, dtype=np.int64), method="whole")


@hookimpl
def gbc_segmenters():
    yield StagePlugin("whole", WholeSegmenter, NoParams, "the whole object as one part (baseline)")
