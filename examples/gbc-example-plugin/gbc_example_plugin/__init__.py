"""Example GBC plugin: segmenter ``slabs`` (equal slabs along the longest principal axis)."""

from __future__ import annotations

import numpy as np
from pydantic import Field

from gbc_framework import PluginParams, StagePlugin, hookimpl
from gbc_framework.records import Segmentation


class SlabsParams(PluginParams):
    count: int = Field(2, ge=1, le=64, description="number of slabs")


class SlabsSegmenter:
    def __init__(self, params: SlabsParams):
        self.count = params.count

    def segment(self, obj, ctx):
        centers = obj.mesh.triangles_center
        centred = centers - centers.mean(axis=0)
        axis = np.linalg.svd(centred, full_matrices=False)[2][0]
        t = centred @ axis
        edges = np.linspace(t.min(), t.max(), self.count + 1)[1:-1]
        return Segmentation(np.searchsorted(edges, t), method="slabs")


@hookimpl
def gbc_segmenters():
    yield StagePlugin(
        "slabs", SlabsSegmenter, SlabsParams, "equal slabs along the longest principal axis (example plugin)"
    )
