"""A suite of varied tasks planned end to end, each feasible plan checked by the Pinocchio + coal oracle.

The tasks are built in code from the default scene's furniture: a table at the robot's front
left, a cart at its right, their mirrors, and boxes of clutter. Objects of every shape rest on a
surface (their centre above it by half their height). Every task plans with seed 0, so one
reachability map (the default one, cached per robot and seed) serves all of them.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import numpy as np
import pytest

import twohands
from twohands.plan import Plan
from twohands.planner import PlannerSettings
from twohands.planner import plan_task as plan
from twohands.scene import Scene, SceneError

from mesh_robots import box_mesh, write_mesh
from plan_oracle import inspect_plan

#: The planner's budget per task [s]: far above what any task of the suite takes on a quiet 2-core
#: machine (the slowest, the mesh handover, about 3 s), so that the outcome does not depend on the
#: machine's load; the time limit itself is tested with a short one.
TIME_LIMIT = 15.0
#: The short budget of the time-limit test [s], and tasks that take longer than that.
SHORT_TIME_LIMIT = 0.5
#: A plan may overrun its budget by this share, plus a second, for the stage in flight to end.
TIME_LIMIT_OVERRUN = 0.5
TABLE_TOP = 0.72
CART_TOP = 0.60
TABLE = {"name": "table", "shape": {"type": "box", "size": [0.70, 1.00, TABLE_TOP]}, "pose": {"position": [0.75, 0.45, TABLE_TOP / 2]}}
CART = {"name": "cart", "shape": {"type": "box", "size": [0.50, 0.40, CART_TOP]}, "pose": {"position": [0.15, -0.80, CART_TOP / 2]}}

BOTTLE = {"type": "cylinder", "radius": 0.035, "length": 0.28}
BOX = {"type": "box", "size": [0.05, 0.06, 0.16]}
SPHERE = {"type": "sphere", "radius": 0.035}
CAPSULE = {"type": "capsule", "radius": 0.03, "length": 0.14}
CAN = {"type": "cylinder", "radius": 0.03, "length": 0.12}
#: Wider than the gripper's stroke (each finger opens 5 cm) across every face pair.
WIDE_BOX = {"type": "box", "size": [0.16, 0.17, 0.15]}
WIDE_SPHERE = {"type": "sphere", "radius": 0.09}
MESH_BOX_SIZE = (0.05, 0.05, 0.14)


#: What a reason for an object too wide to grasp should say (one of these words).
STROKE_WORDS = ("stroke", "wider", "too wide", "width")


def mirrored(obstacle: dict) -> dict:
    x, y, z = obstacle["pose"]["position"]
    return {**obstacle, "pose": {"position": [x, -y, z]}}


def half_height(shape: dict) -> float:
    if shape["type"] == "box":
        return shape["size"][2] / 2
    if shape["type"] == "cylinder":
        return shape["length"] / 2
    if shape["type"] == "capsule":
        return shape["length"] / 2 + shape["radius"]
    if shape["type"] == "sphere":
        return shape["radius"]
    return MESH_BOX_SIZE[2] / 2


def about_z(angle: float) -> list[float]:
    return [0.0, 0.0, float(np.sin(angle / 2)), float(np.cos(angle / 2))]


def about_x(angle: float) -> list[float]:
    return [float(np.sin(angle / 2)), 0.0, 0.0, float(np.cos(angle / 2))]


@dataclass(frozen=True)
class Task:
    """An object moved from (x, y) on one surface to (x, y) on another; z is the surface's top."""

    shape: dict
    start: tuple[float, float, float]
    goal: tuple[float, float, float]
    #: Strategies that the geometry allows (e.g. a start only the left arm reaches: no right-arm plan).
    expected: frozenset[str]
    obstacles: tuple[dict, ...] = (TABLE, CART)
    #: The object's orientation at the start and the goal.
    orientation: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)
    #: When the object lies on its side (rotated about x), its resting height is its radius.
    height: Optional[float] = None
    #: An infeasible task whose cause the planner can name before trying options (then the report
    #: may be empty): words of which the reason must hold one.
    infeasible_because: tuple[str, ...] = ()

    def scene(self, base_dir: Optional[Path] = None) -> Scene:
        height = half_height(self.shape) if self.height is None else self.height
        pose = lambda p: {"position": [p[0], p[1], p[2] + height], "orientation": list(self.orientation)}  # noqa: E731
        data = {
            "name": "suite",
            "obstacles": list(self.obstacles),
            "object": {"name": "object", "shape": self.shape},
            "start": pose(self.start),
            "goal": pose(self.goal),
            "planner": {"seed": 0, "time_limit": TIME_LIMIT},
        }
        return Scene.from_dict(data, base_dir=str(base_dir) if base_dir else None)


