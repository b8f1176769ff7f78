"""``twohands demo``: the paper's Fig. 1 task planned on the default robot and scene, written as a plan."""

from __future__ import annotations

import importlib.util
import time
from pathlib import Path
from typing import Optional

import typer

from ..reach import ReachSettings
from ..task import evaluate_task
from .common import SceneOption, SceneRobotOption, SceneSeedOption, console, load_map, load_scene, run_seed
from .plan import OutputOption, plan_and_write
from .robot import robot_tables
from .simulate import simulate_and_print
from .task import print_decision
from .view import EnvironmentOption, HostOption, PortOption, serve, viewer_settings

SimulateOption = typer.Option(True, "--simulate/--no-simulate", help="End by executing the plan in MuJoCo (needs the sim extra).")


def run_demo(
    seed: Optional[int] = SceneSeedOption,
    scene: Optional[Path] = SceneOption,
    output: Path = OutputOption,
    simulate: bool = SimulateOption,
    view: bool = typer.Option(False, "--view", help="Then show the plan in the browser (docs/viewer.md)."),
    host: str = HostOption,
    port: Optional[int] = PortOption,
    environment_map: bool = EnvironmentOption,
    robot_name: Optional[str] = SceneRobotOption,
) -> None:
    """Plan the default scene (the paper's Fig. 1: a bottle from a table to a cart), or a shipped robot's scene, write plan.json and simulate it; --view shows it."""
    loaded_scene = load_scene(scene, robot_name)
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
    console.rule(f"task evaluation from the map: {loaded_scene.object.name} from the start to the goal (scene {loaded_scene.name})")
    print_decision(evaluate_task(reach_map, loaded_scene.start.matrix(), loaded_scene.goal.matrix()), top=5)
    console.rule("plan: grasps (Algorithms 1 and 2), IK-BiRRT paths, timing")
    result = plan_and_write(loaded_scene, seed, output, robot=robot, reach_map=reach_map)
    if simulate and result.feasible:
        console.rule("simulation: the plan executed in MuJoCo")
        if importlib.util.find_spec("mujoco") is None:
            console.print("[yellow]simulation skipped: mujoco is not installed (the sim extra: uv sync --extra sim)[/]")
        else:
            simulate_and_print(result)
    if view:
        console.rule("viewer")
        serve(viewer_settings(host, port, environment_map), result, robot=robot, reach_map=reach_map)
