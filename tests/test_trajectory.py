"""Time-optimal time parameterisation (docs/trajectory.md) against closed forms and toppra.

toppra (the `sim` extra) is the oracle: on the same geometric path — a straight line, or twohands'
own blended path handed to toppra through ``Trajectory.path_sample`` — both find the same
minimum duration within a few percent, and twohands' trajectory keeps every limit densely.
"""

from __future__ import annotations

import numpy as np
import pytest

import twohands
from twohands import TwohandsError, time_parameterize

toppra = pytest.importorskip("toppra")
toppra.setup_logging("WARNING")


class BlendedPathForToppra(toppra.interpolator.AbstractGeometricPath):
    """twohands' blended path, evaluated by twohands, as a toppra geometric path."""

    def __init__(self, trajectory: twohands.Trajectory) -> None:
        self.trajectory = trajectory

    def __call__(self, path_positions, order: int = 0):
        s = np.atleast_1d(np.asarray(path_positions, dtype=float))
        values = self.trajectory.path_sample(s)[order]
        return values[0] if np.ndim(path_positions) == 0 else values

    @property
    def dof(self) -> int:
        return self.trajectory.joints

    @property
    def path_interval(self):
        return np.array([0.0, self.trajectory.path_length])

    @property
    def waypoints(self):
        return None


def toppra_duration(path, velocity: np.ndarray, acceleration: np.ndarray, gridpoints: np.ndarray) -> float:
    constraints = [
        toppra.constraint.JointVelocityConstraint(np.stack([-velocity, velocity], axis=1)),
        toppra.constraint.JointAccelerationConstraint(np.stack([-acceleration, acceleration], axis=1)),
    ]
    instance = toppra.algorithm.TOPPRA(constraints, path, gridpoints=gridpoints, parametrizer="ParametrizeConstAccel")
    result = instance.compute_trajectory(0, 0)
    assert result is not None, "toppra found no parameterisation"
    return float(result.duration)


def random_problem(rng: np.random.Generator, waypoints: int, joints: int = 14):
    return rng.uniform(-1.5, 1.5, (waypoints, joints)), rng.uniform(0.8, 2.5, joints), rng.uniform(1.5, 8.0, joints)


def assert_within_limits(trajectory: twohands.Trajectory, velocity: np.ndarray, acceleration: np.ndarray, dt: float = 2e-4) -> None:
    samples = trajectory.sampled(dt)
    assert np.abs(samples.velocities / velocity).max() <= 1 + 1e-5
    assert np.abs(samples.accelerations / acceleration).max() <= 1 + 1e-4
    np.testing.assert_array_equal(samples.velocities[[0, -1]], 0.0)


def test_a_straight_line_is_a_trapezoid_of_known_duration() -> None:
    # Joint 0 moves 2 at v = 1, a = 2: 2/1 + 1/2 = 2.5 s; joint 1 moves 1 and is never the limit.
    trajectory = time_parameterize([[0.0, 0.0], [2.0, 1.0]], [1.0, 1.0], [2.0, 4.0])
    assert trajectory.duration == pytest.approx(2.5, abs=1e-12)
    samples = trajectory.sample([0.25, 1.0, 2.5])
    np.testing.assert_allclose(samples.velocities[0], [0.5, 0.25], atol=1e-12)
    np.testing.assert_allclose(samples.velocities[1], [1.0, 0.5], atol=1e-12)
    np.testing.assert_allclose(samples.positions[2], [2.0, 1.0], atol=1e-12)


@pytest.mark.parametrize("seed", range(3))
def test_straight_lines_agree_with_toppra(seed: int) -> None:
    """Collinear waypoints: the geometric path is the same line for both (toppra's spline through
    two points), whatever the waypoints in between."""
    rng = np.random.default_rng(seed)
    start, end = rng.uniform(-1.5, 1.5, (2, 14))
    _, velocity, acceleration = random_problem(rng, 2)
    fractions = np.sort(np.concatenate([[0.0, 1.0], rng.uniform(0, 1, 5)]))
    trajectory = time_parameterize(start + fractions[:, None] * (end - start), velocity, acceleration)
    line = toppra.SplineInterpolator([0.0, 1.0], np.stack([start, end]), bc_type="natural")
    expected = toppra_duration(line, velocity, acceleration, np.linspace(0.0, 1.0, 401))
    assert trajectory.duration == pytest.approx(expected, rel=0.01)
    assert_within_limits(trajectory, velocity, acceleration)


