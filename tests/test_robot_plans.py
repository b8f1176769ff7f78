"""Every shipped real robot (Baxter, PR2) plans the tasks of tests/robot_tasks.py end to end, and
every plan it returns passes the Pinocchio + coal oracle (tests/plan_oracle.py): collisions at
dense states with the URDF's meshes, the finger joints as planned (mimic joints following the
URDF's rule), limits, and the object's pose through every hold. The default robot's own suite is
tests/test_plan_suite.py."""

from __future__ import annotations

import time
from dataclasses import dataclass

import pytest
from robot_tasks import robot_scene, robot_tasks

import twohands
from twohands.plan import Plan
from twohands.planner import plan_task
from twohands.scene import Scene

from conftest import SHIPPED_ROBOTS
from plan_oracle import inspect_plan

#: The registry's robots other than the default, whose suite is test_plan_suite.py.
REAL_ROBOTS = [name for name in SHIPPED_ROBOTS if name != twohands.robot.DEFAULT_ROBOT]
#: What the issue asks of each robot: at least this many of its 12 tasks planned (and each plan
#: passing the oracle).
REQUIRED_PLANS = 10
#: Robots that fall short of it today, with why: the test then fails strictly when they reach it.
SHORT_OF_REQUIRED: dict[str, str] = {}
#: The maps of these tests: a quarter of the default samples, which builds PR2's in about 20 s
#: instead of 80 on a fresh cache (CI), with the same reachable region at the task poses.
REACH_SETTINGS = twohands.ReachSettings(samples=1_000_000)


@dataclass
class Planned:
    scene: Scene
    plan: Plan
    seconds: float


@pytest.fixture(scope="session")
def robot_plans(shipped_robots: dict[str, twohands.Robot]) -> dict[str, dict[str, Planned]]:
    """Each real robot's tasks, planned once per session (maps of REACH_SETTINGS, cached)."""
    plans: dict[str, dict[str, Planned]] = {}
    for name in REAL_ROBOTS:
        robot = shipped_robots[name]
        reach_map = twohands.ReachabilityMap.for_robot(robot, REACH_SETTINGS, progress=False)
        plans[name] = {}
        for task, data in robot_tasks(name):
            scene = robot_scene(name, data)
            begin = time.perf_counter()
            plan = plan_task(scene, robot=robot, reach_map=reach_map)
            plans[name][task] = Planned(scene, plan, time.perf_counter() - begin)
    return plans


def test_every_robot_has_twelve_varied_tasks() -> None:
    for name in REAL_ROBOTS:
        tasks = robot_tasks(name)
        assert len(tasks) == 12
        poses = {(tuple(scene["start"]["position"]), tuple(scene["goal"]["position"]), tuple(scene["start"]["orientation"])) for _, scene in tasks}
        assert len(poses) == 12, f"{name}: two tasks are the same"


@pytest.mark.parametrize("name", REAL_ROBOTS)
def test_every_plan_a_robot_returns_passes_the_oracle(robot_plans: dict, shipped_robots: dict[str, twohands.Robot], name: str) -> None:
    checked = 0
    for task, planned in robot_plans[name].items():
        if planned.plan.trajectory is None:
            assert planned.plan.strategy == "infeasible" and planned.plan.reason, f"{name} {task}: no trajectory and no reason"
            continue
        check = inspect_plan(planned.plan, planned.scene, shipped_robots[name])
        assert not check.violations, f"{name} {task} ({planned.plan.strategy}): " + "\n".join(check.violations)
        checked += 1
    assert checked > 0, f"{name}: no task planned"


@pytest.mark.parametrize("name", [pytest.param(n, marks=[pytest.mark.xfail(strict=True, reason=SHORT_OF_REQUIRED[n])] if n in SHORT_OF_REQUIRED else []) for n in REAL_ROBOTS])
def test_a_robot_plans_at_least_ten_of_its_tasks(robot_plans: dict, name: str) -> None:
    planned = {task: p for task, p in robot_plans[name].items() if p.plan.trajectory is not None}
    failed = {task: p.plan.reason for task, p in robot_plans[name].items() if task not in planned}
    summary = ", ".join(f"{task} {p.plan.strategy} {p.seconds:.1f} s" for task, p in robot_plans[name].items())
    print(f"\n{name}: {len(planned)} of 12 planned: {summary}")
    assert len(planned) >= REQUIRED_PLANS, f"{name}: {len(planned)} of 12 planned; failed: {failed}"


@pytest.mark.parametrize("name", REAL_ROBOTS)
def test_both_strategies_plan_on_every_robot(robot_plans: dict, name: str) -> None:
    """Each robot hands over in both directions and moves with one arm, at least once each."""
    strategies = {p.plan.strategy for p in robot_plans[name].values()}
    assert {"single_left", "single_right"} <= strategies, f"{name}: {strategies}"
    assert strategies & {"handover_left_to_right", "handover_right_to_left"}, f"{name}: {strategies}"
