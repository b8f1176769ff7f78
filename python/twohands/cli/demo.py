"""``twohands demo``: the pipeline on the default robot and scene, as far as it is built."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Optional

from rich.table import Table

from .._core import IkError
from ..collision import CollisionChecker
from ..grasp import side_grasp_poses
from ..reach import ReachSettings
from ..robot import IkSettings, Robot
from ..scene import Scene
from ..task import TaskDecision, evaluate_task
from .common import SceneOption, SceneSeedOption, console, load_map, load_scene, run_seed
from .robot import robot_tables
from .task import print_decision

#: Headings of the side grasps tried at each pose.
SIDE_GRASP_HEADINGS = 16


def run_demo(seed: Optional[int] = SceneSeedOption, scene: Optional[Path] = SceneOption) -> None:
    """Run the pipeline on the embedded default robot and scene, as far as it is built."""
    loaded_scene = load_scene(scene)
    seed = run_seed(loaded_scene, seed)
    robot = loaded_scene.load_robot()
    for table in robot_tables(robot, seed):
        console.print(table)
    console.rule(f"reachability map (seed {seed})")
    start = time.perf_counter()
    reach_map = load_map(robot, ReachSettings(seed=seed))
    console.print(
        f"{reach_map.dims[0]}x{reach_map.dims[1]}x{reach_map.dims[2]} voxels of {reach_map.resolution} m, {reach_map.samples_per_arm:,} samples per arm "
        f"(ready in {time.perf_counter() - start:.2f} s); reachable voxels: left {reach_map.reachable_voxels('left'):,}, "
        f"right {reach_map.reachable_voxels('right'):,}, both {reach_map.both_reachable_voxels():,}"
    )
    console.rule(f"task: {loaded_scene.object.name} from the start to the goal (scene {loaded_scene.name})")
    decision = evaluate_task(reach_map, loaded_scene.start.matrix(), loaded_scene.goal.matrix())
    print_decision(decision, top=5)
    if decision.handover_pose is not None:
        console.rule("collision-free IK at the start, handover and goal (horizontal side grasps)")
        console.print(side_grasp_table(robot, loaded_scene, decision, IkSettings(random_seed=seed)))
    console.rule("pipeline")
    console.print(
        "[yellow]Built so far: robot model, kinematics, reachability map, task evaluation, handover pose selection, "
        "collision checking, analytic and numeric IK, collision-free IK, time parameterisation.[/] "
        "In the core but not yet wired into a plan: grasp sets and Algorithm 2, IK-BiRRT, the dual-arm pipeline. "
        "Not yet built: the plan output of this command, simulation."
    )


def side_grasp_table(robot: Robot, scene: Scene, decision: TaskDecision, ik_settings: IkSettings) -> Table:
    """Collision-free IK for side grasps of the object at the start (first arm), the handover
    (both arms) and the goal (second arm): the grasp stage's inputs, before grasp sampling exists.
    ``ik_settings`` carry the run's seed."""
    checker = CollisionChecker(robot, scene)
    first, second = ("left", "right") if decision.strategy == "handover_left_to_right" else ("right", "left")
    table = Table()
    for column in ("pose", "arm", f"side grasps with a collision-free IK (of {SIDE_GRASP_HEADINGS} headings)", "best manipulability"):
        table.add_column(column)
    handover = decision.handover_candidates[0].position
    for label, position, arm in (("start", scene.start.position, first), ("handover", handover, first), ("handover", handover, second), ("goal", scene.goal.position, second)):
        found = []
        for grasp in side_grasp_poses(position, SIDE_GRASP_HEADINGS):
            try:
                found.append(checker.ik(arm, grasp, max_solutions=1, settings=ik_settings)[0].manipulability)
            except IkError:
                pass
        table.add_row(label, arm, str(len(found)), f"{max(found):.4f}" if found else "-")
    return table
