"""Headless renders: images of the requested size with the robot where the camera puts it, on
MuJoCo's GL renderer (where EGL or OSMesa works) and on the fallback without GL."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest
from typer.testing import CliRunner

from twohands.cli import app
from twohands.plan import Plan
from twohands.render import RenderSettings, detect_backend, render_frames
from twohands.render.camera import framed, project
from twohands.render.output import FfmpegMissing, check_output
from twohands.render.states import plan_states
from twohands.sim.model import ARM_LINK, GRIPPER, ROBOT_BODY

# Not importorskip: importing mujoco here would fix its GL backend before the detection.
pytestmark = pytest.mark.skipif(importlib.util.find_spec("mujoco") is None or importlib.util.find_spec("imageio") is None, reason="needs the sim extra")

# Chosen now, while the tests are collected: mujoco fixes its GL backend when first imported.
GL_BACKEND = detect_backend()
BACKENDS = ["fallback"] + ([GL_BACKEND] if GL_BACKEND != "fallback" else [])
WIDTH, HEIGHT = 160, 120


@pytest.fixture(scope="module")
def sim(default_plan: Plan):
    from twohands.sim import build_sim_model

    return build_sim_model(default_plan)


def robot_mask(sim, state: np.ndarray, settings: RenderSettings, camera) -> np.ndarray:
    """The pixels where the robot is: the frame against the same frame with the robot hidden."""
    with_robot = render_frames(sim, state[None], camera, settings)[0][0]
    robot_geoms = np.isin(sim.geom_kind, (ARM_LINK, GRIPPER, ROBOT_BODY))
    saved = sim.model.geom_rgba.copy()
    sim.model.geom_rgba[robot_geoms, 3] = 0.0
    try:
        without = render_frames(sim, state[None], camera, settings)[0][0]
    finally:
        sim.model.geom_rgba[:] = saved
    return np.abs(with_robot.astype(int) - without.astype(int)).sum(axis=2) > 30, with_robot


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_frame_has_the_requested_size_and_the_robot_where_the_camera_sees_it(default_plan: Plan, sim, backend: str) -> None:
    import mujoco

    settings = RenderSettings(width=WIDTH, height=HEIGHT, backend=backend)
    camera = framed(settings.camera, default_plan)
    handover = next(s for s in default_plan.segments if s.name.endswith("close") and s.name.startswith("right"))
    state = plan_states(default_plan, sim, np.array([handover.t_end]))[0]
    mask, image = robot_mask(sim, state, settings, camera)
    assert image.shape == (HEIGHT, WIDTH, 3) and image.dtype == np.uint8
    assert image.std() > 10, "a blank frame"
    # The robot's bodies, projected by the same camera, bound its pixels.
    data = mujoco.MjData(sim.model)
    data.qpos[:] = state
    mujoco.mj_kinematics(sim.model, data)
    bodies = np.unique(sim.model.geom_bodyid[np.isin(sim.geom_kind, (ARM_LINK, GRIPPER, ROBOT_BODY))])
    pixels, _ = project(data.xpos[bodies], camera, WIDTH, HEIGHT)
    low, high = pixels.min(axis=0) - 0.12 * WIDTH, pixels.max(axis=0) + 0.12 * WIDTH
    rows, columns = np.nonzero(mask)
    assert mask.sum() > 0.03 * WIDTH * HEIGHT, f"{backend}: the robot covers {mask.sum()} pixels"
    inside = (columns >= low[0]) & (columns <= high[0]) & (rows >= low[1]) & (rows <= high[1])
    assert inside.mean() > 0.97, f"{backend}: robot pixels outside the projected robot ({low}, {high})"


def test_both_backends_frame_the_same_picture(default_plan: Plan, sim) -> None:
    if len(BACKENDS) < 2:
        pytest.skip("no GL backend here")
    settings = RenderSettings(width=WIDTH, height=HEIGHT)
    camera = framed(settings.camera, default_plan)
    state = plan_states(default_plan, sim, np.array([default_plan.trajectory.time[0]]))[0]
    masks = [robot_mask(sim, state, settings.model_copy(update={"backend": b}), camera)[0] for b in BACKENDS]
    overlap = (masks[0] & masks[1]).sum() / max(1, (masks[0] | masks[1]).sum())
    assert overlap > 0.6, f"the robot's pixels of the two backends overlap by {overlap:.0%}"


def test_the_render_command_writes_a_gif_and_a_keyframe_per_segment(default_plan: Plan, tmp_path, monkeypatch) -> None:
    import imageio.v3 as iio

    monkeypatch.setenv("COLUMNS", "200")
    path = tmp_path / "plan.json"
    default_plan.save(path)
    gif, frames = tmp_path / "plan.gif", tmp_path / "frames"
    result = CliRunner().invoke(app, ["render", str(path), "-o", str(gif), "--frames", str(frames), "--width", "96", "--height", "72", "--fps", "1", "--speed", "20"])
    assert result.exit_code == 0, result.output
    assert "backend" in result.output and str(gif) in result.output.replace("\n", "")
    animation = iio.imread(gif)
    assert animation.shape[1:3] == (72, 96) and animation.shape[0] >= 2
    keyframes = sorted(frames.glob("*.png"))
    assert len(keyframes) == len(default_plan.segments) + 1
    assert iio.imread(keyframes[0]).shape[:2] == (72, 96)


def test_mp4_without_ffmpeg_is_a_clear_error(default_plan: Plan, tmp_path, monkeypatch) -> None:
    monkeypatch.setattr("shutil.which", lambda name: None)
    with pytest.raises(FfmpegMissing, match="ffmpeg"):
        check_output(tmp_path / "out.mp4")
    with pytest.raises(ValueError, match="output"):
        check_output(tmp_path / "out.avi")
    # The commands refuse it before simulating or rendering anything.
    path = default_plan.save(tmp_path / "plan.json")
    for command in (["simulate", str(path), "--view", "--video"], ["render", str(path), "-o"]):
        result = CliRunner().invoke(app, [*command, str(tmp_path / "out.mp4")])
        assert isinstance(result.exception, FfmpegMissing) and "ffmpeg" in str(result.exception), result.output


def test_the_backend_can_be_forced(monkeypatch) -> None:
    monkeypatch.setenv("TWOHANDS_RENDER_BACKEND", "fallback")
    assert detect_backend() == "fallback"
    monkeypatch.setenv("TWOHANDS_RENDER_BACKEND", "vulkan")
    with pytest.raises(ValueError, match="TWOHANDS_RENDER_BACKEND"):
        detect_backend()
    with pytest.raises(ValueError, match="backend"):
        detect_backend("vulkan")


def test_without_a_working_gl_backend_the_fallback_is_used(monkeypatch) -> None:
    from twohands.render import backend

    tried = []
    monkeypatch.setattr(backend, "_gl_works", lambda name: tried.append(name) or False)
    monkeypatch.delenv("TWOHANDS_RENDER_BACKEND", raising=False)
    backend._detected.cache_clear()
    try:
        assert detect_backend() == "fallback"
        assert detect_backend("egl") == "fallback"
        assert tried and set(tried) <= set(backend.GL_BACKENDS)
    finally:
        backend._detected.cache_clear()
