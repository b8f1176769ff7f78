"""The ``twohands`` command line (typer + rich): one module per command, registered here."""

from __future__ import annotations

import typer

from .._core import TwohandsError
from . import collision, demo, plan, reach, render, robot, simulate, task, view
from .common import console

app = typer.Typer(help="Bimanual handover planning for fixed dual-arm robots.", no_args_is_help=True, add_completion=False)
reach_app = typer.Typer(help="The reachability map R: build it, or draw it.", no_args_is_help=True)
app.add_typer(reach_app, name="reach")
robot_app = typer.Typer(help="The robot: its summary, or a proposed config (init).", invoke_without_command=True)
app.add_typer(robot_app, name="robot")
robot_app.callback()(robot.show_robot)
robot_app.command("init")(robot.init_config)
reach_app.command("build")(reach.build_map)
reach_app.command("show")(reach.show_map)
app.command("collision")(collision.report_collision_model)
app.command("task")(task.evaluate)
app.command("plan")(plan.plan_command)
app.command("demo")(demo.run_demo)
app.command("simulate")(simulate.simulate_command)
app.command("render")(render.render_command)
app.command("view")(view.view_command)


def main() -> None:
    """The console script: input errors are printed in one line, with exit status 2."""
    try:
        app()
    except (TwohandsError, FileNotFoundError, ValueError) as error:
        console.print(f"[red]error:[/] {error}")
        raise SystemExit(2) from None
