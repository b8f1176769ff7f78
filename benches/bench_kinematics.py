"""FK + Jacobian + manipulability throughput: twohands (1 thread, all threads) against Pinocchio from Python.

Run: uv run --extra dev python benches/bench_kinematics.py [--samples N]
All three run on the same configurations in one process, so the ratios hold on a noisy machine.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np
import pinocchio as pin

import twohands

from timing import best_of


def pinocchio_loop(robot: twohands.Robot, arm: twohands.Arm, configurations: np.ndarray) -> np.ndarray:
    model = pin.buildModelFromUrdf(str(robot.urdf_path))
    data = model.createData()
    frame = model.getFrameId(arm.tcp_link)
    columns = [model.joints[model.getJointId(n)].idx_v for n in arm.joint_names]
    q_indices = [model.joints[model.getJointId(n)].idx_q for n in arm.joint_names]
    q = pin.neutral(model)
    out = np.empty(len(configurations))
    for i, arm_q in enumerate(configurations):
        q[q_indices] = arm_q
        jacobian = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)[:, columns]
        out[i] = np.sqrt(max(np.linalg.det(jacobian @ jacobian.T), 0.0))
    return out


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--samples", type=int, default=2_000_000)
    parser.add_argument("--pinocchio-samples", type=int, default=20_000)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--quick", action="store_true", help="tiny sizes, one repeat: checks that the bench runs (CI), measures nothing")
    args = parser.parse_args()
    if args.quick:
        args.samples, args.pinocchio_samples, args.repeats = 20_000, 200, 1

    robot = twohands.Robot.default()
    arm = robot.arms["left"]
    configurations = arm.random_configurations(args.samples, seed=0)
    arm.manipulability_batch(configurations[:1000])  # warm-up: thread pool, page faults

    serial = best_of(args.repeats, lambda: arm.manipulability_batch(configurations, threads=1))
    parallel = best_of(args.repeats, lambda: arm.manipulability_batch(configurations, threads=0))
    subset = configurations[: args.pinocchio_samples]
    start = time.perf_counter()
    reference = pinocchio_loop(robot, arm, subset)
    pinocchio_time = time.perf_counter() - start
    np.testing.assert_allclose(arm.manipulability_batch(subset), reference, atol=1e-9)

    rows = [
        ("twohands, 1 thread", args.samples / serial),
        (f"twohands, all threads ({os.cpu_count()})", args.samples / parallel),
        ("Pinocchio 'pin' from a Python loop", args.pinocchio_samples / pinocchio_time),
    ]
    print(f"FK + Jacobian + manipulability, default robot left arm (7 DOF); {platform.processor() or platform.machine()}, {os.cpu_count()} cores")
    print(f"{'implementation':<40} {'samples/s':>14} {'ns/sample':>10} {'vs Pinocchio':>13}")
    for name, rate in rows:
        print(f"{name:<40} {rate:>14,.0f} {1e9 / rate:>10.1f} {rate / rows[2][1]:>12.1f}x")


if __name__ == "__main__":
    main()
