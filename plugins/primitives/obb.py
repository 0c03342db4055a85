"""Primitives ``obb``: each part as a box, its principal-axis bounding box (ablation baseline)."""

from __future__ import annotations

import time
from typing import Sequence

import numpy as np

from gbc_framework import NoParams, StagePlugin, hookimpl
from gbc_framework.records import ObjectModel, Part, Primitive
from gbc_framework.stages import RunContext

BOX_EPSILON = (0.1, 0.1)


def principal_box(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Half-sizes (3,) and pose (4×4) of the principal-axis box of ``points``; z is the longest axis."""
    mean = points.mean(axis=0)
    _, _, vt = np.linalg.svd(points - mean, full_matrices=False)
    axes = np.zeros((3, 3))
    axes[: len(vt)] = vt
    if len(vt) < 3:
        axes[2] = np.cross(axes[0], axes[1])
    axes = axes[[2, 1, 0]]  # rows: smallest, middle, largest variance -> x, y, z
    if np.linalg.det(axes) < 0:
        axes[0] = -axes[0]
    local = (points - mean) @ axes.T
    lo, hi = local.min(axis=0), local.max(axis=0)
    pose = np.eye(4)
    pose[:3, :3] = axes.T
    pose[:3, 3] = mean + ((lo + hi) / 2.0) @ axes
    return (hi - lo) / 2.0, pose


def box_surface_distance(points: np.ndarray, half: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """Unsigned distance of points to the surface of the box (half-sizes ``half`` at ``pose``)."""
    local = (points - pose[:3, 3]) @ pose[:3, :3]
    q = np.abs(local) - half
    outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
    inside = np.minimum(q.max(axis=1), 0.0)
    return np.abs(outside + inside)


class OBBFitter:
    """Fits a box to each part from the principal axes of its vertices."""

    def __init__(self, params: NoParams):
        self.params = params

    def fit(self, obj: ObjectModel, parts: Sequence[Part], ctx: RunContext) -> list[Primitive]:
        out = []
        for part in parts:
            start = time.perf_counter()
            pts = obj.mesh.vertices[np.unique(obj.mesh.faces[part.face_ids])]
            if len(pts) < 4:
                out.append(
                    Primitive(
                        part.label, "unknown", np.zeros(3), np.eye(4), reason=f"only {len(pts)} vertices", method="obb"
                    )
                )
                continue
            half, pose = principal_box(pts)
            dist = box_surface_distance(pts, half, pose)
            diag = float(np.linalg.norm(2 * half)) or 1.0
            out.append(
                Primitive(
                    part_label=part.label,
                    kind="box",
                    sizes=half,
                    pose=pose,
                    epsilon=BOX_EPSILON,
                    residual=float(np.sqrt(np.mean(dist**2))),
                    chamfer_rel=float(dist.mean() / diag),
                    fit_seconds=time.perf_counter() - start,
                    method="obb",
                )
            )
        return out


@hookimpl
def gbc_primitives():
    yield StagePlugin("obb", OBBFitter, NoParams, "principal-axis bounding box of each part, as a box (baseline)")
