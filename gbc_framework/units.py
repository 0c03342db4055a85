"""Length units of an input mesh: every stage works in metres, so a file in millimetres or centimetres
is scaled on reading, by the unit given (``--units``) or the one the file declares. A mesh with no
declared unit that is far too big for metres is refused: it is almost surely in millimetres."""

from __future__ import annotations

from typing import Literal

import trimesh.units

Units = Literal["m", "cm", "mm"]
UNIT_SCALES: dict[str, float] = {"m": 1.0, "cm": 0.01, "mm": 0.001}
"""Metres per unit of each unit ``--units`` takes."""
MILLIMETRE_DIAGONAL = 5.0
"""A mesh without a declared unit whose diagonal exceeds this (read as metres) is refused: a graspable
object 5 m across is a millimetre file (a 120 mm mug reads as 120 m)."""


def metres_per_unit(given: str | None, declared: str | None, diagonal: float) -> tuple[float, str, list[str]]:
    """(scale to metres, the unit used, warnings) for a mesh of ``diagonal`` in its own units.

    ``given`` (a key of :data:`UNIT_SCALES`) wins over ``declared`` (a unit name trimesh read from the
    file); with neither, the mesh is taken as metres unless it is far too big, which raises
    ``ValueError`` with advice."""
    if given is not None:
        if given not in UNIT_SCALES:
            raise ValueError(f"unknown unit {given!r}; use one of {', '.join(UNIT_SCALES)}")
        notes = []
        if declared and _conversion(declared) not in (None, UNIT_SCALES[given]):
            notes.append(f"the file declares units {declared!r}; --units {given} was used instead")
        if given != "m":
            notes.append(f"coordinates in {given}: scaled by {UNIT_SCALES[given]:g} to metres")
        return UNIT_SCALES[given], given, notes
    scale = _conversion(declared) if declared else None
    if scale is not None and scale != 1.0:
        return scale, str(declared), [f"the file declares units {declared!r}: scaled by {scale:g} to metres"]
    if scale is None and diagonal > MILLIMETRE_DIAGONAL:
        raise ValueError(
            f"the object is {diagonal:.4g} units across, {diagonal:.4g} m if the file is in metres: it is probably in "
            "millimetres; give --units mm (or --units m if it really is that large)"
        )
    return 1.0, "m", []


def _conversion(name: str) -> float | None:
    """Metres per ``name`` (any unit trimesh knows), or None for a name it does not know."""
    try:
        return float(trimesh.units.unit_conversion(name, "meters"))
    except (ValueError, KeyError, TypeError):
        return None
