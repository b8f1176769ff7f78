"""The planner on every shipped real robot (Baxter, PR2): how many of its tasks plan, how fast,
whether every plan passes the Pinocchio + coal oracle, and how many deliver the box in MuJoCo.

Run: uv run --extra dev --extra sim python benches/bench_robots.py [--robot baxter --robot pr2] [--no-simulate]

The tasks are tests/robot_tasks.py's 12 per robot, built from the robot's shipped scene (a table,
a side table, a box): 4 handovers each way and 2 single-arm moves on each table, poses offset and
turned. Each plans with the scene's budget and seed 0, on the robot's default reachability map
(built once and cached; its build time is not counted). The default robot's suite is
bench_plan.py.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

import twohands
from twohands.planner import plan_task
from twohands.reach import ReachabilityMap, ReachSettings

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
from robot_tasks import robot_scene, robot_tasks  # noqa: E402

from plan_oracle import inspect_plan  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", action="append", help="a shipped robot (repeatable; default: every real robot)")
    parser.add_argument("--quick", action="store_true", help="Baxter's first two tasks on a small map: checks that the benchmark runs")
    parser.add_argument("--no-simulate", dest="simulate", action="store_false", help="skip executing the plans in MuJoCo")
    args = parser.parse_args()
    robots = args.robot or [name for name in twohands.Robot.registry() if name != twohands.robot.DEFAULT_ROBOT]
    if args.quick:
        robots = ["baxter"]
    print(f"# {platform.processor() or platform.machine()}, {os.cpu_count()} cores, python {platform.python_version()}")
    print("| robot | planned | pass the oracle | arrive in MuJoCo | median plan (planned) | max plan | by strategy |")
    print("|---|---|---|---|---|---|---|")
    for name in robots:
        robot = twohands.Robot.shipped(name)
        settings = ReachSettings(samples=200_000) if args.quick else ReachSettings()
        reach_map = ReachabilityMap.for_robot(robot, settings, progress=False)
        tasks = robot_tasks(name)[:2] if args.quick else robot_tasks(name)
        seconds, passed, arrived, strategies = [], 0, 0, {}
        for _, data in tasks:
            scene = robot_scene(name, data)
            begin = time.perf_counter()
            plan = plan_task(scene, robot=robot, reach_map=reach_map)
            elapsed = time.perf_counter() - begin
            strategies[plan.strategy] = strategies.get(plan.strategy, 0) + 1
            if plan.trajectory is not None:
                seconds.append(elapsed)
                passed += not inspect_plan(plan, scene, robot).violations
                if args.simulate:
                    from twohands.sim import simulate

                    result = simulate(plan, robot=robot)
                    arrived += result.arrived
                    if not result.arrived:
                        print(f"  {scene.name}: {result.reason}", flush=True)
        median = f"{np.median(seconds):.2f} s" if seconds else "-"
        longest = f"{max(seconds):.1f} s" if seconds else "-"
        by_strategy = ", ".join(f"{k} {v}" for k, v in sorted(strategies.items()))
        simulated = f"{arrived}/{len(seconds)}" if args.simulate else "-"
        print(f"| {name} | {len(seconds)}/{len(tasks)} | {passed}/{len(seconds)} | {simulated} | {median} | {longest} | {by_strategy} |", flush=True)


if __name__ == "__main__":
    main()