LEFT_TO_RIGHT = frozenset({"handover_left_to_right"})
RIGHT_TO_LEFT = frozenset({"handover_right_to_left"})
SINGLE_LEFT = frozenset({"single_left"})
SINGLE_RIGHT = frozenset({"single_right"})
INFEASIBLE = frozenset({"infeasible"})

ON_TABLE = (0.55, 0.50, TABLE_TOP)
ON_CART = (0.15, -0.70, CART_TOP)
#: On the table, 20 cm right of ON_TABLE: still the left arm's side.
NEAR_LEFT = (0.62, 0.30, TABLE_TOP)
MIRRORED_FURNITURE = (mirrored(TABLE), mirrored(CART))
CLUTTER = tuple(
    {"name": f"clutter_{k}", "shape": {"type": "box", "size": list(size)}, "pose": {"position": [x, y, TABLE_TOP + size[2] / 2]}}
    for k, (x, y, size) in enumerate([(0.70, 0.50, (0.06, 0.06, 0.20)), (0.58, 0.64, (0.08, 0.05, 0.12)), (0.60, 0.36, (0.05, 0.08, 0.10))])
)


def mirror_point(point: tuple[float, float, float]) -> tuple[float, float, float]:
    return (point[0], -point[1], point[2])


TASKS: dict[str, Task] = {
    # Handovers: the table is out of the right arm's reach, the cart out of the left's.
    "bottle_left_to_right": Task(BOTTLE, ON_TABLE, ON_CART, LEFT_TO_RIGHT),
    "bottle_right_to_left": Task(BOTTLE, mirror_point(ON_TABLE), mirror_point(ON_CART), RIGHT_TO_LEFT, MIRRORED_FURNITURE),
    "box_left_to_right": Task(BOX, ON_TABLE, ON_CART, LEFT_TO_RIGHT),
    "box_turned_right_to_left": Task(BOX, mirror_point(ON_TABLE), mirror_point(ON_CART), RIGHT_TO_LEFT, MIRRORED_FURNITURE, orientation=tuple(about_z(0.5))),
    "sphere_left_to_right": Task(SPHERE, ON_TABLE, ON_CART, LEFT_TO_RIGHT),
    "capsule_right_to_left": Task(CAPSULE, mirror_point(ON_TABLE), mirror_point(ON_CART), RIGHT_TO_LEFT, MIRRORED_FURNITURE),
    "can_lying_left_to_right": Task(CAN, ON_TABLE, ON_CART, LEFT_TO_RIGHT, orientation=tuple(about_x(np.pi / 2)), height=CAN["radius"]),
    "cluttered_left_to_right": Task(BOTTLE, ON_TABLE, ON_CART, LEFT_TO_RIGHT, (TABLE, CART) + CLUTTER),
    "mesh_left_to_right": Task({"type": "mesh", "path": "box.stl"}, ON_TABLE, ON_CART, LEFT_TO_RIGHT),
    # One arm: start and goal both on its side of the table.
    "bottle_single_left": Task(BOTTLE, ON_TABLE, NEAR_LEFT, SINGLE_LEFT),
    "bottle_single_right": Task(BOTTLE, mirror_point(ON_TABLE), mirror_point(NEAR_LEFT), SINGLE_RIGHT, MIRRORED_FURNITURE),
    "box_single_left": Task(BOX, ON_TABLE, NEAR_LEFT, SINGLE_LEFT),
    "sphere_single_right": Task(SPHERE, mirror_point(ON_TABLE), mirror_point(NEAR_LEFT), SINGLE_RIGHT, MIRRORED_FURNITURE),
    "capsule_single_left": Task(CAPSULE, ON_TABLE, NEAR_LEFT, SINGLE_LEFT),
    "cluttered_single_left": Task(BOTTLE, ON_TABLE, (0.62, 0.24, TABLE_TOP), SINGLE_LEFT, (TABLE, CART) + CLUTTER),
    "can_single_right_to_cart": Task(CAN, (0.55, -0.35, TABLE_TOP), (0.25, -0.70, CART_TOP), SINGLE_RIGHT, (mirrored(TABLE), CART)),
    # Infeasible.
    "goal_out_of_reach": Task(BOTTLE, ON_TABLE, (2.50, 0.0, TABLE_TOP), INFEASIBLE),
    "goal_inside_the_table": Task(BOTTLE, ON_TABLE, (0.75, 0.45, 0.30), INFEASIBLE, infeasible_because=("inside obstacle 'table'",)),
    "start_inside_the_table": Task(BOTTLE, (0.75, 0.45, 0.30), ON_CART, INFEASIBLE, infeasible_because=("inside obstacle 'table'",)),
    "box_wider_than_the_stroke": Task(WIDE_BOX, ON_TABLE, ON_CART, INFEASIBLE, infeasible_because=STROKE_WORDS),
    "sphere_wider_than_the_stroke": Task(WIDE_SPHERE, ON_TABLE, ON_CART, INFEASIBLE, infeasible_because=STROKE_WORDS),
}

