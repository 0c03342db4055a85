"""Read-only array copies with a checked shape: every array a record holds is one."""

from __future__ import annotations

from typing import Any

import numpy as np


def frozen_array(
    values: Any, dtype: Any = float, shape_tail: tuple[int, ...] | None = None, name: str = "array"
) -> np.ndarray:
    """Copy ``values`` into a read-only array, checking the trailing shape when given."""
    arr = np.array(values, dtype=dtype, copy=True)
    if shape_tail is not None:
        if arr.size == 0 and arr.ndim == 1:
            arr = arr.reshape((0,) + shape_tail)
        if arr.shape[arr.ndim - len(shape_tail) :] != shape_tail:
            raise ValueError(f"{name} must have shape (..., {', '.join(map(str, shape_tail))}), got {arr.shape}")
    arr.setflags(write=False)
    return arr
