"""Catalogue objects made concrete: a template's part sizes drawn from their ranges, the parts posed
by the template's attachment rules (with their superquadric models and centroids), and the object's
mesh (the parts merged by a boolean union)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

from gbc_framework.superquadric import (
    from_canonical,
    inside_outside,
    model_parameters,
    rotation_matrices,
    superquadric_mesh,
    to_canonical,
)
from gbc_framework.wrench import tangent_frames

from .catalogue import SQUARENESS, Template


@dataclass(frozen=True)
class PartInstance:
    """A sampled part: class and semi-axes (m)."""

    name: str
    kind: str
    sizes: np.ndarray
    attach: str


def sample_object(template: Template, rng: np.random.Generator) -> list[PartInstance]:
    """One variant of a template: semi-axes drawn uniformly from the ranges."""
    out = []
    for spec in template.parts:
        a1 = rng.uniform(*spec.a1)
        a2 = a1 * rng.uniform(0.9, 1.0) if spec.a2 is None else rng.uniform(*spec.a2)
        out.append(PartInstance(spec.name, spec.kind, np.array([a1, a2, rng.uniform(*spec.a3)]), spec.attach))
    return out


def _model(part: PartInstance, pose: np.ndarray) -> np.ndarray:
    """15 superquadric parameters of a part at ``pose``."""
    base = part.kind.split("_")[-1]
    eps = SQUARENESS[base]
    taper = (0.5, 0.5) if part.kind.startswith("tapered") else (0.0, 0.0)
    bend = (np.pi / 2 / part.sizes[2], 0.0) if part.kind.startswith("bent") else (0.0, 0.0)
    return model_parameters(part.sizes, eps, taper, bend, pose)


def _pose(rot: np.ndarray, at) -> np.ndarray:
    m = np.eye(4)
    m[:3, :3] = rot
    m[:3, 3] = at
    return m


@dataclass(frozen=True)
class PlacedPart:
    """A sampled part posed in the object: its 15 superquadric parameters and surface centroid."""

    part: PartInstance
    params: np.ndarray
    centroid: np.ndarray


def _centroid(params: np.ndarray) -> np.ndarray:
    """Surface centroid of a posed model: its origin, moved toward the centre of curvature for a
    bent part (a circular arc of half-angle γ has its centroid at (1/k)(1 − sin γ / γ) from the arc)."""
    k, alpha, a3 = params[7], params[8], params[2]
    offset = np.zeros(3)
    if k > 1e-9:
        gamma = k * a3
        offset = np.array([np.cos(alpha), np.sin(alpha), 0.0]) * (1.0 - np.sin(gamma) / gamma) / k
    return params[9:12] + rotation_matrices(params[12:15]) @ offset


def place_parts(template: Template, rng: np.random.Generator) -> list[PlacedPart]:
    """One variant with every part posed: the main part at the origin (z up), the others attached
    (reaching into the main part: one connected object, as the real ones are)."""
    parts = sample_object(template, rng)
    a = parts[0].sizes
    if parts[0].kind.startswith("bent"):  # a bent main part (scissors' loops): its axis ends where its arc does
        return _attached(parts, _model(parts[0], np.eye(4)))
    top, bottom = a[2], -a[2]
    flip = np.diag([1.0, -1.0, -1.0])  # z down
    about_y = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])  # z along x
    ring = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])  # canonical z → x, bend direction → y
    placed = []
    for part in parts:
        s = part.sizes
        reach = s[2] * (2.0 / np.pi if part.kind.startswith("bent") else 1.0)  # a bent part's chord is shorter
        alpha = None
        if part.attach == "main":
            pose = np.eye(4)
        elif part.attach == "top":
            pose = _pose(np.eye(3), [0.0, 0.0, top + reach * 0.9])
            top += 1.8 * reach
        elif part.attach == "bottom":
            pose = _pose(flip, [0.0, 0.0, bottom - reach * 0.9])
            bottom -= 1.8 * reach
        elif part.attach in ("side", "opposite"):
            sign = 1.0 if part.attach == "side" else -1.0
            if part.kind.startswith("bent"):
                # a handle: the arc's middle is the farthest point, its ends bend back to the body
                pose = _pose(np.eye(3), [sign * (a[0] + 0.9 * reach), 0.0, 0.0])
                alpha = np.pi if sign > 0 else 0.0
            else:
                rot = about_y if sign > 0 else about_y @ np.diag([-1.0, 1.0, -1.0])
                pose = _pose(rot, [sign * (a[0] + reach * 0.9), 0.0, 0.3 * a[2]])
        elif part.attach == "across":
            pose = _pose(about_y, [0.0, 0.0, top + s[0] * 0.8])
            top += 1.6 * s[0]
        elif part.attach == "rim":  # a ring around the top edge of the main part
            radius = float(a[0])
            part = PartInstance(part.name, part.kind, np.array([s[0], s[1], 0.97 * np.pi * radius]), part.attach)
            pose = _pose(ring, [0.0, -radius, top - s[0]])
        else:
            raise ValueError(f"unknown attachment {part.attach!r}")
        params = _model(part, pose)
        if part.attach == "rim":
            params[7] = 1.0 / float(a[0])
        if alpha is not None:
            params[8] = alpha
        if part.attach in ("side", "opposite") and placed:
            params = reach_into(placed[0].params, params, np.array([-sign, 0.0, 0.0]))
        placed.append(PlacedPart(part, params, _centroid(params)))
    return placed


def reach_into(main: np.ndarray, params: np.ndarray, toward: np.ndarray, steps: int = 40) -> np.ndarray:
    """``params`` moved along ``toward`` (unit, toward the main part) by the least step (of ``steps``,
    up to its own length) after which its surface enters the main part's (at both halves of a bent
    handle): a side handle beside a round body (a teapot's) would otherwise float. Unchanged when
    it enters it already."""
    surface = superquadric_mesh(params, 16, 24).vertices
    upper = to_canonical(surface, params)[:, 2] > 0.0
    groups = (upper, ~upper) if params[7] > 1e-9 else (np.ones(len(surface), dtype=bool),)
    offsets = surface - params[9:12]

    def enters(at: np.ndarray) -> bool:
        inside = inside_outside(to_canonical(offsets + at, main), main) < 1.0
        return all(inside[g].any() for g in groups)

    if enters(params[9:12]):
        return params
    for shift in np.linspace(0.0, 2.0 * params[2], steps + 1)[1:]:
        if enters(params[9:12] + shift * toward):
            moved = params.copy()
            moved[9:12] = params[9:12] + shift * toward
            return moved
    raise ValueError("a part cannot reach into the main part")


def _attached(parts: list[PartInstance], main: np.ndarray) -> list[PlacedPart]:
    """Parts posed on a bent main part: "top" parts continue its axis beyond its upper end."""
    placed = [PlacedPart(parts[0], main, _centroid(main))]
    end = from_canonical(np.array([[0.0, 0.0, main[2]]]), main)[0]  # the arc's upper end
    tangent = rotation_matrices(main[12:15]) @ np.array([np.cos(main[8]), np.sin(main[8]), 0.0])
    for part in parts[1:]:  # a half-circle arc (γ = π/2 at its ends) ends running along its bending direction
        if part.attach != "top" or abs(main[7] * main[2] - np.pi / 2) > 1e-9:
            raise ValueError(f"attachment {part.attach!r} on a bent main part")
        reach = part.sizes[2] * (2.0 / np.pi if part.kind.startswith("bent") else 1.0)
        t1, t2 = tangent_frames(tangent[None])
        params = _model(part, _pose(np.stack([t1[0], t2[0], tangent], axis=1), end + tangent * reach * 0.9))
        placed.append(PlacedPart(part, params, _centroid(params)))
        end = end + tangent * 1.8 * reach
    return placed


def placed_mesh(placed: list[PlacedPart], n_eta: int = 60, n_omega: int = 96) -> trimesh.Trimesh:
    """One surface of the placed parts: their superquadric meshes (``n_eta`` × ``n_omega``) united."""
    meshes = [superquadric_mesh(p.params, n_eta, n_omega) for p in placed]
    return trimesh.boolean.union(meshes, engine="manifold") if len(meshes) > 1 else meshes[0]


def object_mesh(template: Template, rng: np.random.Generator) -> tuple[trimesh.Trimesh, list[PartInstance]]:
    """A mesh of one variant (the parts' union)."""
    placed = place_parts(template, rng)
    return placed_mesh(placed), [p.part for p in placed]
