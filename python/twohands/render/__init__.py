"""Headless renders of a plan or of its simulation: GIF/MP4 animations and PNG keyframes.

MuJoCo's renderer where a GL backend works (EGL, OSMesa), else a fallback without GL (backend.py).
Needs the ``sim`` extra (mujoco, imageio; matplotlib for the fallback).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Optional

import numpy as np
from numpy.typing import NDArray

from .backend import BACKENDS, detect_backend, open_renderer
from .camera import CameraSettings, RenderSettings, framed
from .output import FfmpegMissing, check_output, write_animation, write_keyframes
from .states import plan_states

if TYPE_CHECKING:
    from ..plan import Plan
    from ..robot import Robot
    from ..sim import Recording, SimModel


@dataclass(frozen=True)
class RenderResult:
    backend: str
    #: The frames drawn (animation, then keyframes), and the mean time per frame [ms].
    frames: int
    ms_per_frame: float
    animation: Optional[Path] = None
    keyframes: list[Path] = field(default_factory=list)
    camera: Optional[CameraSettings] = None


def keyframe_times(plan: "Plan") -> tuple[list[float], list[str]]:
    """One frame at the start and one at the end of each of the plan's segments."""
    times, names = [plan.trajectory.time[0]], ["start"]
    for segment in plan.segments:
        times.append(segment.t_end)
        names.append(segment.name)
    return times, names


def render_frames(sim: "SimModel", states: NDArray[np.float64], camera: CameraSettings, settings: RenderSettings) -> tuple[list[NDArray[np.uint8]], str, float]:
    """(frames, backend, ms per frame) of the model at each row of ``states``."""
    renderer = open_renderer(sim, camera, settings.width, settings.height, settings.backend, settings.quality)
    try:
        begin = time.perf_counter()
        frames = [renderer.render(qpos) for qpos in states]
        elapsed = time.perf_counter() - begin
    finally:
        renderer.close()
    return frames, renderer.backend, 1000.0 * elapsed / max(1, len(frames))


def render_plan(
    plan: "Plan",
    output: Optional[Path] = None,
    frames_dir: Optional[Path] = None,
    settings: RenderSettings = RenderSettings(),
    robot: Optional["Robot"] = None,
    recording: Optional["Recording"] = None,
    sim: Optional["SimModel"] = None,
) -> RenderResult:
    """Renders ``plan`` kinematically (the held object following the hand as ``holds`` says) or,
    given ``recording`` (of :func:`twohands.sim.simulate` with ``sim`` its model), its simulation:
    an animation to ``output`` (.gif, or .mp4 with ffmpeg) and keyframes to ``frames_dir``."""
    from ..sim import SimSettings, build_sim_model

    if output is None and frames_dir is None:
        raise ValueError("render: give an output file, a frames folder or both")
    if output is not None:
        check_output(Path(output))
    detect_backend(settings.backend)  # before mujoco's first import, which fixes its GL backend
    sim = sim or build_sim_model(plan, SimSettings(), robot)
    camera = framed(settings.camera, plan)
    start, end = plan.trajectory.time[0], plan.trajectory.time[-1]
    drawn, elapsed, backend = 0, 0.0, detect_backend(settings.backend)
    animation, keyframes = None, []
    if output is not None:
        if recording is None:
            states = plan_states(plan, sim, np.linspace(start, end, max(2, int(round((end - start) * settings.fps / settings.speed)) + 1)))
        else:
            times = np.arange(recording.time[0], recording.time[-1] + 1e-9, settings.speed / settings.fps)
            states = recording.qpos[np.searchsorted(recording.time, times).clip(0, len(recording.time) - 1)]
        frames, backend, ms = render_frames(sim, states, camera, settings)
        animation = write_animation(frames, Path(output), settings.fps)
        drawn, elapsed = drawn + len(frames), elapsed + ms * len(frames)
    if frames_dir is not None:
        times, names = keyframe_times(plan)
        if recording is None:
            states = plan_states(plan, sim, np.asarray(times))
        else:
            states = recording.qpos[np.searchsorted(recording.time, times).clip(0, len(recording.time) - 1)]
        frames, backend, ms = render_frames(sim, states, camera, settings)
        keyframes = write_keyframes(frames, names, Path(frames_dir))
        drawn, elapsed = drawn + len(frames), elapsed + ms * len(frames)
    return RenderResult(backend, drawn, elapsed / max(1, drawn), animation, keyframes, camera)


__all__ = [
    "BACKENDS",
    "CameraSettings",
    "FfmpegMissing",
    "RenderResult",
    "RenderSettings",
    "detect_backend",
    "keyframe_times",
    "open_renderer",
    "plan_states",
    "render_frames",
    "render_plan",
]
