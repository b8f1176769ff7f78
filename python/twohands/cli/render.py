"""``twohands render``: a plan drawn headless, as a GIF/MP4 and PNG keyframes."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ..plan import Plan
from .common import console

AnimationOption = typer.Option(None, "--output", "-o", help="Animation file: .gif, or .mp4 (needs ffmpeg).")
FramesOption = typer.Option(None, "--frames", help="Folder for PNG keyframes: the start and the end of each of the plan's segments.")
WidthOption = typer.Option(640, "--width", help="Image width in pixels.")
HeightOption = typer.Option(480, "--height", help="Image height in pixels.")
FpsOption = typer.Option(10.0, "--fps", help="Animation frames per second.")
SpeedOption = typer.Option(1.0, "--speed", help="How many times faster than real time the animation plays.")
AzimuthOption = typer.Option(None, "--azimuth", help="Camera azimuth about world z [deg] (default 115: at the robot's right, a little in front).")
ElevationOption = typer.Option(None, "--elevation", help="Camera elevation [deg], negative looks down (default -35).")
DistanceOption = typer.Option(None, "--distance", help="Camera distance from the look-at point [m] (default: the robot, start and goal fit).")
LookatOption = typer.Option(None, "--lookat", help="Camera look-at point 'x,y,z' [m] (default: the middle of the robot, start and goal).")
QualityOption = typer.Option("fast", "--quality", help="fast, or best: shadows and antialiasing (MuJoCo's renderer; 5-8x slower without a GPU).")
BackendOption = typer.Option("auto", "--backend", help="auto (EGL, else OSMesa, else fallback), egl, osmesa or fallback (no GL).")


def render_settings(width: int, height: int, fps: float, speed: float, azimuth: Optional[float], elevation: Optional[float], distance: Optional[float], lookat: Optional[str], backend: str, quality: str = "fast"):
    from ..render import CameraSettings, RenderSettings

    camera: dict = {}
    if lookat is not None:
        try:
            values = tuple(float(v) for v in lookat.split(","))
        except ValueError:
            values = ()
        if len(values) != 3:
            raise typer.BadParameter(f"expected 'x,y,z' in metres, got {lookat!r}", param_hint="--lookat")
        camera["lookat"] = values
    for name, value in (("azimuth", azimuth), ("elevation", elevation), ("distance", distance)):
        if value is not None:
            camera[name] = value
    try:
        return RenderSettings(width=width, height=height, fps=fps, speed=speed, camera=CameraSettings(**camera), backend=backend, quality=quality)
    except ValueError as error:  # pydantic names the field and the value
        raise typer.BadParameter(str(error)) from None


def print_render(result) -> None:
    console.print(f"rendered {result.frames} frames with the [bold]{result.backend}[/] backend, {result.ms_per_frame:.0f} ms per frame")
    if result.animation is not None:
        console.print(f"animation written to [bold]{result.animation}[/]")
    if result.keyframes:
        console.print(f"{len(result.keyframes)} keyframes written to [bold]{result.keyframes[0].parent}[/]")


def render_command(
    plan: Path = typer.Argument(..., help="Plan file (twohands-plan/1 JSON)."),
    output: Optional[Path] = AnimationOption,
    frames: Optional[Path] = FramesOption,
    width: int = WidthOption,
    height: int = HeightOption,
    fps: float = FpsOption,
    speed: float = SpeedOption,
    azimuth: Optional[float] = AzimuthOption,
    elevation: Optional[float] = ElevationOption,
    distance: Optional[float] = DistanceOption,
    lookat: Optional[str] = LookatOption,
    backend: str = BackendOption,
    quality: str = QualityOption,
) -> None:
    """Render a plan headless: the robot, the obstacles and the object carried as the plan holds it."""
    from ..render import render_plan

    if output is None and frames is None:
        output = Path("plan.gif")
    settings = render_settings(width, height, fps, speed, azimuth, elevation, distance, lookat, backend, quality)
    loaded = Plan.load(plan)
    if loaded.trajectory is None:
        raise typer.BadParameter(f"the plan is infeasible ({loaded.reason}): nothing to render", param_hint="PLAN")
    with console.status("rendering"):
        result = render_plan(loaded, output, frames, settings)
    print_render(result)
