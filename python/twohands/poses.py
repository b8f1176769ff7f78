"""Poses as 4x4 matrices, built from positions and (x, y, z, w) quaternions."""

from __future__ import annotations

import math
import warnings
from typing import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: A quaternion whose norm is this close to 1 is normalised with a warning; farther, it is rejected.
QUATERNION_NORM_TOLERANCE = 1e-2


def normalized_quaternion(quaternion: Sequence[float], field: str = "orientation") -> tuple[float, float, float, float]:
    """Checks an (x, y, z, w) quaternion: finite, and of unit norm up to rounding."""
    values = [float(v) for v in quaternion]
    if len(values) != 4:
        raise ValueError(f"{field}: expected 4 values (qx, qy, qz, qw), got {len(values)}")
    if not all(math.isfinite(v) for v in values):
        raise ValueError(f"{field}: must be finite, got {values}")
    norm = math.sqrt(sum(v * v for v in values))
    if abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE:
        raise ValueError(f"{field}: quaternion {values} has norm {norm:.6g}, not 1 (tolerance {QUATERNION_NORM_TOLERANCE})")
    if abs(norm - 1.0) > 1e-6:
        warnings.warn(f"{field}: quaternion {values} has norm {norm:.9g}; normalised", stacklevel=3)
    return tuple(v / norm for v in values)  # type: ignore[return-value]


def quaternion_to_matrix(quaternion: Sequence[float]) -> NDArray[np.float64]:
    x, y, z, w = quaternion
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def matrix_to_quaternion(rotation: ArrayLike) -> tuple[float, float, float, float]:
    """(x, y, z, w) with w ≥ 0."""
    m = np.asarray(rotation, dtype=float)
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0:
        s = 2.0 * math.sqrt(trace + 1.0)
        q = ((m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s)
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = (0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s)
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = ((m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s)
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = ((m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s, (m[1, 0] - m[0, 1]) / s)
    if q[3] < 0:
        q = tuple(-v for v in q)
    return tuple(float(v) for v in q)  # type: ignore[return-value]


def rpy_matrix(rpy: Sequence[float]) -> NDArray[np.float64]:
    """URDF's roll-pitch-yaw as a rotation matrix: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    (cr, cp, cy), (sr, sp, sy) = np.cos(rpy), np.sin(rpy)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr], [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr], [-sp, cp * sr, cp * cr]])


def matrix_rpy(rotation: ArrayLike) -> NDArray[np.float64]:
    """The roll-pitch-yaw of a rotation matrix (the inverse of :func:`rpy_matrix`)."""
    rotation = np.asarray(rotation, dtype=float)
    pitch = np.arcsin(np.clip(-rotation[2, 0], -1.0, 1.0))
    return np.array([np.arctan2(rotation[2, 1], rotation[2, 2]), pitch, np.arctan2(rotation[1, 0], rotation[0, 0])])


def pose_matrix(position: Sequence[float], quaternion: Sequence[float] = (0.0, 0.0, 0.0, 1.0), field: str = "pose") -> NDArray[np.float64]:
    position = [float(v) for v in position]
    if len(position) != 3 or not all(math.isfinite(v) for v in position):
        raise ValueError(f"{field}.position: expected 3 finite numbers, got {position}")
    matrix = np.eye(4)
    matrix[:3, :3] = quaternion_to_matrix(normalized_quaternion(quaternion, f"{field}.orientation"))
    matrix[:3, 3] = position
    return matrix


def parse_pose(text: str, field: str = "pose") -> NDArray[np.float64]:
    """'x,y,z' or 'x,y,z,qx,qy,qz,qw' (metres; quaternion x, y, z, w) → 4x4 matrix."""
    try:
        values = [float(v) for v in text.replace(" ", "").split(",") if v != ""]
    except ValueError:
        raise ValueError(f"{field}: expected 'x,y,z' or 'x,y,z,qx,qy,qz,qw', got {text!r}") from None
    if len(values) == 3:
        return pose_matrix(values, field=field)
    if len(values) == 7:
        return pose_matrix(values[:3], values[3:], field=field)
    raise ValueError(f"{field}: expected 3 or 7 comma-separated numbers, got {len(values)} in {text!r}")
