"""The camera of a render: MuJoCo's free camera (look-at point, distance, azimuth, elevation), shared
by both backends so that they frame the same picture."""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal, Optional

import numpy as np
from numpy.typing import NDArray
from pydantic import BaseModel, ConfigDict, Field, PositiveFloat, PositiveInt

if TYPE_CHECKING:
    from ..plan import Plan

#: Where the robot's chest is on the default robot (the torso's top) [m]: the default view includes it.
ROBOT_CENTRE = (0.0, 0.0, 0.9)


class CameraSettings(BaseModel):
    """A free camera. ``lookat`` and ``distance`` left out frame the robot, the start and the goal."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    lookat: Optional[tuple[float, float, float]] = None
    distance: Optional[PositiveFloat] = None
    #: Degrees about world z from +x (180: in front of a robot facing +x), and above the horizon
    #: (negative: looking down), as MuJoCo's free camera.
    azimuth: float = 115.0
    elevation: float = Field(-35.0, ge=-89.0, le=89.0)
    #: Vertical field of view [deg].
    fovy: float = Field(45.0, gt=1.0, lt=170.0)


class RenderSettings(BaseModel):
    """The picture: size, frame rate of animations, camera and backend."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    width: PositiveInt = 640
    height: PositiveInt = 480
    #: Frames per second of an animation, and how many times faster than real time it plays.
    fps: PositiveFloat = 10.0
    speed: PositiveFloat = 1.0
    camera: CameraSettings = CameraSettings()
    #: MuJoCo's renderer only: "fast" (no shadows, no multisampling: about 60 ms per 640x480 frame
    #: on a CPU through Mesa) or "best" (the key light's shadows, 4x multisampling: 5 to 8 times slower).
    quality: Literal["fast", "best"] = "fast"
    #: "auto": MuJoCo's renderer on EGL, else OSMesa, else the fallback that needs no GL
    #: (the environment variable TWOHANDS_RENDER_BACKEND overrides "auto").
    backend: Literal["auto", "egl", "osmesa", "fallback"] = "auto"


def framed(camera: CameraSettings, plan: "Plan") -> CameraSettings:
    """``camera`` with its look-at point and distance filled in: the middle of the robot, the start
    and the goal, from far enough that all of them fit."""
    points = np.array([ROBOT_CENTRE, plan.task.start.position, plan.task.goal.position])
    lookat = camera.lookat or tuple(float(v) for v in (points.min(axis=0) + points.max(axis=0)) / 2)
    if camera.distance is not None:
        return camera.model_copy(update={"lookat": lookat})
    radius = float(np.max(np.linalg.norm(points - np.asarray(lookat), axis=1))) + 0.3
    distance = radius / np.tan(np.radians(camera.fovy) / 2)
    return camera.model_copy(update={"lookat": lookat, "distance": float(distance)})


def camera_frame(camera: CameraSettings) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """(position, forward, up, right) in the world, as MuJoCo places its free camera."""
    azimuth, elevation = np.radians(camera.azimuth), np.radians(camera.elevation)
    forward = np.array([np.cos(elevation) * np.cos(azimuth), np.cos(elevation) * np.sin(azimuth), np.sin(elevation)])
    up = np.array([-np.sin(elevation) * np.cos(azimuth), -np.sin(elevation) * np.sin(azimuth), np.cos(elevation)])
    position = np.asarray(camera.lookat, dtype=np.float64) - camera.distance * forward
    return position, forward, up, np.cross(forward, up)


def project(points: NDArray[np.float64], camera: CameraSettings, width: int, height: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Pixel coordinates (..., 2) (x right, y down) and depths (...) of world points (..., 3)."""
    position, forward, up, right = camera_frame(camera)
    relative = points - position
    depth = relative @ forward
    scale = 1.0 / np.tan(np.radians(camera.fovy) / 2)
    safe = np.where(depth > 1e-6, depth, 1e-6)
    x = (relative @ right) / safe * scale * height / width
    y = (relative @ up) / safe * scale
    pixels = np.stack([(x + 1.0) * width / 2, (1.0 - y) * height / 2], axis=-1)
    return pixels, depth
