"""Reachability map build: twohands against the same sampling done with Pinocchio from Python.

Run: uv run --extra dev python benches/bench_reach.py
Both sample uniform joint configurations, compute the TCP and sqrt(det(J Jᵀ)), and bin the TCP into
0.03 m voxels (count + manipulability sum). Pinocchio runs a subset; its rate is per sample.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
import pinocchio as pin

import twohands
from twohands.reach import ReachabilityMap, ReachSettings, convergence


def pinocchio_build(robot: twohands.Robot, reach_map: ReachabilityMap, samples: int) -> float:
    model = pin.buildModelFromUrdf(str(robot.urdf_path))
    data = model.createData()
    start = time.perf_counter()
    for arm in robot.arms.values():
        frame = model.getFrameId(arm.tcp_link)
        q_index = [model.joints[model.getJointId(n)].idx_q for n in arm.joint_names]
        counts = np.zeros(reach_map.dims, dtype=np.int64)
        sums = np.zeros(reach_map.dims)
        q = pin.neutral(model)
        for arm_q in arm.random_configurations(samples, seed=0):
            q[q_index] = arm_q
            jacobian = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)[:, q_index]
            cell = tuple(((data.oMf[frame].translation - reach_map.origin) // reach_map.resolution).astype(int))
            counts[cell] += 1
            sums[cell] += np.sqrt(max(np.linalg.det(jacobian @ jacobian.T), 0.0))
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--pinocchio-samples", type=int, default=20_000, help="per arm")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--samples", type=int, default=2_000_000, help="per arm, for the plain map")
    parser.add_argument("--default-samples", type=int, default=None, help="per arm, for the default map (default: ReachSettings's)")
    parser.add_argument("--quick", action="store_true", help="tiny sizes, one repeat: checks that the bench runs (CI), measures nothing")
    args = parser.parse_args()
    if args.quick:
        args.samples, args.default_samples, args.pinocchio_samples, args.repeats = 20_000, 20_000, 200, 1
    robot = twohands.Robot.default()
    # Issue 3's comparison: the paper's plain map (no sample filter), 2 M samples per arm, the same
    # work per sample as the Pinocchio loop below.
    settings = ReachSettings(samples=args.samples, self_collision=False)
    times = []
    for _ in range(args.repeats):
        start = time.perf_counter()
        reach_map = ReachabilityMap.build(robot, settings, progress=False)
        times.append(time.perf_counter() - start)
    best = min(times)
    twohands_rate = 2 * settings.samples / best
    pin_time = pinocchio_build(robot, reach_map, args.pinocchio_samples)
    pin_rate = 2 * args.pinocchio_samples / pin_time
    change = convergence(robot, settings)
    default = ReachSettings() if args.default_samples is None else ReachSettings(samples=args.default_samples)
    start, cpu = time.perf_counter(), sum(os.times()[:2])
    default_map = ReachabilityMap.build(robot, default, progress=False)
    default_seconds, default_cpu = time.perf_counter() - start, sum(os.times()[:2]) - cpu
    default_change = convergence(robot, default)
    print(f"plain map: {settings.samples:,} samples/arm, {settings.resolution} m voxels, {reach_map.dims} grid, {os.cpu_count()} cores")
    print(f"twohands build (both arms, best of {args.repeats}): {best:.3f} s  ->  {twohands_rate:,.0f} samples/s")
    print(f"Pinocchio from Python ({args.pinocchio_samples:,} samples/arm): {pin_rate:,.0f} samples/s  ->  {2 * settings.samples / pin_rate:.1f} s for the default map")
    print(f"ratio: {twohands_rate / pin_rate:.1f}x")
    print(f"reachable voxels: left {reach_map.reachable_voxels('left'):,}, right {reach_map.reachable_voxels('right'):,}, both {reach_map.both_reachable_voxels():,}")
    print("convergence (reachable voxels changed from N/2 to N): " + ", ".join(f"{arm} {100 * v:.2f}%" for arm, v in change.items()))
    print(
        f"default map ({default.samples:,} samples/arm, self-collisions left out): {default_seconds:.2f} s ({default_cpu:.2f} s CPU, all threads), "
        f"left out {default_map.rejected_samples('left'):,} / {default_map.rejected_samples('right'):,} samples, "
        "convergence " + ", ".join(f"{arm} {100 * v:.2f}%" for arm, v in default_change.items())
    )


if __name__ == "__main__":
    main()
