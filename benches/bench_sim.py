"""Plans of the planner's benchmark suite executed in MuJoCo: how many deliver the object, and how fast
the simulation runs against real time.

Run: uv run --extra dev --extra sim python benches/bench_sim.py [--tasks 200] [--seed 0] [--timestep 0.002]

The suite is bench_plan.py's seeded generator (``random_tasks``): bottles and boxes from a table to a
cart by a handover either way, or moved on the table by one arm. Each task is planned (seed 0), and
each feasible plan simulated with the default settings (docs/simulation.md). A plan succeeds when the
object ends within 2 cm and 10° of its goal and upright; the failures are counted by their first
event (dropped, slipped, disturbed) or, with none, by what was off at the end. The real-time factor
is simulated seconds over the wall seconds of the stepping (the model's build excluded).
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

import twohands
from twohands.collision import CollisionChecker
from twohands.reach import ReachabilityMap, ReachSettings
from twohands.scene import Scene
from twohands.sim import SimSettings, build_sim_model, run

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_plan import layout_key, random_tasks  # noqa: E402


def failure_kind(result) -> str:
    if result.events:
        return result.events[0].kind
    if not result.upright:
        return "not upright at the end"
    return "off the goal at the end"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--quick", action="store_true", help="Three tasks (one of them plans): checks that the benchmark runs.")
    parser.add_argument("--timestep", type=float, default=SimSettings().timestep, help="MuJoCo's timestep [s].")
    args = parser.parse_args()
    if args.quick:
        args.tasks, args.timestep = 3, 0.004
    print(f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, twohands {twohands.__version__}")
    robot = twohands.Robot.default()
    reach_map = ReachabilityMap.for_robot(robot, ReachSettings(seed=0), progress=False)
    settings = SimSettings(timestep=args.timestep)
    checkers: dict[str, CollisionChecker] = {}
    rows = []
    for kind, data in random_tasks(args.tasks, args.seed):
        scene = Scene.from_dict(data)
        layout = layout_key(scene)
        if layout not in checkers:
            checkers[layout] = CollisionChecker(robot, scene)
        plan = twohands.plan_task(scene, robot=robot, checker=checkers[layout], reach_map=reach_map)
        if not plan.feasible:
            rows.append((kind, scene, plan, None))
            continue
        began = time.perf_counter()
        sim = build_sim_model(plan, settings, robot)
        built = time.perf_counter() - began
        result = run(plan, sim, settings)
        rows.append((kind, scene, plan, (result, built)))
        verdict = "" if result.arrived else f"FAILED ({failure_kind(result)}): "
        contacts = "; ".join(f"{c.first}-{c.second} {c.t_first:.2f}-{c.t_last:.2f} s ({c.steps} steps, {1000 * c.max_depth:.2f} mm)" for c in result.unexpected_contacts)
        print(f"  {scene.name} {kind:<14} {plan.strategy:<24} {verdict}{result.reason[:160]}" + (f"; unexpected contacts: {contacts}" if contacts else ""), flush=True)
    simulated = [r for r in rows if r[3] is not None]
    arrived = [r for r in simulated if r[3][0].arrived]
    print(f"\nsimulation suite: {len(rows)} random tasks (seed {args.seed}), {len(simulated)} planned and simulated, {len(arrived)} arrived", end="")
    print(f" ({100 * len(arrived) / max(1, len(simulated)):.1f}% of the plans)")
    for kind in ("left_to_right", "right_to_left", "single"):
        of_kind = [r for r in simulated if r[0] == kind]
        print(f"  {kind:<14} {sum(r[3][0].arrived for r in of_kind)}/{len(of_kind)} arrived")
    failures = Counter(failure_kind(r[3][0]) for r in simulated if not r[3][0].arrived)
    if failures:
        print("  failures by first cause: " + ", ".join(f"{kind} {count}" for kind, count in failures.most_common()))
    if simulated:
        results = [r[3][0] for r in simulated]
        position = [100 * r.position_error for r in results if r.arrived]
        factor = [r.real_time_factor for r in results]
        total_sim, total_wall = sum(r.sim_time for r in results), sum(r.wall_time for r in results)
        print(f"position error of the arrived: median {np.median(position) if position else float('nan'):.2f} cm, max {max(position, default=float('nan')):.2f} cm")
        print(f"largest tracking error: median {np.median([r.max_tracking_error for r in results]):.4f} rad; largest slip: median {100 * np.median([r.max_slip for r in results]):.2f} cm")
        with_contacts = sum(bool(r.unexpected_contacts) for r in results)
        print(f"plans with a contact they did not expect: {with_contacts}/{len(results)}")
        print(
            f"real-time factor: {total_sim / total_wall:.1f} overall ({total_sim:.0f} s simulated in {total_wall:.0f} s, timestep {settings.timestep * 1000:g} ms), "
            f"per plan median {np.median(factor):.1f}, min {np.min(factor):.1f}; model build median {1000 * np.median([r[3][1] for r in simulated]):.0f} ms"
        )


if __name__ == "__main__":
    main()
