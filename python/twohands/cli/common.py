"""What the commands share: the console, the options, and loading the robot, the scene and the map."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer
from rich.console import Console

from ..reach import DEFAULT_SEED, ReachabilityMap, ReachSettings
from ..robot import DEFAULT_ROBOT, Robot, shipped_robots
from ..scene import Scene

console = Console()

ConfigOption = typer.Option(None, "--config", "-c", help="Robot config (YAML); default: the shipped dual LWA 4D robot.")
RobotOption = typer.Option(None, "--robot", help=f"A shipped robot by name ({', '.join(shipped_robots())}); default {DEFAULT_ROBOT}.")
#: For the commands with a scene: the robot replaces the scene's, and without a scene picks the robot's own.
SceneRobotOption = typer.Option(None, "--robot", help=f"A shipped robot ({', '.join(shipped_robots())}) in place of the scene's; without --scene, the robot's shipped scene.")
UrdfOption = typer.Option(None, "--urdf", help="URDF file; default: the config's 'urdf' key.")
ResolutionOption = typer.Option(None, "--resolution", "-r", help="Voxel edge in metres (default 0.03).")
SamplesOption = typer.Option(None, "--samples", "-n", help="Random configurations per arm (default 4,000,000).")
SceneOption = typer.Option(None, "--scene", "-s", help="Scene file (YAML); default: the shipped Fig. 1 scene.")
#: For the commands without a scene.
SeedOption = typer.Option(None, "--seed", help=f"Seed of every random process of the run (default {DEFAULT_SEED}).")
#: For the commands with a scene.
SceneSeedOption = typer.Option(None, "--seed", help="Seed of every random process of the run (default: the scene's planner.seed).")


def load_robot(config: Optional[Path], urdf: Optional[Path], robot: Optional[str] = None) -> Robot:
    if robot is not None:
        if config is not None or urdf is not None:
            raise typer.BadParameter("give either --robot (a shipped robot) or --config (with --urdf), not both", param_hint="--robot")
        return Robot.shipped(robot)
    if config is None:
        if urdf is not None:
            raise typer.BadParameter("--urdf needs --config, which names the two arms", param_hint="--urdf")
        return Robot.default()
    if urdf is None:
        return Robot.from_config(config)
    return Robot.from_urdf(urdf, config)


def load_scene(scene: Optional[Path], robot: Optional[str] = None) -> Scene:
    """The scene file, else the shipped scene of ``robot`` (else the default scene); on ``robot``."""
    if scene is None:
        return Scene.default() if robot is None else Scene.for_robot(robot)
    loaded = Scene.from_yaml(scene)
    return loaded if robot is None else loaded.with_robot(robot)


def run_seed(scene: Optional[Scene], seed: Optional[int]) -> int:
    """The seed of every random process of a run: ``--seed``, else the scene's ``planner.seed``."""
    if seed is not None:
        if seed < 0:
            raise typer.BadParameter(f"must be non-negative, got {seed}", param_hint="--seed")
        return seed
    return DEFAULT_SEED if scene is None else scene.planner.seed


def reach_settings(resolution: Optional[float], samples: Optional[int], seed: int) -> ReachSettings:
    defaults = ReachSettings()
    try:
        return ReachSettings(defaults.resolution if resolution is None else resolution, defaults.samples if samples is None else samples, seed)
    except ValueError as error:
        raise typer.BadParameter(str(error)) from None


def load_map(robot: Robot, settings: ReachSettings) -> ReachabilityMap:
    """The map from the cache, else built (with a progress bar) and cached."""
    return ReachabilityMap.for_robot(robot, settings, progress=True, log=lambda message: console.print(f"[yellow]{message}[/]"))
