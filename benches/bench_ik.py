"""IK throughput and success: twohands analytic and numeric against Pinocchio loops in Python.

Run: uv run --extra dev python benches/bench_ik.py [--targets N] [--singular-targets M] [--pinocchio-targets K]
(CI: --targets 2000 --singular-targets 200 --pinocchio-targets 20 --pinocchio-singular-targets 5 --repeats 1)

Two target sets, every solver on the same targets in one process, seeded from the arm's home:

- uniform: TCP poses of uniformly random configurations of the default robot's left arm;
- singular (issue 12): per arm, half with the elbow straight (q4 = 0) and half stretched out
  (q2, q4, q6 within ±0.02 rad of 0), the other joints uniform.

Peers, all from Python on Pinocchio:

- "Pinocchio DLS": the same algorithm as twohands' numeric solver (Levenberg–Marquardt with damping
  ½‖e‖² + μ₀, joint-limit clamping, tolerances 1e-9 m / 1e-9 rad, 100 iterations per start, the
  stall rule (2% in 12 iterations), up to 50 random restarts), with twohands' μ₀ = 1e-12 and with the
  former μ₀ = 1e-6;
- "Pinocchio CLIK": the loop of Pinocchio's inverse-kinematics example (error log6 in the joint frame,
  Jlog6, damping 1e-12, step 0.1, 1,000 iterations), with clamping and random restarts added.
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


def singular_configurations(arm: twohands.Arm, count: int, seed: int) -> np.ndarray:
    """Half with q4 = 0, half with q2, q4, q6 uniform within ±0.02 rad (as tests/test_ik.py)."""
    configurations = arm.random_configurations(count, seed=seed)
    rng = np.random.default_rng(seed + 1)
    configurations[0::2, 3] = 0.0
    configurations[1::2][:, [1, 3, 5]] = rng.uniform(-0.02, 0.02, size=(len(configurations[1::2]), 3))
    return configurations


def best_of(repeats: int, function) -> tuple[float, object]:
    best, result = float("inf"), None
    for _ in range(repeats):
        start = time.perf_counter()
        result = function()
        best = min(best, time.perf_counter() - start)
    return best, result


class PinocchioArm:
    """The arm's joints and TCP frame in a Pinocchio model of the whole robot."""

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
        for start in range(MAX_RESTARTS + 1):
            arm_q = np.clip(seed, self.lower, self.upper) if start == 0 else rng.uniform(self.lower, self.upper)
            solution = self.run(pin.SE3(target[:3, :3], target[:3, 3]), arm_q)
            if solution is not None:
                return solution
        return None

    def pose(self, arm_q: np.ndarray) -> pin.SE3:
        self.q[self.q_indices] = arm_q
        pin.forwardKinematics(self.model, self.data, self.q)
        return pin.updateFramePlacement(self.model, self.data, self.frame)

    def jacobian(self, frame: pin.ReferenceFrame) -> np.ndarray:
        return pin.computeFrameJacobian(self.model, self.data, self.q, self.frame, frame)[:, self.v_indices]


class PinocchioDls(PinocchioArm):
    """twohands' numeric algorithm written against Pinocchio, as a user would; `floor` is μ₀."""

    def __init__(self, robot: twohands.Robot, arm: twohands.Arm, floor: float) -> None:
        super().__init__(robot, arm)
        self.floor = floor

    def run(self, goal: pin.SE3, arm_q: np.ndarray) -> np.ndarray | None:
        history = [np.inf] * STALL
        for iteration in range(MAX_ITERATIONS):
            pose = self.pose(arm_q)
            error = np.concatenate([goal.translation - pose.translation, pin.log3(goal.rotation @ pose.rotation.T)])
            if np.linalg.norm(error[:3]) <= TOLERANCE and np.linalg.norm(error[3:]) <= TOLERANCE:
                return arm_q
            squared = float(error @ error)
            if iteration >= STALL and squared > 0.98 * history[iteration % STALL]:
                return None
            history[iteration % STALL] = squared
            jacobian = self.jacobian(pin.LOCAL_WORLD_ALIGNED)
            damped = jacobian @ jacobian.T + (0.5 * squared + self.floor) * np.eye(6)
            arm_q = np.clip(arm_q + jacobian.T @ np.linalg.solve(damped, error), self.lower, self.upper)
        return None


