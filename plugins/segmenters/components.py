"""Segmenter ``components``: one part per connected surface component (ablation baseline)."""

from __future__ import annotations

import numpy as np
import trimesh
from pydantic import Field

from gbc_framework import PluginParams, StagePlugin, hookimpl
from gbc_framework.records import ObjectModel, Segmentation
from gbc_framework.stages import RunContext
from gbc_framework.surface import edge_adjacency


class ComponentsParams(PluginParams):
    min_area_fraction: float = Field(0.0, ge=0.0, lt=1.0)
    """components with less than this fraction of the total area join the nearest larger one"""


class ComponentsSegmenter:
    """Connected components of the face-adjacency graph (vertices merged), small ones absorbed."""

    def __init__(self, params: ComponentsParams):
        self.params = params

    def segment(self, obj: ObjectModel, ctx: RunContext) -> Segmentation:
        mesh = obj.mesh
        adjacency, _ = edge_adjacency(mesh.faces)  # repeated faces and non-manifold edges join too
        labels = trimesh.graph.connected_component_labels(adjacency, node_count=obj.face_count).astype(np.int64)
        areas = np.bincount(labels, weights=mesh.area_faces)
        small = areas < self.params.min_area_fraction * areas.sum()
        if small.any() and not small.all():
            counts = np.bincount(labels)
            centroids = (
                np.stack([np.bincount(labels, weights=mesh.triangles_center[:, i]) for i in range(3)], axis=1)
                / counts[:, None]
            )
            big = np.flatnonzero(~small)
            remap = np.arange(len(areas))
            gaps = np.linalg.norm(centroids[small][:, None, :] - centroids[big][None, :, :], axis=2)
            remap[small] = big[np.argmin(gaps, axis=1)]
            labels = remap[labels]
        return Segmentation(labels, method="components", info={"components": int(len(areas))})


@hookimpl
def gbc_segmenters():
    yield StagePlugin(
        "components", ComponentsSegmenter, ComponentsParams, "one part per connected surface component (baseline)"
    )
