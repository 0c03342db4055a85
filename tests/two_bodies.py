"""Test helper: an object of two separate bodies, one part each, fitted by the default fitter."""

from __future__ import annotations

import numpy as np
import trimesh

from gbc_framework.meshio import object_from_mesh
from gbc_framework.parts import parts_from_segmentation
from gbc_framework.records import ObjectModel, Part, Primitive, Segmentation
from gbc_framework.stages import RunContext
from gbc_plugins.primitives.superquadric import SuperquadricFitter, SuperquadricParams


def two_body_object(
    first: trimesh.Trimesh, second: trimesh.Trimesh, name: str
) -> tuple[ObjectModel, list[Part], list[Primitive]]:
    """The object, its two parts (``first``'s faces, then ``second``'s) and their fits (seed 0, generator 1)."""
    obj = object_from_mesh(trimesh.util.concatenate([first, second]), name, bodies="all")
    labels = np.r_[np.zeros(len(first.faces), dtype=int), np.ones(len(second.faces), dtype=int)]
    parts = parts_from_segmentation(obj, Segmentation(labels, "test"))
    fits = SuperquadricFitter(SuperquadricParams()).fit(
        obj, parts, RunContext(0, np.random.default_rng(1), "primitives")
    )
    return obj, list(parts), list(fits)
