"""``twohands robot``: a summary of the loaded robot; ``twohands robot init``: a proposed config from a URDF."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import numpy as np
import typer
from rich.table import Table

from ..robot import Arm, Robot
from ..robot_init import propose_config
from .common import ConfigOption, RobotOption, SeedOption, UrdfOption, console, load_robot, run_seed

#: Random configurations per arm behind the reach column.
REACH_SAMPLES = 20_000


def arm_reach(arm: Arm, seed: int, samples: int = REACH_SAMPLES) -> float:
    """Largest TCP distance from the arm's base over random configurations."""
    poses = arm.fk_batch(arm.random_configurations(samples, seed))
    return float(np.linalg.norm(poses[:, :3, 3] - arm.base_pose[:3, 3], axis=1).max())


def robot_tables(robot: Robot, seed: int) -> list[Table]:
    """The arms (with the reach sampled from ``seed``), then each arm's joints."""
    summary = Table(title=f"Robot {robot.name}  ({robot.urdf_path})", show_lines=False)
    for column in ("arm", "base link", "TCP link", "DOF", "reach [m]", "home TCP [m]", "home manipulability"):
        summary.add_column(column)
    for arm in robot.arms.values():
        tcp = arm.fk(arm.home)[:3, 3]
        summary.add_row(
            arm.name,
            arm.base_link,
            arm.tcp_link,
            str(arm.dof),
            f"{arm_reach(arm, seed):.3f}",
            "(" + ", ".join(f"{v:+.3f}" for v in tcp) + ")",
            f"{arm.manipulability(arm.home):.4f}",
        )
    tables = [summary]
    for arm in robot.arms.values():
        joints = Table(title=f"{arm.name} arm joints")
        for column in ("joint", "lower", "upper", "velocity", "effort", "acceleration", "home"):
            joints.add_column(column, justify="right" if column != "joint" else "left")
        acceleration = arm.acceleration_limits if arm.acceleration_limits is not None else [None] * arm.dof
        for i, name in enumerate(arm.joint_names):
            joints.add_row(
                name,
                f"{arm.lower[i]:+.3f}",
                f"{arm.upper[i]:+.3f}",
                f"{arm.velocity_limits[i]:.3f}",
                f"{arm.effort_limits[i]:.1f}",
                "-" if acceleration[i] is None else f"{acceleration[i]:.2f}",
                f"{arm.home[i]:+.3f}",
            )
        tables.append(joints)
    return tables


def show_robot(
    context: typer.Context,
    config: Optional[Path] = ConfigOption,
    urdf: Optional[Path] = UrdfOption,
    robot: Optional[str] = RobotOption,
    seed: Optional[int] = SeedOption,
) -> None:
    """Print a summary of the loaded robot: arms, joints, limits and reach (or run a subcommand: init)."""
    if context.invoked_subcommand is not None:
        return
    loaded = load_robot(config, urdf, robot)
    for table in robot_tables(loaded, run_seed(None, seed)):
        console.print(table)
    console.print(f"robot hash {loaded.hash[:16]}…  ({len(loaded.link_names)} links, {len(loaded.joint_names)} movable joints)")


def init_config(
    urdf: Path = typer.Argument(..., help="The robot's URDF.", exists=True, dir_okay=False),
    srdf: Optional[Path] = typer.Option(None, "--srdf", help="Its SRDF (MoveIt's): arm groups, end effectors, disabled pairs, named states.", exists=True, dir_okay=False),
    output: Optional[Path] = typer.Option(None, "--output", "-o", help="Write the config here (default: print it)."),
) -> None:
    """Propose a robot config for a URDF: the two arm chains, their TCPs, grippers and finger joints, commented where unsure."""
    text = propose_config(urdf, srdf, output)
    if output is None:
        typer.echo(text, nl=False)
        return
    output.write_text(text)
    console.print(f"config written to [bold]{output}[/]; check the lines marked GUESS, CHECK and NEEDED, then: twohands robot --config {output}")
