"""``twohands collision``: the collision model's spheres, errors and allowed-collision matrix."""

from __future__ import annotations

import time
from collections import Counter
from pathlib import Path
from typing import Optional

import typer
from rich.table import Table

from ..collision import CollisionChecker
from ..plots import write_sphere_model_plot
from .common import ConfigOption, RobotOption, UrdfOption, console, load_robot


def report_collision_model(
    config: Optional[Path] = ConfigOption,
    urdf: Optional[Path] = UrdfOption,
    robot_name: Optional[str] = RobotOption,
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="Also write spheres.png, the sphere model at home."),
    srdf: Optional[Path] = typer.Option(None, help="SRDF whose disable_collisions pairs are added to the ACM."),
) -> None:
    """Build (or load) the collision model and report its spheres, errors and allowed-collision matrix."""
    robot = load_robot(config, urdf, robot_name)
    start = time.perf_counter()
    checker = CollisionChecker(robot, srdf=srdf)
    table = Table(title=f"Collision model of {robot.name} ({checker.sphere_count} spheres, ready in {time.perf_counter() - start:.2f} s)")
    for column in ("link", "moves", "gripper", "spheres", "over-approximation [mm]"):
        table.add_column(column, justify="left" if column == "link" else "right")
    for body in checker.sphere_report():
        table.add_row(body.name, "yes" if body.moving else "static", "yes" if body.gripper else "", str(body.spheres), f"{1000 * body.max_error:.1f}" if body.moving else "exact")
    console.print(table)
    reasons = Counter(checker.allowed_pairs().values())
    console.print("pairs never checked: " + ", ".join(f"{count} {reason}" for reason, count in sorted(reasons.items())))
    home = checker.configuration(robot.arms["left"].home, robot.arms["right"].home)
    hits = checker.collisions(home, "exact")
    distance, pair = checker.min_distance(home)
    console.print(f"home configuration: {'collides: ' + str(hits) if hits else 'collision-free'}; closest pair {pair} at {1000 * distance:.1f} mm")
    if out is not None:
        console.print(f"wrote {write_sphere_model_plot(checker, home, out / 'spheres.png')}")