# Feasible tasks the planner currently fails, with what goes wrong (the planner is being improved:
# these stay strict, so a fixed one shows as XPASS and must be moved out).
INFEASIBLE_BUT_FEASIBLE = "planner returns infeasible for a task like a feasible one with another object shape: "
#: Why a small object on a surface is hard for this gripper: its jaws are modelled open (10 cm)
#: throughout, so on a table only grasps from above clear it, at the start and at the goal alike;
#: both hands then hold the object from the same side in its frame, and meet at the handover.
FROM_ABOVE_ONLY = "only grasps from above clear the table with the jaws open, so both hands come from the same side: "
KNOWN_FAILURES: dict[str, str] = {
    "sphere_left_to_right": INFEASIBLE_BUT_FEASIBLE + FROM_ABOVE_ONLY + "16 of 192 left grasps clear the table at the start; at the handover every second-arm grasp collides",
    "can_lying_left_to_right": INFEASIBLE_BUT_FEASIBLE + FROM_ABOVE_ONLY + "6 of 104 left grasps clear the table at the start (all from above)",
    "cluttered_single_left": "planner returns infeasible (the same pick succeeds in cluttered_left_to_right; the goal is 2.5 cm from a clutter box, "
    "so this one is not proven feasible): left approach at the start in collision, no free home path",
}
NOT_RUN: dict[str, str] = {}

#: Tasks that take longer than SHORT_TIME_LIMIT: planned with it, they must end soon after it.
TIME_LIMITED = ["capsule_right_to_left", "mesh_left_to_right"]

FEASIBLE = [name for name, task in TASKS.items() if task.expected != INFEASIBLE]
INFEASIBLE_TASKS = [name for name, task in TASKS.items() if task.expected == INFEASIBLE]


@pytest.fixture(scope="module")
def mesh_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("suite_meshes")
    write_mesh(folder / "box.stl", *box_mesh(MESH_BOX_SIZE))
    return folder


@dataclass
class Planned:
    scene: Scene
    plan: Plan
    seconds: float


@pytest.fixture(scope="module")
def planned(default_robot: twohands.Robot, default_map: twohands.ReachabilityMap, mesh_dir: Path):
    """Each task planned once (a test of a task and the report share it)."""
    done: dict[str, Planned] = {}

    def get(name: str) -> Planned:
        if name not in done:
            scene = TASKS[name].scene(mesh_dir)
            begin = time.perf_counter()
            result = plan(scene, robot=default_robot, reach_map=default_map)
            done[name] = Planned(scene, result, time.perf_counter() - begin)
        return done[name]

    return get


