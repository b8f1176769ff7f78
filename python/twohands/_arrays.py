"""Validation of array inputs before they reach the Rust core.

Arrays that are already C-contiguous float64 pass through without a copy.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def _as_float64(value: ArrayLike, name: str) -> NDArray[np.float64]:
    array = np.asarray(value)
    if array.dtype.kind not in "fiub":
        raise ValueError(f"{name}: expected real numbers, got an array of dtype {array.dtype}")
    return np.ascontiguousarray(array, dtype=np.float64)


def vector(value: ArrayLike, name: str, length: int) -> NDArray[np.float64]:
    array = _as_float64(value, name)
    if array.shape != (length,):
        raise ValueError(f"{name}: expected shape ({length},), got {array.shape}")
    return array


def rows(value: ArrayLike, name: str, columns: int) -> NDArray[np.float64]:
    array = _as_float64(value, name)
    if array.ndim != 2 or array.shape[1] != columns:
        raise ValueError(f"{name}: expected shape (N, {columns}), got {array.shape}")
    return array


def transform(value: ArrayLike, name: str) -> NDArray[np.float64]:
    array = _as_float64(value, name)
    if array.shape != (4, 4):
        raise ValueError(f"{name}: expected a 4x4 homogeneous transform, got shape {array.shape}")
    return array
