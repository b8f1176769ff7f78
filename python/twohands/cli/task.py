"""``twohands task``: one arm, a handover or infeasible, for a start and a goal pose."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Optional

import typer
from rich.table import Table

from ..poses import parse_pose
from ..task import HandoverSettings, TaskDecision, evaluate_task
from .common import ResolutionOption, SamplesOption, SceneOption, SceneRobotOption, SceneSeedOption, console, load_map, load_scene, reach_settings, run_seed


def print_decision(decision: TaskDecision, top: int) -> None:
    """The strategy, the reason, and the ``top`` best handover candidates."""
    colour = "red" if decision.strategy == "infeasible" else "green"
    console.print(f"strategy: [bold {colour}]{decision.strategy}[/]")
    console.print(f"reason: {decision.reason}")
    if decision.handover_candidates:
        widened = f", widened from {decision.requested_vicinity:.3f} m" if decision.vicinity_widened else ""
        table = Table(title=f"handover candidates (criterion {decision.criterion}, within {decision.vicinity:.3f} m of the segment{widened}; {decision.candidates_in_vicinity} voxels)")
        for column in ("#", "position [m]", "quaternion (x, y, z, w)", "t", "dist [m]", "m left", "m right", "score"):
            table.add_column(column, justify="right")
        for i, c in enumerate(decision.handover_candidates[:top]):
            table.add_row(
                str(i + 1),
                "(" + ", ".join(f"{v:+.3f}" for v in c.position) + ")",
                "(" + ", ".join(f"{v:+.3f}" for v in c.orientation) + ")",
                f"{c.t:.3f}",
                f"{c.distance_to_segment:.3f}",
                f"{c.manipulability['left']:.4f}",
                f"{c.manipulability['right']:.4f}",
                f"{c.score:.4f}",
            )
        console.print(table)


def evaluate(
    start: Optional[str] = typer.Option(None, help="Start pose x,y,z[,qx,qy,qz,qw]; default: the scene's."),
    goal: Optional[str] = typer.Option(None, help="Goal pose x,y,z[,qx,qy,qz,qw]; default: the scene's."),
    scene: Optional[Path] = SceneOption,
    robot_name: Optional[str] = SceneRobotOption,
    criterion: str = typer.Option("average", help="Handover ranking: average (the paper's), max_min, product or midpoint."),
    vicinity: float = typer.Option(3.0, help="Candidates within this many voxels of the start–goal segment (widened when none)."),
    top: int = typer.Option(5, help="Handover candidates to show."),
    as_json: bool = typer.Option(False, "--json", help="Print the decision as JSON."),
    samples: Optional[int] = SamplesOption,
    resolution: Optional[float] = ResolutionOption,
    seed: Optional[int] = SceneSeedOption,
) -> None:
    """Decide one arm, a handover or infeasible for a start and goal pose, and rank handover poses."""
    loaded_scene = load_scene(scene, robot_name)
    robot = loaded_scene.load_robot()
    try:
        start_pose = loaded_scene.start.matrix() if start is None else parse_pose(start, "--start")
        goal_pose = loaded_scene.goal.matrix() if goal is None else parse_pose(goal, "--goal")
    except ValueError as error:
        raise typer.BadParameter(str(error)) from None
    reach_map = load_map(robot, reach_settings(resolution, samples, run_seed(loaded_scene, seed)))
    decision = evaluate_task(reach_map, start_pose, goal_pose, HandoverSettings(criterion=criterion, vicinity_voxels=vicinity, max_candidates=max(top, 1)))
    if as_json:
        print(json.dumps(decision.to_dict(), indent=2))
    else:
        print_decision(decision, top)
