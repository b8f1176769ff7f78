"""Time parameterisation: the time-optimal trajectory through joint-space waypoints (docs/trajectory.md).

Kunz & Stilman (2012)'s time-optimal path following, the default of MoveIt: straight lines
through the waypoints, rounded at each interior waypoint by a circular blend that passes within
``max_deviation`` of it, timed as fast as every joint's velocity and acceleration limits allow,
from rest to rest.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _arrays, _core

#: Defaults of :func:`time_parameterize` (docs/trajectory.md).
DEFAULT_MAX_DEVIATION = 0.05
DEFAULT_PATH_STEP = 1e-3


@dataclass(frozen=True)
class TrajectorySamples:
    """States at ``times`` (s): positions, velocities and accelerations, one row per time."""

    times: NDArray[np.float64]
    positions: NDArray[np.float64]
    velocities: NDArray[np.float64]
    accelerations: NDArray[np.float64]


class Trajectory:
    """A timed trajectory that starts and ends at rest (immutable)."""

    def __init__(self, core: _core.Trajectory) -> None:
        self._core = core

    @property
    def duration(self) -> float:
        """Duration in seconds (0 for a single waypoint)."""
        return self._core.duration

    @property
    def joints(self) -> int:
        return self._core.joints

    @property
    def path_length(self) -> float:
        """Arc length of the blended path in joint space."""
        return self._core.path_length

    @property
    def rests(self) -> list[float]:
        """Arc lengths where the trajectory is at rest: the start, unblended corners, the end."""
        return self._core.rests

    def sample(self, times: ArrayLike) -> TrajectorySamples:
        """The states at ``times`` (s); times outside [0, duration] give the state at rest at that end."""
        array = _arrays._as_float64(times, "times")
        if array.ndim != 1:
            raise ValueError(f"times: expected shape (N,), got {array.shape}")
        return TrajectorySamples(*self._core.sample(array))

    def sampled(self, dt: float) -> TrajectorySamples:
        """The states every ``dt`` seconds from 0, and at the end (the last interval may be shorter)."""
        return TrajectorySamples(*self._core.sample_uniform(float(dt)))

    def path_sample(self, s: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """(positions, dq/ds, d²q/ds²) of the blended path at arc lengths ``s``."""
        array = _arrays._as_float64(s, "s")
        if array.ndim != 1:
            raise ValueError(f"s: expected shape (N,), got {array.shape}")
        return self._core.path_sample(array)

    def __repr__(self) -> str:
        return f"Trajectory(joints={self.joints}, duration={self.duration:.4f} s, path_length={self.path_length:.4f})"


def time_parameterize(
    waypoints: ArrayLike,
    velocity_limits: ArrayLike,
    acceleration_limits: ArrayLike,
    max_deviation: float = DEFAULT_MAX_DEVIATION,
    path_step: float = DEFAULT_PATH_STEP,
) -> Trajectory:
    """The time-optimal trajectory through ``waypoints`` (N, n) within per-joint limits (n,).

    It starts and ends at rest, passes within ``max_deviation`` (joint-space distance) of every
    interior waypoint (0: no blends, stopping at every corner), and keeps ``|q̇_j| <= velocity_limits[j]``
    and ``|q̈_j| <= acceleration_limits[j]`` throughout. ``path_step`` is the integration step
    along the path on blends. Consecutive duplicate waypoints count once.
    """
    velocity = _arrays._as_float64(velocity_limits, "velocity_limits")
    if velocity.ndim != 1:
        raise ValueError(f"velocity_limits: expected shape (n,), got {velocity.shape}")
    n = velocity.shape[0]
    points = _arrays.rows(waypoints, "waypoints", n)
    acceleration = _arrays.vector(acceleration_limits, "acceleration_limits", n)
    return Trajectory(_core.time_parameterize(points, velocity, acceleration, float(max_deviation), float(path_step)))
