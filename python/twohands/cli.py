"""The ``twohands`` command line."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Optional

import numpy as np
import typer
from rich.console import Console
from rich.table import Table

from .robot import Arm, Robot

app = typer.Typer(help="Bimanual handover planning for fixed dual-arm robots.", no_args_is_help=True, add_completion=False)
console = Console()

ConfigOption = typer.Option(None, "--config", "-c", help="Robot config (YAML); default: the shipped dual LWA 4D robot.")
UrdfOption = typer.Option(None, "--urdf", help="URDF file; default: the config's 'urdf' key.")


def load_robot(config: Optional[Path], urdf: Optional[Path]) -> Robot:
    if config is None:
        if urdf is not None:
            raise typer.BadParameter("--urdf needs --config, which names the two arms", param_hint="--urdf")
        return Robot.default()
    if urdf is None:
        return Robot.from_config(config)
    return Robot.from_urdf(urdf, config)


def arm_reach(arm: Arm, samples: int = 20000, seed: int = 0) -> float:
    """Largest TCP distance from the arm's base over random configurations."""
    poses = arm.fk_batch(arm.random_configurations(samples, seed))
    return float(np.linalg.norm(poses[:, :3, 3] - arm.base_pose[:3, 3], axis=1).max())


def robot_tables(robot: Robot) -> list[Table]:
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
            f"{arm_reach(arm):.3f}",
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


@app.command()
def robot(config: Optional[Path] = ConfigOption, urdf: Optional[Path] = UrdfOption) -> None:
    """Print a summary of the loaded robot: arms, joints, limits and reach."""
    loaded = load_robot(config, urdf)
    for table in robot_tables(loaded):
        console.print(table)
    console.print(f"robot hash {loaded.hash[:16]}…  ({len(loaded.link_names)} links, {len(loaded.joint_names)} movable joints)")


@app.command()
def demo(samples: int = typer.Option(200_000, help="Configurations per arm for the kinematics run."), seed: int = 0) -> None:
    """Run the pipeline on the embedded default robot and scene, as far as it is built."""
    loaded = Robot.default()
    for table in robot_tables(loaded):
        console.print(table)
    console.rule("kinematics")
    for arm in loaded.arms.values():
        configurations = arm.random_configurations(samples, seed)
        start = time.perf_counter()
        values = arm.manipulability_batch(configurations)
        elapsed = time.perf_counter() - start
        console.print(
            f"{arm.name}: FK + Jacobian + manipulability of {samples:,} random configurations in {elapsed * 1e3:.1f} ms "
            f"({samples / elapsed / 1e6:.2f} M/s); manipulability mean {values.mean():.4f}, max {values.max():.4f}"
        )
    console.rule("pipeline")
    console.print(
        "[yellow]Built so far: robot model, kinematics.[/] Not yet built: reachability map, task evaluation, "
        "handover pose, grasps, collision-free IK, IK-BiRRT paths, simulation."
    )


def main() -> None:
    from ._core import TwohandsError

    try:
        app()
    except (TwohandsError, FileNotFoundError) as error:
        console.print(f"[red]error:[/] {error}")
        raise SystemExit(2) from None


if __name__ == "__main__":
    main()
