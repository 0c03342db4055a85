"""The catalogue of synthetic objects: the model of how people choose the part they grasp.

Each template is an everyday object built from superquadric parts (one of the paper's 7 classes,
semi-axes in metres, the shape axis being z) with the part people take. It feeds the selector's
training (pairs of part descriptions, labelled with the human choice) and ``gbc example NAME``
(meshes: parts posed by simple attachment rules and merged by a boolean union). The table in
``docs/catalogue.md`` is generated from it (``gbc example --catalogue``).
"""

from __future__ import annotations

from dataclasses import dataclass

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
    Template(
        "mug",
        (
            _p("body", "cylinder", (0.03, 0.045), (0.04, 0.06)),
            _p("handle", "bent_cylinder", (0.004, 0.008), (0.03, 0.045), attach="side"),
        ),
        ("handle",),
    ),
    Template(
        "bucket",
        (
            _p("body", "tapered_cylinder", (0.1, 0.15), (0.1, 0.15)),
            _p("handle", "bent_cylinder", (0.003, 0.006), (0.14, 0.22), attach="top"),
        ),
        ("handle",),
    ),
    Template(
        "bag",
        (
            _p("body", "box", (0.15, 0.25), (0.12, 0.2), a2=(0.05, 0.1)),
            _p("handle", "bent_cylinder", (0.005, 0.01), (0.08, 0.15), attach="top"),
        ),
        ("handle",),
    ),
    Template(
        "cup",
        (
            _p("body", "tapered_cylinder", (0.03, 0.045), (0.03, 0.045)),
            _p("handle", "bent_cylinder", (0.003, 0.006), (0.015, 0.03), attach="side"),
        ),
        ("handle",),
    ),
    Template(
        "wine_glass",
        (
            _p("bowl", "sphere", (0.035, 0.045), (0.04, 0.055)),
            _p("stem", "cylinder", (0.003, 0.006), (0.025, 0.06), attach="bottom"),
            _p("foot", "cylinder", (0.03, 0.04), (0.002, 0.004), attach="bottom"),
        ),
        ("stem",),
    ),
    Template(
        "champagne_flute",
        (
            _p("bowl", "tapered_cylinder", (0.02, 0.03), (0.05, 0.07)),
            _p("stem", "cylinder", (0.003, 0.006), (0.025, 0.06), attach="bottom"),
            _p("foot", "cylinder", (0.025, 0.035), (0.002, 0.004), attach="bottom"),
        ),
        ("stem",),
    ),
    Template(
        "brandy_glass",
        (
            _p("bowl", "sphere", (0.05, 0.065), (0.045, 0.06)),
            _p("stem", "cylinder", (0.004, 0.007), (0.01, 0.02), attach="bottom"),
            _p("foot", "cylinder", (0.03, 0.04), (0.002, 0.004), attach="bottom"),
        ),
        ("bowl",),
    ),
    Template(
        "bottle",
        (
            _p("body", "cylinder", (0.03, 0.045), (0.08, 0.12)),
            _p("neck", "cylinder", (0.01, 0.015), (0.03, 0.05), attach="top"),
        ),
        ("body",),
    ),
    Template(
        "knife",
        (
            _p("handle", "box", (0.007, 0.012), (0.045, 0.06), a2=(0.004, 0.008)),
            _p("blade", "box", (0.01, 0.02), (0.05, 0.1), a2=(0.0008, 0.002), attach="top"),
        ),
        ("handle",),
    ),
    Template(
        "fork",
        (
            _p("handle", "box", (0.005, 0.008), (0.05, 0.07), a2=(0.002, 0.004)),
            _p("head", "box", (0.01, 0.015), (0.02, 0.03), a2=(0.001, 0.003), attach="top"),
        ),
        ("handle",),
    ),
    Template(
        "spoon",
        (
            _p("handle", "box", (0.004, 0.007), (0.05, 0.08), a2=(0.0015, 0.003)),
            _p("bowl", "sphere", (0.01, 0.015), (0.015, 0.022), a2=(0.004, 0.007), attach="top"),
        ),
        ("handle",),
    ),
    Template(
        "hammer",
        (
            _p("handle", "cylinder", (0.01, 0.016), (0.1, 0.16)),
            _p("head", "box", (0.012, 0.018), (0.05, 0.07), attach="across"),
        ),
        ("handle",),
    ),
    Template(
        "screwdriver",
        (
            _p("handle", "cylinder", (0.01, 0.016), (0.04, 0.06)),
            _p("shaft", "cylinder", (0.002, 0.004), (0.04, 0.08), attach="top"),
        ),
        ("handle",),
    ),
    Template(
        "pan",
        (
            _p("dish", "cylinder", (0.1, 0.14), (0.02, 0.03)),
            _p("handle", "box", (0.01, 0.015), (0.08, 0.12), a2=(0.006, 0.01), attach="side"),
        ),
        ("handle",),
    ),
    Template(
        "pot",
        (
            _p("body", "cylinder", (0.08, 0.12), (0.06, 0.1)),
            _p("handle", "bent_box", (0.005, 0.01), (0.02, 0.035), a2=(0.003, 0.006), attach="side"),
            _p("handle2", "bent_box", (0.005, 0.01), (0.02, 0.035), a2=(0.003, 0.006), attach="opposite"),
        ),
        ("handle", "handle2"),
    ),
    Template(
        "teapot",
        (
            _p("body", "sphere", (0.07, 0.09), (0.06, 0.08)),
            _p("handle", "bent_cylinder", (0.006, 0.01), (0.05, 0.07), attach="side"),
            _p("spout", "tapered_cylinder", (0.008, 0.012), (0.04, 0.06), attach="opposite"),
        ),
        ("handle",),
    ),
    Template(
        "kettle",
        (
            _p("body", "tapered_cylinder", (0.07, 0.1), (0.08, 0.12)),
            _p("handle", "bent_cylinder", (0.008, 0.012), (0.06, 0.09), attach="top"),
        ),
        ("handle",),
    ),
    Template(
        "scissors",
        (
            _p("loops", "bent_cylinder", (0.003, 0.005), (0.03, 0.045), attach="main"),
            _p("blades", "box", (0.006, 0.01), (0.05, 0.08), a2=(0.001, 0.002), attach="top"),
        ),
        ("loops",),
    ),
    Template(
        "toothbrush",
        (
            _p("handle", "box", (0.005, 0.008), (0.07, 0.09), a2=(0.003, 0.005)),
            _p("head", "box", (0.005, 0.007), (0.012, 0.018), a2=(0.004, 0.007), attach="top"),
        ),
        ("handle",),
    ),
    Template(
        "pencil",
        (
            _p("body", "cylinder", (0.003, 0.004), (0.07, 0.09)),
            _p("tip", "tapered_cylinder", (0.003, 0.004), (0.008, 0.012), attach="top"),
        ),
        ("body",),
    ),
    Template(
        "flashlight",
        (
            _p("body", "cylinder", (0.012, 0.018), (0.06, 0.1)),
            _p("head", "tapered_cylinder", (0.02, 0.03), (0.015, 0.025), attach="top"),
        ),
        ("body",),
    ),
    Template(
        "jug",
        (
            _p("body", "tapered_cylinder", (0.05, 0.08), (0.08, 0.12)),
            _p("handle", "bent_cylinder", (0.006, 0.01), (0.05, 0.07), attach="side"),
        ),
        ("handle",),
    ),
    Template(
        "ladle",
        (
            _p("bowl", "sphere", (0.03, 0.045), (0.015, 0.025)),
            _p("handle", "cylinder", (0.004, 0.007), (0.1, 0.15), attach="top"),
        ),
        ("handle",),
    ),
    Template(
        "spatula",
        (
            _p("handle", "cylinder", (0.008, 0.012), (0.06, 0.09)),
            _p("blade", "box", (0.03, 0.04), (0.04, 0.06), a2=(0.001, 0.003), attach="top"),
        ),
        ("handle",),
    ),
    Template(
        "dumbbell",
        (
            _p("bar", "cylinder", (0.012, 0.016), (0.05, 0.07)),
            _p("weight", "cylinder", (0.04, 0.06), (0.015, 0.025), attach="top"),
            _p("weight2", "cylinder", (0.04, 0.06), (0.015, 0.025), attach="bottom"),
        ),
        ("bar",),
    ),
    Template(
        "can",
        (
            _p("body", "cylinder", (0.03, 0.05), (0.05, 0.08)),
            _p("lid", "cylinder", (0.03, 0.05), (0.002, 0.005), attach="top"),
        ),
        ("body",),
        "no handle: the body is grasped",
    ),
    Template(
        "jar",
        (
            _p("body", "cylinder", (0.03, 0.06), (0.05, 0.09)),
            _p("lid", "cylinder", (0.032, 0.065), (0.006, 0.012), attach="top"),
        ),
        ("body",),
    ),
    Template(
        "bowl",
        (
            _p("body", "sphere", (0.06, 0.09), (0.025, 0.04)),
            _p("foot", "cylinder", (0.025, 0.04), (0.003, 0.006), attach="bottom"),
        ),
        ("body",),
    ),
    Template(
        "tumbler",
        (
            _p("body", "tapered_cylinder", (0.03, 0.045), (0.045, 0.07)),
            _p("base", "cylinder", (0.025, 0.04), (0.003, 0.008), attach="bottom"),
        ),
        ("body",),
    ),
    Template(
        "tin_can",
        (
            _p("body", "cylinder", (0.03, 0.05), (0.05, 0.08)),
            _p("rim", "bent_box", (0.002, 0.004), (0.1, 0.2), a2=(0.001, 0.003), attach="rim"),
        ),
        ("body",),
        "a rolled rim is a ring around the body, not a handle",
    ),
    Template(
        "rimmed_cup",
        (
            _p("body", "tapered_cylinder", (0.03, 0.045), (0.035, 0.05)),
            _p("rim", "bent_cylinder", (0.002, 0.004), (0.1, 0.2), attach="rim"),
        ),
        ("body",),
    ),
    Template(
        "chisel",
        (
            _p("handle", "cylinder", (0.012, 0.016), (0.05, 0.07)),
            _p("blade", "tapered_box", (0.01, 0.015), (0.04, 0.06), a2=(0.003, 0.005), attach="top"),
        ),
        ("handle",),
    ),
    Template(
        "paint_brush",
        (
            _p("handle", "cylinder", (0.006, 0.01), (0.08, 0.11)),
            _p("bristles", "tapered_box", (0.015, 0.03), (0.02, 0.03), a2=(0.004, 0.008), attach="top"),
        ),
        ("handle",),
    ),
    Template(
        "watering_can",
        (
            _p("body", "cylinder", (0.08, 0.11), (0.1, 0.14)),
            _p("handle", "bent_cylinder", (0.008, 0.012), (0.08, 0.12), attach="top"),
            _p("spout", "tapered_cylinder", (0.008, 0.015), (0.1, 0.15), attach="side"),
        ),
        ("handle",),
    ),
)
TEMPLATES = {t.name: t for t in CATALOGUE}


def catalogue_table() -> str:
    """The catalogue as a markdown table (the documented model of human choice)."""
    rows = ["| object | parts (class, semi-axes a1 × a2 × a3 in mm) | people grasp |", "|---|---|---|"]
    for t in CATALOGUE:
        cells = []
        for p in t.parts:
            a2 = p.a1 if p.a2 is None else p.a2
            cells.append(
                f"{p.name}: {p.kind} {p.a1[0] * 1e3:g}–{p.a1[1] * 1e3:g} × {a2[0] * 1e3:g}–{a2[1] * 1e3:g} × "
                f"{p.a3[0] * 1e3:g}–{p.a3[1] * 1e3:g}"
            )
        rows.append(f"| {t.name} | " + "; ".join(cells) + f" | {', '.join(t.grasp)} |")
    return "\n".join(rows)
