"""Which renderer draws the frames: MuJoCo's (OpenGL through EGL or OSMesa, headless) where a GL
backend works, else the fallback that needs no GL (fallback.py).

MuJoCo picks its GL backend from ``MUJOCO_GL`` when it is first imported, so the choice is made
before that: each candidate is tried in a child process (a broken GL driver may crash rather than
raise), and the first that renders is set in ``MUJOCO_GL``. ``TWOHANDS_RENDER_BACKEND`` (``egl``,
``osmesa``, ``fallback``) forces one.
"""

from __future__ import annotations

import os
import subprocess
import sys
from functools import lru_cache
from typing import TYPE_CHECKING, Protocol

import numpy as np
from numpy.typing import NDArray

from ..sim.model import COLLISION_GROUP
from .camera import CameraSettings

if TYPE_CHECKING:
    from ..sim.model import SimModel

ENVIRONMENT = "TWOHANDS_RENDER_BACKEND"
GL_BACKENDS = ("egl", "osmesa")
BACKENDS = GL_BACKENDS + ("fallback",)
PROBE = (
    "import mujoco\n"
    "m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><geom size=\".1\"/></worldbody></mujoco>')\n"
    "r = mujoco.Renderer(m, 16, 16)\n"
    "d = mujoco.MjData(m)\n"
    "mujoco.mj_forward(m, d)\n"
    "r.update_scene(d)\n"
    "r.render()\n"
    "r.close()\n"
)
PROBE_TIMEOUT_S = 60


class FrameRenderer(Protocol):
    #: "egl", "osmesa" or "fallback".
    backend: str

    def render(self, qpos: NDArray[np.float64]) -> NDArray[np.uint8]:
        """An RGB image (height, width, 3) of the model at ``qpos``."""

    def close(self) -> None: ...


def _gl_works(backend: str) -> bool:
    environment = {**os.environ, "MUJOCO_GL": backend, "PYOPENGL_PLATFORM": backend}
    try:
        probe = subprocess.run([sys.executable, "-c", PROBE], env=environment, capture_output=True, timeout=PROBE_TIMEOUT_S)
    except (OSError, subprocess.TimeoutExpired):
        return False
    return probe.returncode == 0


def detect_backend(requested: str = "auto") -> str:
    """The backend to use: ``requested`` unless "auto"; then ``TWOHANDS_RENDER_BACKEND``; then the
    first GL backend that renders (tried in a child process), else "fallback". Once mujoco is
    imported its GL backend is fixed: then only that one (``MUJOCO_GL``) is tried."""
    choice = requested if requested != "auto" else (os.environ.get(ENVIRONMENT, "").strip().lower() or "auto")
    if choice not in ("auto",) + BACKENDS:
        where = "backend" if requested != "auto" else ENVIRONMENT
        raise ValueError(f"{where}: expected one of {['auto', *BACKENDS]}, got {choice!r}")
    return _detected(choice)


@lru_cache(maxsize=None)
def _detected(choice: str) -> str:
    if choice == "fallback":
        return "fallback"
    current = os.environ.get("MUJOCO_GL", "").strip().lower()
    if "mujoco" in sys.modules:
        # mujoco has taken its GL backend already (MUJOCO_GL at its import; unset: GLFW, which needs a display).
        candidates = (current,) if current in GL_BACKENDS and choice in ("auto", current) else ()
    elif choice != "auto":
        candidates = (choice,)
    else:
        candidates = (current,) if current in GL_BACKENDS else GL_BACKENDS
    for candidate in candidates:
        if _gl_works(candidate):
            os.environ["MUJOCO_GL"] = candidate
            os.environ.setdefault("PYOPENGL_PLATFORM", candidate)
            return candidate
    return "fallback"


class MujocoFrameRenderer:
    """MuJoCo's own renderer (shadows, lights, the floor's texture), off screen."""

    def __init__(self, sim: "SimModel", camera: CameraSettings, width: int, height: int, backend: str, quality: str = "fast") -> None:
        import mujoco

        self.backend = backend
        self.sim = sim
        best = quality == "best"
        # Shadows and multisampling cost most of a frame in software GL; they are set before the context is made.
        sim.model.vis.quality.offsamples = 4 if best else 0
        sim.model.vis.quality.shadowsize = 2048
        sim.model.light_castshadow[:] = False
        if best:
            sim.model.light_castshadow[sim.model.light("key").id] = True
        self.data = mujoco.MjData(sim.model)
        self.renderer = mujoco.Renderer(sim.model, height=height, width=width)
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.camera.lookat[:] = camera.lookat
        self.camera.distance = camera.distance
        self.camera.azimuth = camera.azimuth
        self.camera.elevation = camera.elevation
        self.options = mujoco.MjvOption()
        self.options.geomgroup[COLLISION_GROUP] = 0
        sim.model.vis.global_.fovy = camera.fovy

    def render(self, qpos: NDArray[np.float64]) -> NDArray[np.uint8]:
        import mujoco

        self.data.qpos[:] = qpos
        mujoco.mj_kinematics(self.sim.model, self.data)
        self.renderer.update_scene(self.data, camera=self.camera, scene_option=self.options)
        return self.renderer.render().copy()

    def close(self) -> None:
        self.renderer.close()


def open_renderer(sim: "SimModel", camera: CameraSettings, width: int, height: int, backend: str = "auto", quality: str = "fast") -> FrameRenderer:
    """A renderer of ``sim``'s model on the detected (or requested) backend; close it when done."""
    chosen = detect_backend(backend)
    if chosen == "fallback":
        from .fallback import PainterRenderer

        return PainterRenderer(sim, camera, width, height)
    return MujocoFrameRenderer(sim, camera, width, height, chosen, quality)
