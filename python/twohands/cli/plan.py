"""``twohands plan``: a scene's task planned end to end, written as a plan file."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer
from rich.table import Table

from ..collision import CollisionChecker
from ..plan import Plan
from ..planner import plan_task
from ..reach import ReachabilityMap, ReachSettings
from ..robot import Robot
from ..scene import Scene
from .common import SceneRobotOption, SceneSeedOption, console, load_map, load_scene, run_seed

OutputOption = typer.Option(Path("plan.json"), "--output", "-o", help="Where to write the plan (twohands-plan/1 JSON).")


def _position(values: tuple[float, ...]) -> str:
    return "(" + ", ".join(f"{v:+.3f}" for v in values) + ")"


def print_plan(plan: Plan) -> None:
    """The summary a user reads first: strategy, handover, grasps, time per stage, duration."""
    colour = "red" if not plan.feasible else "green"
    console.print(f"strategy: [bold {colour}]{plan.strategy}[/]")
    console.print(f"reason: {plan.reason}")
    if plan.handover is not None:
        m = plan.handover.manipulability
        console.print(
            f"handover pose: position {_position(plan.handover.pose.position)}, quaternion {_position(plan.handover.pose.quaternion)}; "
            f"manipulability left {m.left:.4f}, right {m.right:.4f}"
        )
    if plan.grasps:
        table = Table(title="grasps")
        for column in ("arm", "taken at", "TCP in object [m]", "width [m]", "manipulability (take, leave)"):
            table.add_column(column)
        for g in plan.grasps:
            table.add_row(g.arm, g.at, _position(g.tcp_in_object.position), f"{g.width:.3f}", f"{g.manipulability[0]:.4f}, {g.manipulability[1]:.4f}")
        console.print(table)
    stages = Table(title=f"planning time: {plan.timing.total_s * 1000:.1f} ms")
    stages.add_column("stage")
    stages.add_column("ms", justify="right")
    for name, seconds in plan.timing.stages.items():
        stages.add_row(name, f"{seconds * 1000:.1f}")
    console.print(stages)
    if plan.trajectory is not None:
        console.print(f"trajectory: {plan.trajectory.duration:.2f} s, {len(plan.trajectory.time)} samples of {len(plan.trajectory.joint_names)} joints, {len(plan.segments)} motions")
    if plan.report:
        report = Table(title="rejected options")
        for column in ("stage", "reason", "count"):
            report.add_column(column)
        for stage, reasons in plan.report.items():
            for reason, count in reasons.items():
                report.add_row(stage, reason, str(count))
        console.print(report)


def plan_and_write(scene: Scene, seed: int, output: Path, robot: Optional[Robot] = None, reach_map: Optional[ReachabilityMap] = None) -> Plan:
    """Plans the scene (the map from the cache, else built with a progress bar), prints the summary and writes the plan."""
    robot = robot or scene.load_robot()
    reach_map = reach_map or load_map(robot, ReachSettings(seed=seed))
    with console.status("planning"):
        result = plan_task(scene, seed=seed, robot=robot, checker=CollisionChecker(robot, scene), reach_map=reach_map)
    print_plan(result)
    path = result.save(output)
    console.print(f"plan written to [bold]{path}[/]")
    return result


def plan_command(
    scene: Path = typer.Argument(..., help="Scene file (YAML, docs/scene-format.md)."),
    output: Path = OutputOption,
    seed: Optional[int] = SceneSeedOption,
    robot_name: Optional[str] = SceneRobotOption,
) -> None:
    """Plan a scene's task: one arm or a handover, grasps, collision-free paths and their timing."""
    loaded = load_scene(scene, robot_name)
    result = plan_and_write(loaded, run_seed(loaded, seed), output)
    if not result.feasible:
        raise typer.Exit(1)
