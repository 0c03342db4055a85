"""The model of a real segmentation's over-cutting, for training: a long part cut into pieces.

Scan ripples cut a screwdriver's shaft into four pieces and a blade's tip comes off; each piece
then meets the grasped part in the tournament as a short part that no catalogue object has, and a
model trained on whole parts has no reason to let it lose. Training variants therefore sometimes
replace a long part that people do not grasp (a shaft, a blade, a hammer's head) by 2–4 collinear
pieces along its length. Grasp parts are left whole: when one is cut, any of its pieces is right.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from gbc_framework.superquadric import rotation_matrices

from .catalogue_objects import PlacedPart

FRAGMENT_RATE = 0.25
"""Probability that an eligible part of a training variant is cut into pieces."""
LONG = 2.0
"""A part is long when its longest semi-axis is at least this many times the next."""
FRAGMENT_KINDS = ("box", "cylinder", "sphere")
"""Plain classes, whose pieces keep the class (an ellipsoid's, roughly); a tapered or bent part's
pieces would be of another class, so those parts stay whole."""
PIECES = (2, 5)
"""Range of the piece count (upper bound excluded)."""
SHARE_CONCENTRATION = 2.0
"""Dirichlet concentration of the pieces' length shares (2: uneven, rarely a sliver)."""


def fragment_parts(
    placed: list[PlacedPart], grasp: tuple[str, ...], rng: np.random.Generator, rate: float = FRAGMENT_RATE
) -> list[PlacedPart]:
    """The variant's parts with some long non-grasp parts replaced by pieces along their longest
    axis (names ``name#i``, same class, pose and cross-section). ``rate`` 0 draws nothing from
    ``rng``: the training pairs are then those of the catalogue's whole parts."""
    if rate <= 0:
        return list(placed)
    out: list[PlacedPart] = []
    for p in placed:
        sizes = p.part.sizes
        ordered = np.sort(sizes)
        if (
            p.part.name in grasp
            or p.part.kind not in FRAGMENT_KINDS
            or ordered[2] < LONG * ordered[1]
            or rng.random() >= rate
        ):
            out.append(p)
            continue
        axis = int(np.argmax(sizes))
        count = int(rng.integers(*PIECES))
        edges = np.r_[0.0, np.cumsum(rng.dirichlet(np.full(count, SHARE_CONCENTRATION)))]
        half = sizes[axis]
        direction = rotation_matrices(p.params[12:15][None])[0][:, axis]
        for i in range(count):
            piece_sizes = sizes.copy()
            piece_sizes[axis] = half * (edges[i + 1] - edges[i])
            centre = p.params[9:12] + direction * half * (edges[i] + edges[i + 1] - 1.0)
            params = p.params.copy()
            params[axis] = piece_sizes[axis]
            params[9:12] = centre
            out.append(PlacedPart(replace(p.part, name=f"{p.part.name}#{i}", sizes=piece_sizes), params, centre))
    return out
