"""Time parameterisation: twohands' time-optimal path following against toppra, on the same paths.

Run: uv run --extra dev --extra sim python benches/bench_trajectory.py [--paths N] [--waypoints M] [--quick]

Random 14-DOF paths (both arms and fingers) of M waypoints uniform in [-1.5, 1.5] rad, per-joint
limits uniform in [0.8, 2.5] rad/s and [1.5, 8] rad/s², all in one process:

- twohands: `time_parameterize` (Kunz & Stilman 2012, circular blends within 0.05 rad);
- toppra, as it is usually called: TOPPRA on a cubic spline through the waypoints, gridpoints of
  its own choosing (a different, smooth path, so only its time compares);
- toppra on twohands' own blended path (evaluated through `Trajectory.path_sample`, so it runs
  Python callbacks), 3,000 gridpoints: the same geometric path, so the durations compare.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np
import toppra

import twohands

from timing import best_of

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
from test_trajectory import BlendedPathForToppra  # noqa: E402

toppra.setup_logging("WARNING")


def toppra_solve(path, velocity: np.ndarray, acceleration: np.ndarray, gridpoints: np.ndarray) -> float:
    constraints = [
        toppra.constraint.JointVelocityConstraint(np.stack([-velocity, velocity], axis=1)),
        toppra.constraint.JointAccelerationConstraint(np.stack([-acceleration, acceleration], axis=1)),
    ]
    result = toppra.algorithm.TOPPRA(constraints, path, gridpoints=gridpoints, parametrizer="ParametrizeConstAccel").compute_trajectory(0, 0)
    return float("nan") if result is None else float(result.duration)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--paths", type=int, default=20)
    parser.add_argument("--waypoints", type=int, default=50)
    parser.add_argument("--joints", type=int, default=14)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--quick", action="store_true", help="tiny sizes, one repeat: checks that the bench runs (CI), measures nothing")
    args = parser.parse_args()
    if args.quick:
        args.paths, args.waypoints, args.repeats = 2, 6, 1
    print(f"Time parameterisation, {args.joints} DOF, {args.waypoints} waypoints, {args.paths} paths; {platform.processor() or platform.machine()}, {os.cpu_count()} cores")

    rng = np.random.default_rng(0)
    ours, spline, same, durations = [], [], [], []
    for _ in range(args.paths):
        waypoints = rng.uniform(-1.5, 1.5, (args.waypoints, args.joints))
        velocity, acceleration = rng.uniform(0.8, 2.5, args.joints), rng.uniform(1.5, 8.0, args.joints)
        trajectory = twohands.time_parameterize(waypoints, velocity, acceleration)
        ours.append(best_of(args.repeats, lambda: twohands.time_parameterize(waypoints, velocity, acceleration)))
        spline_path = toppra.SplineInterpolator(np.linspace(0.0, 1.0, args.waypoints), waypoints)
        spline.append(best_of(args.repeats, lambda: toppra_solve(spline_path, velocity, acceleration, None)))
        blended, grid = BlendedPathForToppra(trajectory), np.linspace(0.0, trajectory.path_length, 3001)
        start = time.perf_counter()
        durations.append((trajectory.duration, toppra_solve(blended, velocity, acceleration, grid)))
        same.append(time.perf_counter() - start)
    ratio_spline = np.asarray(spline) / np.asarray(ours)
    ratio_same = np.asarray(same) / np.asarray(ours)

    def row(name: str, seconds: list[float], ratios: np.ndarray | None) -> None:
        s = np.asarray(seconds) * 1e3
        ratio = "" if ratios is None else f"{np.median(ratios):>10.1f}x"
        print(f"{name:<58} {np.median(s):>9.2f} {s.min():>9.2f} {s.max():>9.2f} {ratio}")

    print(f"\n{'implementation':<58} {'median ms':>9} {'min ms':>9} {'max ms':>9} {'vs twohands':>11}")
    row("twohands time_parameterize (1 thread)", ours, None)
    row("toppra, cubic spline through the waypoints, its own gridpoints", spline, ratio_spline)
    row("toppra, twohands' blended path, 3,000 gridpoints", same, ratio_same)
    d = np.asarray(durations)
    relative = (d[:, 0] - d[:, 1]) / d[:, 1]
    print(f"\ntrajectory durations on the same path: twohands / toppra - 1: median {100 * np.median(relative):+.2f}%, range [{100 * relative.min():+.2f}%, {100 * relative.max():+.2f}%]")


if __name__ == "__main__":
    main()
