"""The record of one superquadric fit (:func:`.sq_fit.fit_superquadric`): the model in world units,
its class and the figures of the fit."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from gbc_framework.superquadric import R, T, rotation_matrices


@dataclass
class SQFit:
    """A fitted model (world units) with its class and figures. ``chamfer_rel``: the points' mean
    distance to the model over ``diagonal``, their bounding box's diagonal in the frame the fit was
    made in (radial; to an arc tube's surface grid)."""

    params: np.ndarray
    kind: str
    residual: float
    chamfer_rel: float
    margins: dict[str, float] = field(default_factory=dict)
    seconds: float = 0.0
    diagonal: float = float("nan")

    @property
    def mean_distance(self) -> float:
        """The points' mean distance to the model (world units)."""
        return self.chamfer_rel * self.diagonal

    @property
    def pose(self) -> np.ndarray:
        m = np.eye(4)
        m[:3, :3] = rotation_matrices(self.params[R])
        m[:3, 3] = self.params[T]
        return m
