"""``twohands simulate``: a plan executed in MuJoCo, and whether the object arrived."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer
from rich.table import Table

from ..plan import Plan
from .common import console
from .render import BackendOption, HeightOption, SpeedOption, WidthOption, print_render, render_settings

ViewOption = typer.Option(False, "--view", help="Also render the simulation (to --video).")
VideoOption = typer.Option(Path("simulation.gif"), "--video", help="Where --view writes the simulation's animation (.gif, or .mp4 with ffmpeg).")
MjcfOption = typer.Option(None, "--mjcf", help="Also write the MuJoCo model (MJCF XML) here.")


def print_outcome(result) -> None:
    """The verdict first, then the figures and the contacts the plan did not expect."""
    colour = "green" if result.arrived else "red"
    console.print(f"[bold {colour}]{result.reason}[/]")
    table = Table(title="simulation")
    table.add_column("measure")
    table.add_column("value", justify="right")
    table.add_row("position error to the goal", f"{result.position_error * 100:.2f} cm")
    table.add_row("angle error to the goal", f"{result.angle_error_deg:.2f}°")
    table.add_row("axis against the goal's (upright)", f"{result.upright_error_deg:.2f}° ({'upright' if result.upright else 'not upright'})")
    table.add_row("largest tracking error", f"{result.max_tracking_error:.4f} rad ({result.max_tracking_joint} at {result.max_tracking_time:.2f} s)")
    table.add_row("largest slip in a hand", f"{result.max_slip * 100:.2f} cm")
    table.add_row("simulated / wall time", f"{result.sim_time:.2f} s / {result.wall_time:.2f} s (real-time factor {result.real_time_factor:.1f})")
    console.print(table)
    for event in result.events:
        console.print(f"[yellow]{event.kind}[/] at {event.t:.2f} s: {event.what}")
    if result.unexpected_contacts:
        contacts = Table(title="contacts the plan did not expect")
        for column in ("between", "and", "from [s]", "to [s]", "steps", "depth [mm]"):
            contacts.add_column(column)
        for c in result.unexpected_contacts:
            contacts.add_row(c.first, c.second, f"{c.t_first:.2f}", f"{c.t_last:.2f}", str(c.steps), f"{c.max_depth * 1000:.1f}")
        console.print(contacts)
    else:
        console.print("no contact the plan did not expect")


def simulate_and_print(plan: Plan, view: bool = False, video: Path = Path("simulation.gif"), render=None, mjcf: Optional[Path] = None):
    """Simulates the plan, prints the outcome, and renders it when ``view``."""
    from ..render import detect_backend, render_plan
    from ..render.output import check_output
    from ..sim import SimSettings, build_sim_model, run

    if view:
        check_output(video)
        detect_backend(render.backend)  # before mujoco's first import
    settings = SimSettings()
    with console.status("simulating"):
        sim = build_sim_model(plan, settings)
        result = run(plan, sim, settings, frame_rate=render.fps / render.speed if view else None)
    if mjcf is not None:
        mjcf.write_text(sim.xml)
        console.print(f"MJCF model written to [bold]{mjcf}[/]")
    print_outcome(result)
    if view:
        with console.status("rendering the simulation"):
            print_render(render_plan(plan, video, settings=render, recording=result.recording, sim=sim))
    return result


def simulate_command(
    plan: Path = typer.Argument(..., help="Plan file (twohands-plan/1 JSON)."),
    view: bool = ViewOption,
    video: Path = VideoOption,
    width: int = WidthOption,
    height: int = HeightOption,
    speed: float = SpeedOption,
    backend: str = BackendOption,
    mjcf: Optional[Path] = MjcfOption,
) -> None:
    """Execute a plan in MuJoCo: servos on the joints, the fingers closing on the object, and where it ends."""
    loaded = Plan.load(plan)
    if loaded.trajectory is None:
        raise typer.BadParameter(f"the plan is infeasible ({loaded.reason}): nothing to simulate", param_hint="PLAN")
    result = simulate_and_print(loaded, view, video, render_settings(width, height, 10.0, speed, None, None, None, None, backend), mjcf)
    if not result.arrived:
        raise typer.Exit(1)
