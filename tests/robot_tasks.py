"""Tasks for every shipped robot, built in code from its shipped scene (a table, a side table and a
box): handovers either way and single-arm moves on each table, the poses offset and turned about
the vertical so that no two tasks are the same. Shared by tests/test_robot_plans.py and
benches/bench_plan.py --robot."""

from __future__ import annotations

import copy
import math

from twohands.scene import Scene

#: (start offset, goal offset) on the tables [m], and the object's turn about the vertical [deg].
HANDOVER_OFFSETS = [((0.0, 0.0), (0.0, 0.0), 0), ((-0.06, 0.04), (0.04, 0.05), 30), ((0.05, -0.04), (-0.05, -0.03), 60), ((-0.04, -0.06), (0.05, -0.05), 90)]
#: Single-arm moves: from the scene's pose on one table to another spot of the same table (further
#: out: PR2's start is 7 cm from its table's near edge).
SINGLE_OFFSETS = [((0.0, 0.0), (0.10, 0.08), 0), ((0.04, -0.04), (0.08, -0.10), 45)]


def _pose(position: list[float], offset: tuple[float, float], yaw_degrees: float) -> dict:
    half = math.radians(yaw_degrees) / 2
    return {"position": [position[0] + offset[0], position[1] + offset[1], position[2]], "orientation": [0.0, 0.0, math.sin(half), math.cos(half)]}


def robot_tasks(robot: str) -> list[tuple[str, dict]]:
    """(name, scene dict) for the shipped robot ``robot``: 4 handovers each way and 2 single-arm
    moves on each table, 12 in all."""
    base = Scene.for_robot(robot).model_dump(mode="json", exclude_none=True)
    start, goal = base["start"]["position"], base["goal"]["position"]
    tasks = []

    def task(name: str, a: list[float], a_offset, b: list[float], b_offset, yaw: float) -> None:
        scene = copy.deepcopy(base)
        scene["name"] = f"{robot}_{name}"
        scene["start"], scene["goal"] = _pose(a, a_offset, yaw), _pose(b, b_offset, yaw)
        tasks.append((name, scene))

    for index, (start_offset, goal_offset, yaw) in enumerate(HANDOVER_OFFSETS):
        task(f"handover_{index}", start, start_offset, goal, goal_offset, yaw)
        task(f"handover_back_{index}", goal, goal_offset, start, start_offset, yaw)
    for index, (from_offset, to_offset, yaw) in enumerate(SINGLE_OFFSETS):
        task(f"table_{index}", start, from_offset, start, to_offset, yaw)
        task(f"side_table_{index}", goal, from_offset, goal, to_offset, yaw)
    return tasks


def robot_scene(robot: str, scene: dict) -> Scene:
    return Scene.from_dict(scene, origin=scene["name"])

