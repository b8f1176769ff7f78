"""``twohands view``: a plan, or a scene before planning, in the browser (viser; docs/viewer.md)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Optional

import typer

from ..plan import Plan
from ..reach import ReachabilityMap
from ..robot import Robot
from .common import console

if TYPE_CHECKING:
    from ..viz import ViewerSettings

HostOption = typer.Option("127.0.0.1", "--host", help="Address to serve on (0.0.0.0: every interface).")
PortOption = typer.Option(None, "--port", "-p", help="Port (default: 8080, or the next free one after it).")
EnvironmentOption = typer.Option(
    True, "--environment-map/--no-environment-map", help="Image-based lighting; turn it off in a browser without a GPU (software WebGL), which prepares it slowly."
)


def serve(settings: "ViewerSettings", source: Path | Plan, robot: Optional[Robot] = None, reach_map: Optional[ReachabilityMap] = None) -> None:
    """Starts the viewer on a plan (or a plan or scene file), prints its URL and serves until Ctrl-C."""
    from ..viz import ViewedTask, start_viewer

    task = ViewedTask.from_plan(source, robot) if isinstance(source, Plan) else ViewedTask.load(source)
    viewer = start_viewer(task, settings, reach_map=reach_map)
    console.print(f"viewer at [bold]{viewer.url}[/] (Ctrl-C stops it)")
    viewer.wait()


def view_command(
    path: Path = typer.Argument(..., help="A plan (JSON, docs/plan-format.md) or a scene (YAML, docs/scene-format.md)."),
    host: str = HostOption,
    port: Optional[int] = PortOption,
    environment_map: bool = EnvironmentOption,
) -> None:
    """Show a plan (robot, scene, object, timeline, map, handover, grasps) or a scene in the browser."""
    serve(viewer_settings(host, port, environment_map), path)


def viewer_settings(host: str, port: Optional[int], environment_map: bool) -> "ViewerSettings":
    from ..viz import ViewerSettings

    return ViewerSettings(host=host, port=port, environment_map=environment_map)
