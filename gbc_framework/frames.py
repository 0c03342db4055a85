"""Named coordinate frames of a grasp result. ``object`` is the input file's own coordinates
(metres); a hand grasp's wrist pose places the hand's base link in it."""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

OBJECT_FRAME = "object"
"""The frame every point, normal and pose of a result is given in: the input file's coordinates."""


def quaternion_xyzw(matrix: np.ndarray) -> list[float]:
    """The unit quaternion (x, y, z, w) of a 4×4 pose's rotation, with w ≥ 0."""
    q = Rotation.from_matrix(np.asarray(matrix, dtype=float)[:3, :3]).as_quat()
    return [float(v) for v in (-q if q[3] < 0 else q)]


def pose_record(matrix: np.ndarray, child: str, frame: str = OBJECT_FRAME) -> dict[str, Any]:
    """A pose as robot software states it: which frame places which link, position and quaternion."""
    m = np.asarray(matrix, dtype=float)
    return {
        "frame_id": frame,
        "child_frame_id": child,
        "position": [float(v) for v in m[:3, 3]],
        "orientation_xyzw": quaternion_xyzw(m),
    }
