"""What a simulation found: the typed result, the pose errors against the goal, and the verdict in words."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np
from numpy.typing import NDArray

from .settings import VerdictSettings


@dataclass(frozen=True)
class ContactEvent:
    """A contact the plan did not expect, between two named things (links, obstacles, the object, the floor)."""

    first: str
    second: str
    t_first: float
    t_last: float
    #: Simulation steps with the contact.
    steps: int
    #: The deepest penetration [m] (0 for a touch).
    max_depth: float


@dataclass(frozen=True)
class Event:
    """Something that went wrong on the way, at time ``t``: ``kind`` is "dropped", "slipped" or "disturbed"."""

    kind: str
    t: float
    what: str


@dataclass(frozen=True)
class Recording:
    """The simulation's states at a frame rate, for renders: ``qpos`` (frames, nq) at ``time`` (frames,)."""

    time: NDArray[np.float64]
    qpos: NDArray[np.float64]


@dataclass(frozen=True)
class SimResult:
    """The outcome of a plan executed in MuJoCo."""

    #: The object ended within the tolerances of the goal (position and angle) and upright.
    arrived: bool
    #: Why not (or how close it came), in words.
    reason: str
    #: The object's final pose (4x4, world) and its errors against ``task.goal``: position [m], angle
    #: [deg] (up to the shape's symmetry: a cylinder's turn about its axis does not count), and the
    #: angle [deg] between its z axis and the goal's (upright: within the tolerance).
    final_pose: NDArray[np.float64]
    position_error: float
    angle_error_deg: float
    upright_error_deg: float
    upright: bool
    #: The largest arm-joint tracking error [rad], the joint and the time.
    max_tracking_error: float
    max_tracking_joint: str
    max_tracking_time: float
    #: The largest distance [m] of the object from its planned place in a holding hand (firm hold only).
    max_slip: float
    events: list[Event]
    unexpected_contacts: list[ContactEvent]
    #: Simulated seconds, wall seconds of the stepping, and their ratio (the real-time factor).
    sim_time: float
    wall_time: float
    real_time_factor: float
    recording: Optional[Recording] = field(default=None, repr=False)


def _angle_deg(rotation: NDArray[np.float64]) -> float:
    return float(np.degrees(np.arccos(np.clip((np.trace(rotation) - 1.0) / 2.0, -1.0, 1.0))))


#: The proper rotations that map a box onto itself (half turns about its axes).
BOX_SYMMETRIES = [np.diag(d) for d in ((1, 1, 1), (1, -1, -1), (-1, 1, -1), (-1, -1, 1))]


def pose_errors(pose: NDArray[np.float64], goal: NDArray[np.float64], shape: dict) -> tuple[float, float, float]:
    """(position error [m], angle error [deg] up to the shape's symmetry, z-axis error [deg])."""
    position = float(np.linalg.norm(pose[:3, 3] - goal[:3, 3]))
    axis = float(np.degrees(np.arccos(np.clip(pose[:3, 2] @ goal[:3, 2], -1.0, 1.0))))
    kind = shape["type"]
    if kind == "sphere":
        return position, 0.0, 0.0
    if kind in ("cylinder", "capsule"):
        return position, axis, axis
    relative = goal[:3, :3].T @ pose[:3, :3]
    if kind == "box":
        return position, min(_angle_deg(relative @ s) for s in BOX_SYMMETRIES), axis
    return position, _angle_deg(relative), axis


def verdict(position: float, angle: float, axis: float, events: list[Event], settings: VerdictSettings) -> tuple[bool, bool, str]:
    """(arrived, upright, reason)."""
    upright = axis <= settings.upright_tolerance_deg
    where = f"{position * 100:.1f} cm and {angle:.1f}° from the goal"
    arrived = position <= settings.position_tolerance and angle <= settings.angle_tolerance_deg and upright
    if arrived:
        return True, True, f"arrived: {where}, upright within {axis:.1f}°"
    failed = []
    if position > settings.position_tolerance:
        failed.append(f"position error {position * 100:.1f} cm > {settings.position_tolerance * 100:g} cm")
    if angle > settings.angle_tolerance_deg:
        failed.append(f"angle error {angle:.1f}° > {settings.angle_tolerance_deg:g}°")
    if not upright:
        failed.append(f"not upright: its axis {axis:.1f}° from the goal's")
    cause = f"; first {events[0].kind} at t = {events[0].t:.2f} s: {events[0].what}" if events else ""
    return False, upright, f"did not arrive ({', '.join(failed)}){cause}"
