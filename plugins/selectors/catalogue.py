"""The catalogue of synthetic objects: the model of how people choose the part they grasp.

Each template is an everyday object built from superquadric parts (one of the paper's 7 classes,
semi-axes in metres, the shape axis being z) with the part people take. It feeds the selector's
training (pairs of part descriptions, labelled with the human choice) and ``gbc example NAME``
(meshes: parts posed by simple attachment rules and merged by a boolean union). The table in
``docs/catalogue.md`` is generated from it (``gbc example --catalogue``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

from gbc_framework.superquadric import superquadric_mesh

Range = tuple[float, float]
SQUARENESS = {"box": (0.1, 0.1), "cylinder": (0.1, 1.0), "sphere": (1.0, 1.0)}


@dataclass(frozen=True)
class PartSpec:
    """One part: class, semi-axis ranges (a1, a2, a3; a3 along the shape axis), how it attaches."""

    name: str
    kind: str
    a1: Range
    a2: Range | None  # None: same as a1 (round cross-section)
    a3: Range
    attach: str = "main"  # main | top | bottom | side | opposite | across


@dataclass(frozen=True)
class Template:
    name: str
    parts: tuple[PartSpec, ...]
    grasp: tuple[str, ...]
    note: str = ""


def _p(name, kind, a1, a3, a2=None, attach="main"):
    return PartSpec(name, kind, a1, a2, a3, attach)


CATALOGUE: tuple[Template, ...] = (
    Template("mug", (_p("body", "cylinder", (0.03, 0.045), (0.04, 0.06)), _p("handle", "bent_cylinder", (0.004, 0.008), (0.03, 0.045), attach="side")), ("handle",)),
    Template("bucket", (_p("body", "tapered_cylinder", (0.1, 0.15), (0.1, 0.15)), _p("handle", "bent_cylinder", (0.003, 0.006), (0.14, 0.22), attach="top")), ("handle",)),
    Template("bag", (_p("body", "box", (0.15, 0.25), (0.12, 0.2), a2=(0.05, 0.1)), _p("handle", "bent_cylinder", (0.005, 0.01), (0.08, 0.15), attach="top")), ("handle",)),
    Template("cup", (_p("body", "tapered_cylinder", (0.03, 0.045), (0.03, 0.045)), _p("handle", "bent_cylinder", (0.003, 0.006), (0.015, 0.03), attach="side")), ("handle",)),
    Template("wine_glass", (_p("bowl", "sphere", (0.035, 0.045), (0.04, 0.055)), _p("stem", "cylinder", (0.003, 0.006), (0.025, 0.06), attach="bottom"),
                            _p("foot", "cylinder", (0.03, 0.04), (0.002, 0.004), attach="bottom")), ("stem",)),
    Template("champagne_flute", (_p("bowl", "tapered_cylinder", (0.02, 0.03), (0.05, 0.07)), _p("stem", "cylinder", (0.003, 0.006), (0.025, 0.06), attach="bottom"),
                                 _p("foot", "cylinder", (0.025, 0.035), (0.002, 0.004), attach="bottom")), ("stem",)),
    Template("brandy_glass", (_p("bowl", "sphere", (0.05, 0.065), (0.045, 0.06)), _p("stem", "cylinder", (0.004, 0.007), (0.01, 0.02), attach="bottom"),
                              _p("foot", "cylinder", (0.03, 0.04), (0.002, 0.004), attach="bottom")), ("bowl",)),
    Template("bottle", (_p("body", "cylinder", (0.03, 0.045), (0.08, 0.12)), _p("neck", "cylinder", (0.01, 0.015), (0.03, 0.05), attach="top")), ("body",)),
    Template("knife", (_p("handle", "box", (0.007, 0.012), (0.045, 0.06), a2=(0.004, 0.008)), _p("blade", "box", (0.01, 0.02), (0.05, 0.1), a2=(0.0008, 0.002), attach="top")), ("handle",)),
    Template("fork", (_p("handle", "box", (0.005, 0.008), (0.05, 0.07), a2=(0.002, 0.004)), _p("head", "box", (0.01, 0.015), (0.02, 0.03), a2=(0.001, 0.003), attach="top")), ("handle",)),
    Template("spoon", (_p("handle", "box", (0.004, 0.007), (0.05, 0.08), a2=(0.0015, 0.003)), _p("bowl", "sphere", (0.01, 0.015), (0.015, 0.022), a2=(0.004, 0.007), attach="top")), ("handle",)),
    Template("hammer", (_p("handle", "cylinder", (0.01, 0.016), (0.1, 0.16)), _p("head", "box", (0.012, 0.018), (0.05, 0.07), attach="across")), ("handle",)),
    Template("screwdriver", (_p("handle", "cylinder", (0.01, 0.016), (0.04, 0.06)), _p("shaft", "cylinder", (0.002, 0.004), (0.04, 0.08), attach="top")), ("handle",)),
    Template("pan", (_p("dish", "cylinder", (0.1, 0.14), (0.02, 0.03)), _p("handle", "box", (0.01, 0.015), (0.08, 0.12), a2=(0.006, 0.01), attach="side")), ("handle",)),
    Template("pot", (_p("body", "cylinder", (0.08, 0.12), (0.06, 0.1)), _p("handle", "bent_box", (0.005, 0.01), (0.02, 0.035), a2=(0.003, 0.006), attach="side"),
                     _p("handle2", "bent_box", (0.005, 0.01), (0.02, 0.035), a2=(0.003, 0.006), attach="opposite")), ("handle", "handle2")),
    Template("teapot", (_p("body", "sphere", (0.07, 0.09), (0.06, 0.08)), _p("handle", "bent_cylinder", (0.006, 0.01), (0.05, 0.07), attach="side"),
                        _p("spout", "tapered_cylinder", (0.008, 0.012), (0.04, 0.06), attach="opposite")), ("handle",)),
    Template("kettle", (_p("body", "tapered_cylinder", (0.07, 0.1), (0.08, 0.12)), _p("handle", "bent_cylinder", (0.008, 0.012), (0.06, 0.09), attach="top")), ("handle",)),
    Template("scissors", (_p("loops", "bent_cylinder", (0.003, 0.005), (0.03, 0.045), attach="main"), _p("blades", "box", (0.006, 0.01), (0.05, 0.08), a2=(0.001, 0.002), attach="top")), ("loops",)),
    Template("toothbrush", (_p("handle", "box", (0.005, 0.008), (0.07, 0.09), a2=(0.003, 0.005)), _p("head", "box", (0.005, 0.007), (0.012, 0.018), a2=(0.004, 0.007), attach="top")), ("handle",)),
    Template("pencil", (_p("body", "cylinder", (0.003, 0.004), (0.07, 0.09)), _p("tip", "tapered_cylinder", (0.003, 0.004), (0.008, 0.012), attach="top")), ("body",)),
    Template("flashlight", (_p("body", "cylinder", (0.012, 0.018), (0.06, 0.1)), _p("head", "tapered_cylinder", (0.02, 0.03), (0.015, 0.025), attach="top")), ("body",)),
    Template("jug", (_p("body", "tapered_cylinder", (0.05, 0.08), (0.08, 0.12)), _p("handle", "bent_cylinder", (0.006, 0.01), (0.05, 0.07), attach="side")), ("handle",)),
    Template("ladle", (_p("bowl", "sphere", (0.03, 0.045), (0.015, 0.025)), _p("handle", "cylinder", (0.004, 0.007), (0.1, 0.15), attach="top")), ("handle",)),
    Template("spatula", (_p("handle", "cylinder", (0.008, 0.012), (0.06, 0.09)), _p("blade", "box", (0.03, 0.04), (0.04, 0.06), a2=(0.001, 0.003), attach="top")), ("handle",)),
    Template("dumbbell", (_p("bar", "cylinder", (0.012, 0.016), (0.05, 0.07)), _p("weight", "cylinder", (0.04, 0.06), (0.015, 0.025), attach="top"),
                          _p("weight2", "cylinder", (0.04, 0.06), (0.015, 0.025), attach="bottom")), ("bar",)),
    Template("can", (_p("body", "cylinder", (0.03, 0.05), (0.05, 0.08)), _p("lid", "cylinder", (0.03, 0.05), (0.002, 0.005), attach="top")), ("body",),
             "no handle: the body is grasped"),
    Template("jar", (_p("body", "cylinder", (0.03, 0.06), (0.05, 0.09)), _p("lid", "cylinder", (0.032, 0.065), (0.006, 0.012), attach="top")), ("body",)),
    Template("bowl", (_p("body", "sphere", (0.06, 0.09), (0.025, 0.04)), _p("foot", "cylinder", (0.025, 0.04), (0.003, 0.006), attach="bottom")), ("body",)),
    Template("tumbler", (_p("body", "tapered_cylinder", (0.03, 0.045), (0.045, 0.07)), _p("base", "cylinder", (0.025, 0.04), (0.003, 0.008), attach="bottom")), ("body",)),
    Template("tin_can", (_p("body", "cylinder", (0.03, 0.05), (0.05, 0.08)), _p("rim", "bent_box", (0.002, 0.004), (0.1, 0.2), a2=(0.001, 0.003), attach="rim")),
             ("body",), "a rolled rim is a ring around the body, not a handle"),
    Template("rimmed_cup", (_p("body", "tapered_cylinder", (0.03, 0.045), (0.035, 0.05)), _p("rim", "bent_cylinder", (0.002, 0.004), (0.1, 0.2), attach="rim")),
             ("body",)),
    Template("chisel", (_p("handle", "cylinder", (0.012, 0.016), (0.05, 0.07)), _p("blade", "tapered_box", (0.01, 0.015), (0.04, 0.06), a2=(0.003, 0.005), attach="top")), ("handle",)),
    Template("paint_brush", (_p("handle", "cylinder", (0.006, 0.01), (0.08, 0.11)), _p("bristles", "tapered_box", (0.015, 0.03), (0.02, 0.03), a2=(0.004, 0.008), attach="top")), ("handle",)),
    Template("watering_can", (_p("body", "cylinder", (0.08, 0.11), (0.1, 0.14)), _p("handle", "bent_cylinder", (0.008, 0.012), (0.08, 0.12), attach="top"),
                              _p("spout", "tapered_cylinder", (0.008, 0.015), (0.1, 0.15), attach="side")), ("handle",)),
)
TEMPLATES = {t.name: t for t in CATALOGUE}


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
    from gbc_framework.superquadric import model_parameters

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
    from gbc_framework.superquadric import rotation_matrices

    k, alpha, a3 = params[7], params[8], params[2]
    offset = np.zeros(3)
    if k > 1e-9:
        gamma = k * a3
        offset = np.array([np.cos(alpha), np.sin(alpha), 0.0]) * (1.0 - np.sin(gamma) / gamma) / k
    return params[9:12] + rotation_matrices(params[12:15]) @ offset


def place_parts(template: Template, rng: np.random.Generator) -> list[PlacedPart]:
    """One variant with every part posed: the main part at the origin (z up), the others attached."""
    parts = sample_object(template, rng)
    a = parts[0].sizes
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
        placed.append(PlacedPart(part, params, _centroid(params)))
    return placed


def placed_mesh(placed: list[PlacedPart], n_eta: int = 60, n_omega: int = 96) -> trimesh.Trimesh:
    """One surface of the placed parts: their superquadric meshes (``n_eta`` × ``n_omega``) united."""
    meshes = [superquadric_mesh(p.params, n_eta, n_omega) for p in placed]
    return trimesh.boolean.union(meshes, engine="manifold") if len(meshes) > 1 else meshes[0]


def object_mesh(template: Template, rng: np.random.Generator) -> tuple[trimesh.Trimesh, list[PartInstance]]:
    """A mesh of one variant (the parts' union)."""
    placed = place_parts(template, rng)
    return placed_mesh(placed), [p.part for p in placed]


def catalogue_table() -> str:
    """The catalogue as a markdown table (the documented model of human choice)."""
    rows = ["| object | parts (class, semi-axes a1 × a2 × a3 in mm) | people grasp |", "|---|---|---|"]
    for t in CATALOGUE:
        cells = []
        for p in t.parts:
            a2 = p.a1 if p.a2 is None else p.a2
            cells.append(f"{p.name}: {p.kind} {p.a1[0]*1e3:g}–{p.a1[1]*1e3:g} × {a2[0]*1e3:g}–{a2[1]*1e3:g} × {p.a3[0]*1e3:g}–{p.a3[1]*1e3:g}")
        rows.append(f"| {t.name} | " + "; ".join(cells) + f" | {', '.join(t.grasp)} |")
    return "\n".join(rows)
