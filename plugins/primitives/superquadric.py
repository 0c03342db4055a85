"""Primitives ``superquadric``: each part fitted with a superquadric and classified into the paper's
7 models (box, cylinder, sphere, bent box, bent cylinder, tapered box, tapered cylinder).

A part that cannot be fitted (too few points, planar or collinear points, non-finite coordinates,
a solver failure) gets kind ``unknown`` with the reason, and the pipeline goes on.
"""

from __future__ import annotations

import os
import time
from dataclasses import fields
from typing import Literal, Sequence

import numpy as np
from pydantic import Field

from gbc_framework import PluginParams, StagePlugin, hookimpl
from gbc_framework.parts import surface_frame
from gbc_framework.records import ObjectModel, Part, Primitive
from gbc_framework.stages import RunContext
from gbc_framework.superquadric import ALPHA, E1, E2, KX, KY, K

from .sq_fit import FitOptions, fit_superquadric

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # small SVDs run far slower with several BLAS threads


class SuperquadricParams(PluginParams):
    model: Literal["deformable", "rigid"] = "deformable"
    """deformable: 15 parameters (tapering, bending) and 7 classes; rigid: plain 11-parameter superellipsoid"""
    cost: Literal["solina", "radial"] = "solina"
    """solina: √(a1a2a3)(F^ε1 − 1); radial: radial Euclidean distance"""
    loss: Literal["linear", "soft_l1", "huber", "cauchy"] = "soft_l1"
    """robust loss of least_squares (outliers, partial views)"""
    fit_points: int = Field(300, ge=20, le=20000)
    """points used by the solver (a random subset of the part)"""
    max_evaluations: int = Field(40, ge=5, le=1000)
    """solver budget per fit (function evaluations)"""
    deformation_gain: float = Field(0.25, ge=0.0, lt=1.0)
    """a deformation is kept when it lowers the mean distance by more than this fraction"""
    min_taper: float = Field(0.2, ge=0.0, le=1.0)
    """|K| a kept taper must reach"""
    min_bend: float = Field(0.3, ge=0.0, le=3.2)
    """bend angle k·a3 (rad) a kept bend must reach"""
    denoise_above: float = Field(0.006, ge=0.0, le=0.1)
    """estimated noise σ (fraction of the part's size) above which points are smoothed before fitting; 0 disables"""
    denoise_min_points: int = Field(0, ge=0)
    """parts with fewer points are never smoothed (sparse clean points can look noisy to the estimate; the segmenter's
    fit check uses 1000)"""
    max_points: int = Field(5000, ge=100)
    """parts with more vertices are subsampled to this many"""
    arc_tubes: bool = True
    """also fit a tube along a circular arc (a C-shaped handle) and keep it when it is nearer the points both ways by
    more than deformation_gain and describes them no worse (deformable model only)"""
    overreach_weight: float = Field(0.0, ge=0.0, le=10.0)
    """weight of a cost for a model reaching past the part's points on either side along its axes (0: off); keeps a
    sheet (a knife blade) from being fitted as one face of a far larger model; for whole surfaces, not partial views"""
    fit_frame: Literal["object", "file"] = "file"
    """axes the fits are made along: the object's principal axes (a turned object gets the same fits) or the file's"""


class SuperquadricFitter:
    """Fits each part's vertices (faces' centroids for tiny parts)."""

    def __init__(self, params: SuperquadricParams):
        self.params = params
        shared = {f.name: getattr(params, f.name) for f in fields(FitOptions) if f.name in type(params).model_fields}
        self.options = FitOptions(deformable=params.model == "deformable", **shared)

    def fit(self, obj: ObjectModel, parts: Sequence[Part], ctx: RunContext) -> list[Primitive]:
        return [self.fit_part(obj, part, ctx) for part in parts]

    def fit_part(self, obj: ObjectModel, part: Part, ctx: RunContext) -> Primitive:
        start = time.perf_counter()
        method = f"superquadric/{self.params.model}"
        try:
            pts, weights = part_points(obj, part, self.params.max_points, ctx.rng)
            frame = surface_frame(obj.mesh) if self.params.fit_frame == "object" else None
            fit = fit_superquadric(pts, self.options, ctx.rng, weights, frame)
        except (ValueError, np.linalg.LinAlgError, FloatingPointError) as exc:
            ctx.warn(f"part {part.label}: no primitive fitted ({exc})")
            return Primitive(
                part.label,
                "unknown",
                np.zeros(3),
                np.eye(4),
                reason=str(exc),
                method=method,
                fit_seconds=time.perf_counter() - start,
            )
        p = fit.params
        return Primitive(
            part_label=part.label,
            kind=fit.kind,
            sizes=p[:3],
            pose=fit.pose,
            epsilon=(float(p[E1]), float(p[E2])),
            taper=(float(p[KX]), float(p[KY])),
            bend=(float(p[K]), float(p[ALPHA])),
            residual=fit.residual,
            chamfer_rel=fit.chamfer_rel,
            fit_seconds=time.perf_counter() - start,
            margins=fit.margins,
            method=method,
        )


def part_points(
    obj: ObjectModel, part: Part, max_points: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """The part's points (:func:`face_points`) and the surface area each stands for."""
    return weighted_face_points(obj.mesh, part.face_ids, max_points, rng)


def weighted_face_points(
    mesh, face_ids: np.ndarray, max_points: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """The vertices of these faces (with the faces' centroids when there are few), at most
    ``max_points``, each with the area of the part around it: a third of each face's area goes to
    each of its corners (half to the centroid and half to the corners when centroids are added).
    The solver draws its points by these weights, so it sees the surface evenly however the mesh
    spaces its vertices (a bend's inner side, a cap's fan)."""
    faces = mesh.faces[face_ids]
    areas = mesh.area_faces[face_ids]
    verts, inverse = np.unique(faces, return_inverse=True)
    pts = mesh.vertices[verts]
    corner_share = 1.0 / 3.0
    extra = np.empty((0, 3))
    extra_w = np.empty(0)
    if len(pts) < 200:
        corner_share = 1.0 / 6.0
        extra, extra_w = mesh.triangles_center[face_ids], areas / 2.0
    weights = np.bincount(inverse.reshape(-1), np.repeat(areas * corner_share, 3), minlength=len(verts))
    pts, weights = np.vstack([pts, extra]), np.concatenate([weights, extra_w])
    if len(pts) > max_points:
        keep = rng.choice(len(pts), max_points, replace=False)
        pts, weights = pts[keep], weights[keep]
    return pts, weights


def face_points(mesh, face_ids: np.ndarray, max_points: int, rng: np.random.Generator) -> np.ndarray:
    """The vertices of these faces (with the faces' centroids when there are few), at most ``max_points``."""
    pts = mesh.vertices[np.unique(mesh.faces[face_ids])]
    if len(pts) < 200:  # coarse CAD parts: add face centroids so the fit sees the faces, not only corners
        pts = np.vstack([pts, mesh.triangles_center[face_ids]])
    if len(pts) > max_points:
        pts = pts[rng.choice(len(pts), max_points, replace=False)]
    return pts


@hookimpl
def gbc_primitives():
    yield StagePlugin(
        "superquadric",
        SuperquadricFitter,
        SuperquadricParams,
        "superquadric fit (Barr tapering and bending) classified into the paper's 7 shape classes",
    )
