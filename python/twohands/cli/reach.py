"""``twohands reach build`` and ``twohands reach show``: the reachability map R."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Optional

import typer
from rich.table import Table

from ..plots import write_reach_plots
from ..reach import ReachabilityMap
from .common import (
    ConfigOption,
    ResolutionOption,
    RobotOption,
    SamplesOption,
    SceneOption,
    SceneRobotOption,
    SceneSeedOption,
    SeedOption,
    UrdfOption,
    console,
    load_map,
    load_robot,
    load_scene,
    reach_settings,
    run_seed,
)


def build_map(
    samples: Optional[int] = SamplesOption,
    resolution: Optional[float] = ResolutionOption,
    seed: Optional[int] = SeedOption,
    config: Optional[Path] = ConfigOption,
    urdf: Optional[Path] = UrdfOption,
    robot_name: Optional[str] = RobotOption,
    check_convergence: bool = typer.Option(True, help="Also build with half the samples and report the change."),
) -> None:
    """Build the reachability map (and cache it), then summarise it."""
    robot = load_robot(config, urdf, robot_name)
    settings = reach_settings(resolution, samples, run_seed(None, seed))
    reach_map = ReachabilityMap.build(robot, settings, progress=True)
    path = reach_map.save(ReachabilityMap.cache_path(robot, settings))
    table = Table(title=f"Reachability map of {robot.name}")
    table.add_column("")
    table.add_column("value", justify="right")
    table.add_row("grid", f"{reach_map.dims[0]} x {reach_map.dims[1]} x {reach_map.dims[2]} voxels of {reach_map.resolution} m")
    table.add_row("samples per arm", f"{settings.samples:,} (seed {settings.seed})")
    for arm in ("left", "right"):
        table.add_row(f"voxels reachable by {arm}", f"{reach_map.reachable_voxels(arm):,}")
        table.add_row(f"samples left out ({arm}, filter: {reach_map.sample_filter})", f"{reach_map.rejected_samples(arm):,}")
    table.add_row("voxels reachable by both", f"{reach_map.both_reachable_voxels():,}")
    seconds = reach_map.build_seconds or 0.0
    table.add_row("build time", f"{seconds:.2f} s ({2 * settings.samples / max(seconds, 1e-9) / 1e6:.2f} M samples/s)")
    if check_convergence:
        half = ReachabilityMap.build(robot, replace(settings, samples=max(1, settings.samples // 2)), progress=False)
        for arm in ("left", "right"):
            table.add_row(f"convergence ({arm}): voxels changed from N/2 to N", f"{100 * reach_map.reachability_change(half, arm):.2f} %")
    table.add_row("cached at", str(path))
    console.print(table)


def show_map(
    out: Path = typer.Option(..., "--out", "-o", help="Folder for the PNG files."),
    samples: Optional[int] = SamplesOption,
    resolution: Optional[float] = ResolutionOption,
    seed: Optional[int] = SceneSeedOption,
    scene: Optional[Path] = SceneOption,
    robot_name: Optional[str] = SceneRobotOption,
) -> None:
    """Write PNG slices and projections of the map, with the robot and the scene drawn in."""
    loaded_scene = load_scene(scene, robot_name)
    robot = loaded_scene.load_robot()
    reach_map = load_map(robot, reach_settings(resolution, samples, run_seed(loaded_scene, seed)))
    for path in write_reach_plots(reach_map, robot, out, loaded_scene):
        console.print(f"wrote {path}")
