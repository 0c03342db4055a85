"""The model of a real segmentation's over-cutting, for training: a long part cut into pieces.

Scan ripples cut a screwdriver's shaft into four pieces and a blade's tip comes off; each piece
then meets the grasped part in the tournament as a short part that no catalogue object has, and a
model trained on whole parts has no reason to let it lose. Training variants therefore sometimes
replace a long part that people do not grasp (a shaft, a blade, a hammer's head) by 2–4 collinear
pieces along its length. A grasp part may be cut too (``grasp_rate``): any of its pieces beats the
parts people do not grasp, and of two of its pieces the larger is taken — a hand closes on the
part, and the larger piece is more of it (a side patch of a screwdriver's handle is not where
people hold it).
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from gbc_framework.superquadric import rotation_matrices

from .catalogue import PlacedPart

FRAGMENT_RATE = 0.25
"""Probability that an eligible part people do not grasp is cut into pieces in a training variant."""
GRASP_FRAGMENT_RATE = 0.0
"""The same for an eligible grasp part."""
LONG = 2.0
"""A part is long when its longest semi-axis is at least this many times the next."""
FRAGMENT_KINDS = ("box", "cylinder", "sphere")
"""Classes whose pieces are the same class (a tapered or bent part's pieces are not)."""
PIECES = (2, 5)
"""Range of the piece count (upper bound excluded)."""
SHARE_CONCENTRATION = 2.0
"""Dirichlet concentration of the pieces' length shares (2: uneven, rarely a sliver)."""


def whole_name(name: str) -> str:
    """The catalogue part a piece (``name#i``) was cut from."""
    return name.split("#", 1)[0]


def fragment_parts(placed: list[PlacedPart], grasp: tuple[str, ...], rng: np.random.Generator,
                   rate: float = FRAGMENT_RATE, grasp_rate: float = GRASP_FRAGMENT_RATE) -> list[PlacedPart]:
    """The variant's parts with some long parts replaced by pieces along their longest axis (names
    ``name#i``, same class, pose and cross-section): non-grasp parts with probability ``rate``,
    grasp parts with ``grasp_rate``. A rate of 0 draws nothing from ``rng`` for those parts."""
    out: list[PlacedPart] = []
    for p in placed:
        sizes = p.part.sizes
        ordered = np.sort(sizes)
        chance = grasp_rate if p.part.name in grasp else rate
        if (chance <= 0 or p.part.kind not in FRAGMENT_KINDS or ordered[2] < LONG * ordered[1]
                or rng.random() >= chance):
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
