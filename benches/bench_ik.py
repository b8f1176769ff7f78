"""IK throughput: twohands analytic and numeric (1 thread, all threads) against a Pinocchio DLS loop in Python.

Run: uv run --extra dev python benches/bench_ik.py [--targets N] [--pinocchio-targets M]

Targets are TCP poses of uniformly random configurations of the default robot's left arm (so all are
reachable); every solver gets the same ones, in one process, seeded from the arm's home. The Pinocchio
loop is the same algorithm as twohands' numeric solver: Levenberg–Marquardt with damping
½‖e‖² + 1e-6, joint-limit clamping, the same tolerances (1e-9 m, 1e-9 rad), 100 iterations per start,
the same stall rule (1% in 12 iterations) and up to 50 random restarts.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np
import pinocchio as pin

import twohands

TOLERANCE = 1e-9
MAX_ITERATIONS = 100
MAX_RESTARTS = 50
STALL = 12


def best_of(repeats: int, function) -> tuple[float, object]:
    best, result = float("inf"), None
    for _ in range(repeats):
        start = time.perf_counter()
        result = function()
        best = min(best, time.perf_counter() - start)
    return best, result


class PinocchioDls:
    """DLS / LM IK written against Pinocchio from Python, as a user would."""

    def __init__(self, robot: twohands.Robot, arm: twohands.Arm) -> None:
        self.model = pin.buildModelFromUrdf(str(robot.urdf_path))
        self.data = self.model.createData()
        self.frame = self.model.getFrameId(arm.tcp_link)
        joints = [self.model.joints[self.model.getJointId(n)] for n in arm.joint_names]
        self.q_indices = [j.idx_q for j in joints]
        self.v_indices = [j.idx_v for j in joints]
        self.lower, self.upper = arm.lower, arm.upper
        self.q = pin.neutral(self.model)

    def solve(self, target: np.ndarray, seed: np.ndarray, rng: np.random.Generator) -> np.ndarray | None:
        model, data, q = self.model, self.data, self.q
        goal = pin.SE3(target[:3, :3], target[:3, 3])
        for start in range(MAX_RESTARTS + 1):
            arm_q = np.clip(seed, self.lower, self.upper) if start == 0 else rng.uniform(self.lower, self.upper)
            history = [np.inf] * STALL
            for iteration in range(MAX_ITERATIONS):
                q[self.q_indices] = arm_q
                pin.forwardKinematics(model, data, q)
                pose = pin.updateFramePlacement(model, data, self.frame)
                error = np.concatenate([goal.translation - pose.translation, pin.log3(goal.rotation @ pose.rotation.T)])
                if np.linalg.norm(error[:3]) <= TOLERANCE and np.linalg.norm(error[3:]) <= TOLERANCE:
                    return arm_q
                squared = float(error @ error)
                if iteration >= STALL and squared > 0.98 * history[iteration % STALL]:
                    break
                history[iteration % STALL] = squared
                jacobian = pin.computeFrameJacobian(model, data, q, self.frame, pin.LOCAL_WORLD_ALIGNED)[:, self.v_indices]
                damped = jacobian @ jacobian.T + (0.5 * squared + 1e-6) * np.eye(6)
                arm_q = np.clip(arm_q + jacobian.T @ np.linalg.solve(damped, error), self.lower, self.upper)
        return None


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--targets", type=int, default=100_000)
    parser.add_argument("--pinocchio-targets", type=int, default=300)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--quick", action="store_true", help="tiny sizes, one repeat: checks that the bench runs (CI), measures nothing")
    args = parser.parse_args()
    if args.quick:
        args.targets, args.pinocchio_targets, args.repeats = 2_000, 10, 1

    robot = twohands.Robot.default()
    arm = robot.arms["left"]
    targets = arm.fk_batch(arm.random_configurations(args.targets, seed=0))
    numeric_count = args.targets // 10
    arm.ik_batch(targets[:1000])  # warm-up: thread pools, page faults

    rows = []
    for solver, count in (("analytic", args.targets), ("numeric", numeric_count)):
        for threads in (1, 0):
            seconds, (solutions, success) = best_of(args.repeats, lambda: arm.ik_batch(targets[:count], solver=solver, threads=threads))
            reached = arm.fk_batch(solutions[success])
            error = np.abs(reached - targets[:count][success]).max()
            label = f"twohands {solver}, {'1 thread' if threads == 1 else f'all threads ({os.cpu_count()})'}"
            rows.append((label, count / seconds, success.mean(), error))

    dls = PinocchioDls(robot, arm)
    rng = np.random.default_rng(0)
    subset = targets[: args.pinocchio_targets]
    start = time.perf_counter()
    pin_solutions = [dls.solve(t, arm.home, rng) for t in subset]
    pin_seconds = time.perf_counter() - start
    solved = [(q, t) for q, t in zip(pin_solutions, subset) if q is not None]
    pin_error = max(np.abs(arm.fk(q) - t).max() for q, t in solved)
    pin_rate = args.pinocchio_targets / pin_seconds
    rows.append(("Pinocchio DLS loop from Python, 1 thread", pin_rate, len(solved) / len(subset), pin_error))

    print(f"IK, default robot left arm (7 DOF), random reachable targets; {platform.processor() or platform.machine()}, {os.cpu_count()} cores")
    print(f"targets: {args.targets} analytic, {numeric_count} numeric, {args.pinocchio_targets} Pinocchio")
    print(f"{'implementation':<44} {'solves/s':>12} {'µs/solve':>9} {'success':>8} {'max |ΔT|':>9} {'vs Pinocchio':>13}")
    for name, rate, success, error in rows:
        print(f"{name:<44} {rate:>12,.0f} {1e6 / rate:>9.2f} {100 * success:>7.2f}% {error:>9.1e} {rate / pin_rate:>12.1f}x")


if __name__ == "__main__":
    main()