class PinocchioClik(PinocchioArm):
    """Pinocchio's documented CLIK loop (examples/inverse-kinematics.py) on the TCP frame."""

    DAMPING, STEP, ITERATIONS = 1e-12, 0.1, 1_000

    def solve(self, target: np.ndarray, seed: np.ndarray, rng: np.random.Generator) -> np.ndarray | None:
        # 1,000 iterations per start: a fifth of the restarts keeps the budget near the DLS loop's.
        for start in range(MAX_RESTARTS // 5 + 1):
            arm_q = np.clip(seed, self.lower, self.upper) if start == 0 else rng.uniform(self.lower, self.upper)
            solution = self.run(pin.SE3(target[:3, :3], target[:3, 3]), arm_q)
            if solution is not None:
                return solution
        return None

    def run(self, goal: pin.SE3, arm_q: np.ndarray) -> np.ndarray | None:
        for _ in range(self.ITERATIONS):
            pose = self.pose(arm_q)
            if np.linalg.norm(goal.translation - pose.translation) <= TOLERANCE and np.linalg.norm(pin.log3(goal.rotation @ pose.rotation.T)) <= TOLERANCE:
                return arm_q
            to_goal = pose.actInv(goal)
            error = pin.log6(to_goal).vector
            jacobian = -pin.Jlog6(to_goal.inverse()) @ self.jacobian(pin.LOCAL)
            velocity = -jacobian.T @ np.linalg.solve(jacobian @ jacobian.T + self.DAMPING * np.eye(6), error)
            arm_q = np.clip(arm_q + self.STEP * velocity, self.lower, self.upper)
        return None


def pinocchio_row(name: str, peer: PinocchioArm, arm: twohands.Arm, targets: np.ndarray) -> tuple:
    rng = np.random.default_rng(0)
    start = time.perf_counter()
    solutions = [peer.solve(t, arm.home, rng) for t in targets]
    seconds = time.perf_counter() - start
    solved = [(q, t) for q, t in zip(solutions, targets) if q is not None]
    error = max((np.abs(arm.fk(q) - t).max() for q, t in solved), default=float("nan"))
    return name, len(targets) / seconds, len(solved) / len(targets), error


#: The numeric solver's damping floor before issue 12, and tolerances a planner could live with.
FORMER_FLOOR = twohands.IkSettings(damping_floor=1e-6)
LOOSE = twohands.IkSettings(position_tolerance=1e-6, orientation_tolerance=1e-6)


def twohands_row(name: str, arm: twohands.Arm, targets: np.ndarray, repeats: int, **options) -> tuple:
    seconds, (solutions, success) = best_of(repeats, lambda: arm.ik_batch(targets, **options))
    error = np.abs(arm.fk_batch(solutions[success]) - targets[success]).max() if success.any() else float("nan")
    return name, len(targets) / seconds, success.mean(), error


def print_table(title: str, rows: list[tuple], reference: float) -> None:
    print(f"\n{title}")
    print(f"{'implementation':<60} {'solves/s':>12} {'µs/solve':>9} {'success':>8} {'max |ΔT|':>9} {'vs Pinocchio':>13}")
    for name, rate, success, error in rows:
        print(f"{name:<60} {rate:>12,.0f} {1e6 / rate:>9.2f} {100 * success:>7.2f}% {error:>9.1e} {rate / reference:>12.1f}x")


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--targets", type=int, default=100_000)
    parser.add_argument("--singular-targets", type=int, default=2_000, help="per arm, half of each kind")
    parser.add_argument("--pinocchio-targets", type=int, default=300)
    parser.add_argument("--pinocchio-singular-targets", type=int, default=100, help="of each kind, left arm")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--quick", action="store_true", help="tiny sizes, one repeat: checks that the bench runs (CI), measures nothing")
    args = parser.parse_args()
    if args.quick:
        args.targets, args.pinocchio_targets, args.repeats = 2_000, 10, 1

    robot = twohands.Robot.default()
    arm = robot.arms["left"]
    print(f"IK, default robot (7 DOF arms); {platform.processor() or platform.machine()}, {os.cpu_count()} cores")
    targets = arm.fk_batch(arm.random_configurations(args.targets, seed=0))
    numeric_count = max(args.targets // 10, 1)
    arm.ik_batch(targets[:1000])  # warm-up: thread pools, page faults

    rows = []
    for solver, count in (("analytic", args.targets), ("numeric", numeric_count)):
        for threads in (1, 0):
            label = f"twohands {solver}, {'1 thread' if threads == 1 else f'all threads ({os.cpu_count()})'}"
            rows.append(twohands_row(label, arm, targets[:count], args.repeats, solver=solver, threads=threads))
    rows.append(twohands_row("twohands numeric, 1 thread, μ₀ 1e-6 (before issue 12)", arm, targets[:numeric_count], args.repeats, solver="numeric", threads=1, settings=FORMER_FLOOR))
    rows.append(twohands_row("twohands numeric, 1 thread, tolerance 1e-6", arm, targets[:numeric_count], args.repeats, solver="numeric", threads=1, settings=LOOSE))
    uniform_peer = pinocchio_row("Pinocchio DLS loop (μ₀ 1e-12), 1 thread", PinocchioDls(robot, arm, 1e-12), arm, targets[: args.pinocchio_targets])
    rows.append(uniform_peer)
    print(f"uniform targets: {args.targets} analytic, {numeric_count} numeric, {args.pinocchio_targets} Pinocchio")
    print_table("uniform targets, left arm", rows, uniform_peer[1])

    peers = {
        "DLS (μ₀ 1e-12)": lambda: PinocchioDls(robot, robot.arms["left"], 1e-12),
        "DLS (μ₀ 1e-6, as twohands before)": lambda: PinocchioDls(robot, robot.arms["left"], 1e-6),
        "CLIK example": lambda: PinocchioClik(robot, robot.arms["left"]),
    }
    for kind, rows_of_kind in (("q4 = 0", slice(0, None, 2)), ("q2, q4, q6 within 0.02 rad", slice(1, None, 2))):
        rows = []
        for side in ("left", "right"):
            side_arm = robot.arms[side]
            singular = side_arm.fk_batch(singular_configurations(side_arm, args.singular_targets, seed=31))[rows_of_kind]
            for solver in ("analytic", "numeric"):
                rows.append(twohands_row(f"twohands {solver}, {side}, 1 thread", side_arm, singular, args.repeats, solver=solver, threads=1))
            rows.append(twohands_row(f"twohands numeric, {side}, 1 thread, μ₀ 1e-6 (before)", side_arm, singular, 1, solver="numeric", threads=1, settings=FORMER_FLOOR))
        left = robot.arms["left"]
        singular = left.fk_batch(singular_configurations(left, args.singular_targets, seed=31))[rows_of_kind][: args.pinocchio_singular_targets]
        peer_rows = [pinocchio_row(f"Pinocchio {name}, left, 1 thread", make(), left, singular) for name, make in peers.items()]
        print_table(f"singular targets, {kind}: {len(range(args.singular_targets)[rows_of_kind])} per arm, {len(singular)} for Pinocchio", rows + peer_rows, peer_rows[0][1])


if __name__ == "__main__":
    main()