@pytest.mark.parametrize("seed", range(3))
def test_blended_paths_agree_with_toppra_on_the_same_path(seed: int) -> None:
    """Random 14-DOF paths: toppra parameterises twohands' own blended path (every segment
    junction a gridpoint, dense on the blends); the minimum durations agree within 2%."""
    rng = np.random.default_rng(100 + seed)
    waypoints, velocity, acceleration = random_problem(rng, 12)
    trajectory = time_parameterize(waypoints, velocity, acceleration, max_deviation=0.1)
    grid = np.linspace(0.0, trajectory.path_length, 3000)
    expected = toppra_duration(BlendedPathForToppra(trajectory), velocity, acceleration, grid)
    assert trajectory.duration == pytest.approx(expected, rel=0.02)
    assert_within_limits(trajectory, velocity, acceleration)


def test_fifty_waypoints_in_fourteen_joints_keep_every_limit() -> None:
    rng = np.random.default_rng(7)
    waypoints, velocity, acceleration = random_problem(rng, 50)
    trajectory = time_parameterize(waypoints, velocity, acceleration)
    assert_within_limits(trajectory, velocity, acceleration, dt=1e-3)
    samples = trajectory.sampled(1e-3)
    np.testing.assert_allclose(samples.positions[[0, -1]], waypoints[[0, -1]], atol=1e-12)
    # Every interior waypoint is passed within max_deviation (1e-5: the sampling grid's own error).
    dense = trajectory.path_sample(np.linspace(0.0, trajectory.path_length, 400_000))[0]
    closest = np.array([np.linalg.norm(dense - point, axis=1).min() for point in waypoints[1:-1]])
    assert closest.max() <= 0.05 + 1e-5
    assert closest.min() > 0.04, "the blends use the deviation they are allowed"


def test_degenerate_paths() -> None:
    single = time_parameterize([[0.1, 0.2], [0.1, 0.2]], [1.0, 1.0], [1.0, 1.0])
    assert single.duration == 0.0
    samples = single.sampled(0.1)
    np.testing.assert_array_equal(samples.times, [0.0])
    np.testing.assert_array_equal(samples.positions, [[0.1, 0.2]])
    # A reversal stops at the turn: two triangles of 2 sqrt(1 / 1) s.
    back = time_parameterize([[0.0], [1.0], [1.0], [0.0]], [10.0], [1.0])
    assert back.duration == pytest.approx(4.0, abs=1e-12)
    assert back.rests == pytest.approx([0.0, 1.0, 2.0])
    # max_deviation 0 stops at every corner.
    corners = time_parameterize([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]], [1.0, 1.0], [1.0, 1.0], max_deviation=0.0)
    assert corners.duration == pytest.approx(4.0, abs=1e-12)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"velocity_limits": [1.0, np.nan]}, r"velocity_limits\[1\]: must be positive and finite, got NaN"),
        ({"acceleration_limits": [1.0, -1.0]}, r"acceleration_limits\[1\]: must be positive and finite, got -1"),
        ({"acceleration_limits": [1.0, 0.0]}, r"acceleration_limits\[1\]: must be positive and finite, got 0"),
        ({"acceleration_limits": [1.0]}, r"acceleration_limits: expected shape \(2,\), got \(1,\)"),
        ({"waypoints": [[0.0, 0.0, 0.0]]}, r"waypoints: expected shape \(N, 2\), got \(1, 3\)"),
        ({"waypoints": np.zeros((0, 2))}, r"waypoints: expected"),
        ({"waypoints": [[0.0, 0.0], [np.inf, 0.0]]}, r"waypoints\[1\]\[0\]: must be finite, got inf"),
        ({"max_deviation": -0.1}, r"max_deviation: must be finite and >= 0, got -0.1"),
        ({"path_step": 0.0}, r"path_step: must be within"),
    ],
)
def test_bad_input_names_the_field_and_value(kwargs: dict, message: str) -> None:
    arguments = {"waypoints": [[0.0, 0.0], [1.0, 1.0]], "velocity_limits": [1.0, 1.0], "acceleration_limits": [1.0, 1.0], **kwargs}
    with pytest.raises(ValueError, match=message):  # TwohandsError is a ValueError
        time_parameterize(**arguments)


def test_bad_sampling_names_the_field() -> None:
    trajectory = time_parameterize([[0.0], [1.0]], [1.0], [1.0])
    with pytest.raises(TwohandsError, match="dt: must be positive and finite, got 0"):
        trajectory.sampled(0.0)
    with pytest.raises(TwohandsError, match=r"times\[1\]: must be finite, got NaN"):
        trajectory.sample([0.0, np.nan])
