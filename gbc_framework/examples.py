"""Procedurally generated example objects (metres), so demos and tests need no downloaded data.

Each object is a boolean union (manifold3d) of simple solids: one watertight, manifold surface with
real concave junctions between its parts, like a scanned object.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import trimesh
from trimesh.transformations import rotation_matrix

from .errors import GBCError


@dataclass(frozen=True)
class Example:
    """A named generator of an example object."""

    name: str
    build: Callable[[], trimesh.Trimesh]
    description: str


def _union(*meshes: trimesh.Trimesh) -> trimesh.Trimesh:
    out = trimesh.boolean.union(list(meshes), engine="manifold")
    out.fix_normals()
    return out


def _placed(mesh: trimesh.Trimesh, translate=(0.0, 0.0, 0.0), axis=None, angle: float = 0.0) -> trimesh.Trimesh:
    if axis is not None:
        mesh.apply_transform(rotation_matrix(angle, axis))
    mesh.apply_translation(translate)
    return mesh


def mug() -> trimesh.Trimesh:
    """A 10 cm mug: cylindrical body with a ring handle on its side."""
    body = trimesh.creation.cylinder(radius=0.04, height=0.10, sections=64)
    handle = trimesh.creation.torus(major_radius=0.03, minor_radius=0.007, major_sections=48, minor_sections=16)
    _placed(handle, (0.04, 0.0, 0.0), axis=[1, 0, 0], angle=np.pi / 2)
    return _union(body, handle)


def wine_glass() -> trimesh.Trimesh:
    """A wine glass: ellipsoidal bowl on a long thin stem and a flat foot."""
    bowl = trimesh.creation.icosphere(subdivisions=4, radius=1.0)
    bowl.apply_scale([0.04, 0.04, 0.05])
    _placed(bowl, (0.0, 0.0, 0.14))
    stem = _placed(trimesh.creation.cylinder(radius=0.0045, height=0.10, sections=32), (0.0, 0.0, 0.055))
    foot = _placed(trimesh.creation.cylinder(radius=0.035, height=0.006, sections=64), (0.0, 0.0, 0.003))
    return _union(bowl, stem, foot)


def hammer() -> trimesh.Trimesh:
    """A hammer: box head across the top of a cylindrical handle."""
    handle = _placed(trimesh.creation.cylinder(radius=0.014, height=0.28, sections=40), (0.0, 0.0, 0.14))
    head = _placed(trimesh.creation.box(extents=[0.11, 0.03, 0.03]), (0.0, 0.0, 0.29))
    return _union(handle, head)


def bottle() -> trimesh.Trimesh:
    """A bottle: wide cylindrical body, conical shoulder and a narrow neck (a solid of revolution)."""
    profile = np.array([[0.0, 0.0], [0.035, 0.0], [0.035, 0.155], [0.013, 0.205], [0.013, 0.25], [0.0, 0.25]])
    out = trimesh.creation.revolve(profile, sections=64)
    out.merge_vertices()
    out.fix_normals()
    return out


def spoon() -> trimesh.Trimesh:
    """A spoon: flattened ellipsoidal bowl at the end of a thin flat handle."""
    bowl = trimesh.creation.icosphere(subdivisions=3, radius=1.0)
    bowl.apply_scale([0.025, 0.018, 0.006])
    handle = _placed(trimesh.creation.box(extents=[0.13, 0.012, 0.004]), (0.085, 0.0, 0.0))
    return _union(bowl, handle)


def box() -> trimesh.Trimesh:
    """A 6 × 4 × 10 cm box (one part, no concavity)."""
    return trimesh.creation.box(extents=[0.06, 0.04, 0.10])


EXAMPLES: dict[str, Example] = {
    e.name: e
    for e in (
        Example("mug", mug, "10 cm mug with a ring handle (body + handle)"),
        Example("wine_glass", wine_glass, "wine glass (bowl + stem + foot)"),
        Example("hammer", hammer, "hammer (handle + head)"),
        Example("bottle", bottle, "bottle (body + shoulder + neck)"),
        Example("spoon", spoon, "spoon (bowl + handle)"),
        Example("box", box, "plain box, a single part"),
    )
}


def make_example(name: str) -> trimesh.Trimesh:
    """Build the example object ``name``; an unknown name lists the choices."""
    if name not in EXAMPLES:
        raise GBCError(f"unknown example {name!r}; choose one of: {', '.join(EXAMPLES)}")
    return EXAMPLES[name].build()
