"""Catalogue templates for families the development objects lack, for ``selection_tried.py``'s
variants "+ extra templates" (tried, not shipped: they made the real families worse)."""

from __future__ import annotations

from gbc_plugins.selectors.catalogue import PartSpec, Template


def _p(name: str, kind: str, a1, a3, a2=None, attach: str = "main") -> PartSpec:
    return PartSpec(name, kind, a1, a2, a3, attach)


EXTRA_TEMPLATES: tuple[Template, ...] = (
    Template(
        "knob",
        (
            _p("plate", "cylinder", (0.02, 0.03), (0.002, 0.004)),
            _p("stem", "cylinder", (0.004, 0.007), (0.006, 0.012), attach="top"),
            _p("knob", "sphere", (0.01, 0.018), (0.008, 0.014), attach="top"),
        ),
        ("knob",),
    ),
    Template(
        "lidded_teapot",
        (
            _p("body", "sphere", (0.07, 0.09), (0.06, 0.08)),
            _p("handle", "bent_cylinder", (0.006, 0.01), (0.05, 0.07), attach="side"),
            _p("spout", "tapered_cylinder", (0.008, 0.012), (0.04, 0.06), attach="opposite"),
            _p("lid", "cylinder", (0.03, 0.045), (0.005, 0.01), attach="top"),
            _p("lid_knob", "sphere", (0.008, 0.012), (0.006, 0.01), attach="top"),
        ),
        ("handle",),
    ),
    Template(
        "toy_car",
        (
            _p("body", "box", (0.04, 0.06), (0.015, 0.025), a2=(0.02, 0.03)),
            _p("wheel", "cylinder", (0.01, 0.015), (0.004, 0.008), attach="side"),
            _p("wheel2", "cylinder", (0.01, 0.015), (0.004, 0.008), attach="opposite"),
        ),
        ("body",),
    ),
    Template(
        "padlock",
        (
            _p("body", "box", (0.02, 0.03), (0.02, 0.03), a2=(0.008, 0.013)),
            _p("shackle", "bent_cylinder", (0.003, 0.005), (0.025, 0.04), attach="top"),
        ),
        ("body",),
    ),
    Template(
        "drill",
        (
            _p("body", "cylinder", (0.025, 0.035), (0.07, 0.1)),
            _p("grip", "box", (0.015, 0.02), (0.045, 0.06), a2=(0.012, 0.016), attach="side"),
            _p("chuck", "tapered_cylinder", (0.01, 0.015), (0.015, 0.025), attach="top"),
        ),
        ("grip",),
    ),
    Template(
        "casserole",
        (
            _p("body", "cylinder", (0.08, 0.11), (0.04, 0.06)),
            _p("handle", "bent_box", (0.006, 0.01), (0.02, 0.03), a2=(0.004, 0.006), attach="side"),
            _p("handle2", "bent_box", (0.006, 0.01), (0.02, 0.03), a2=(0.004, 0.006), attach="opposite"),
            _p("lid_knob", "sphere", (0.012, 0.018), (0.01, 0.015), attach="top"),
        ),
        ("handle", "handle2"),
    ),
    Template(
        "hair_dryer",
        (
            _p("body", "cylinder", (0.03, 0.04), (0.07, 0.1)),
            _p("handle", "cylinder", (0.013, 0.018), (0.05, 0.07), attach="side"),
            _p("nozzle", "tapered_cylinder", (0.02, 0.03), (0.02, 0.03), attach="top"),
        ),
        ("handle",),
    ),
    Template(
        "wrench",
        (
            _p("handle", "box", (0.007, 0.01), (0.06, 0.09), a2=(0.003, 0.005)),
            _p("jaw", "bent_box", (0.006, 0.009), (0.012, 0.02), a2=(0.003, 0.005), attach="top"),
        ),
        ("handle",),
    ),
    Template(
        "mallet",
        (
            _p("handle", "cylinder", (0.01, 0.014), (0.1, 0.14)),
            _p("head", "cylinder", (0.025, 0.035), (0.04, 0.06), attach="across"),
        ),
        ("handle",),
    ),
    Template(
        "handsaw",
        (
            _p("blade", "box", (0.04, 0.06), (0.12, 0.2), a2=(0.0005, 0.001)),
            _p("handle", "box", (0.012, 0.018), (0.04, 0.055), a2=(0.01, 0.014), attach="bottom"),
        ),
        ("handle",),
    ),
    Template(
        "rolling_pin",
        (
            _p("roller", "cylinder", (0.02, 0.03), (0.1, 0.15)),
            _p("grip", "cylinder", (0.008, 0.012), (0.03, 0.045), attach="top"),
            _p("grip2", "cylinder", (0.008, 0.012), (0.03, 0.045), attach="bottom"),
        ),
        ("grip", "grip2"),
    ),
    Template(
        "iron",
        (
            _p("body", "tapered_box", (0.05, 0.06), (0.02, 0.03), a2=(0.03, 0.04)),
            _p("handle", "bent_cylinder", (0.01, 0.014), (0.05, 0.07), attach="top"),
        ),
        ("handle",),
    ),
    Template(
        "rattle",
        (
            _p("handle", "cylinder", (0.006, 0.009), (0.04, 0.06)),
            _p("ball", "sphere", (0.02, 0.03), (0.02, 0.03), attach="top"),
        ),
        ("handle",),
    ),
    Template(
        "microphone",
        (
            _p("handle", "tapered_cylinder", (0.015, 0.02), (0.07, 0.09)),
            _p("head", "sphere", (0.022, 0.028), (0.022, 0.028), attach="top"),
        ),
        ("handle",),
    ),
)
"""Templates for families the development objects lack (several named by issue 21's failures)."""
NAMED_FAMILIES = ("knob", "lidded_teapot", "toy_car", "padlock", "drill")
"""The extra templates for the families issue 21's failures name."""