def _marked(names: list[str], known: Optional[dict[str, str]] = None) -> list:
    known = KNOWN_FAILURES if known is None else known

    def marks(name: str) -> list:
        if name in NOT_RUN:
            return [pytest.mark.xfail(run=False, reason=NOT_RUN[name])]
        return [pytest.mark.xfail(strict=True, reason=known[name])] if name in known else []

    return [pytest.param(name, marks=marks(name)) for name in names]


@pytest.mark.parametrize("name", _marked(FEASIBLE))
def test_feasible_task_plans_and_passes_the_oracle(planned, default_robot: twohands.Robot, name: str) -> None:
    result = planned(name)
    plan_ = result.plan
    assert plan_.strategy in TASKS[name].expected, f"{name}: {plan_.strategy} ({plan_.reason}); expected {sorted(TASKS[name].expected)}; report {plan_.report}"
    if plan_.strategy.startswith("single"):
        assert plan_.handover is None and len({hold.arm for hold in plan_.holds}) == 1
    else:
        assert plan_.handover is not None and len(plan_.holds) == 2
    check = inspect_plan(plan_, result.scene, default_robot)
    print(f"\n{name}: {plan_.strategy}, planned in {result.seconds:.2f} s, {plan_.trajectory.duration:.1f} s long, {check.states} states checked")
    assert not check.violations, f"{name}: " + "\n".join(check.violations)


@pytest.mark.parametrize("name", _marked(INFEASIBLE_TASKS))
def test_infeasible_task_returns_infeasible_with_a_reason(planned, name: str) -> None:
    """Not an exception: ``infeasible``, with a reason that names the cause where the planner can
    tell it up front, and otherwise the report of every option it rejected."""
    plan_ = planned(name).plan
    assert plan_.strategy == "infeasible", f"{name}: planned as {plan_.strategy} ({plan_.reason})"
    assert plan_.trajectory is None and not plan_.holds
    because = TASKS[name].infeasible_because
    if because:
        assert any(word in plan_.reason for word in because), f"{name}: the reason {plan_.reason!r} says none of {because}; report {plan_.report}"
    else:
        counts = [n for reasons in plan_.report.values() for n in reasons.values()]
        assert plan_.reason.strip() and sum(counts) > 0, f"{name}: reason {plan_.reason!r}, report {plan_.report}"


@pytest.mark.parametrize("name", TIME_LIMITED)
def test_planning_keeps_to_its_time_limit(default_robot: twohands.Robot, default_map: twohands.ReachabilityMap, mesh_dir: Path, name: str) -> None:
    """Planned with a budget shorter than they need, tasks end soon after it, infeasible for lack of time."""
    scene = TASKS[name].scene(mesh_dir)
    begin = time.perf_counter()
    result = plan(scene, robot=default_robot, reach_map=default_map, settings=PlannerSettings(seed=0, time_limit=SHORT_TIME_LIMIT))
    seconds = time.perf_counter() - begin
    assert result.strategy == "infeasible" and "time limit" in result.reason, f"{name}: {result.strategy} ({result.reason}) within {SHORT_TIME_LIMIT} s"
    assert seconds <= SHORT_TIME_LIMIT * (1 + TIME_LIMIT_OVERRUN) + 1.0, f"{name}: {seconds:.1f} s against a limit of {SHORT_TIME_LIMIT} s; stages {result.timing.stages}"


def test_same_seed_gives_the_same_plan(planned, default_robot: twohands.Robot, default_map: twohands.ReachabilityMap) -> None:
    first = planned("bottle_single_right")
    again = plan(first.scene, robot=default_robot, reach_map=default_map)
    assert first.plan.trajectory is not None, first.plan.reason
    assert again.strategy == first.plan.strategy
    assert again.trajectory == first.plan.trajectory
    assert again.holds == first.plan.holds and again.grasps == first.plan.grasps


@pytest.mark.parametrize("time_limit", [0.0, -1.0])
def test_a_zero_or_negative_time_limit_is_a_clear_error(time_limit: float) -> None:
    with pytest.raises(Exception, match="time_limit"):
        PlannerSettings(time_limit=time_limit)
    data = TASKS["box_single_left"].scene().model_dump(mode="json", exclude_none=True)
    data["planner"] = {"seed": 0, "time_limit": time_limit}
    with pytest.raises(SceneError, match="planner.time_limit"):
        Scene.from_dict(data)
