"""The plan file: what planning hands to everything downstream (viewer, simulation, a real robot).

Format ``twohands-plan/1``, documented in docs/plan-format.md. ``Plan.load`` validates a file
and ``plan.save`` writes one; nothing downstream of planning needs anything else.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Literal, Optional, Union

import numpy as np
from numpy.typing import NDArray
from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from .poses import matrix_to_quaternion, pose_matrix

FORMAT = "twohands-plan/1"


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Pose(_Strict):
    position: tuple[float, float, float]
    #: (x, y, z, w), unit norm.
    quaternion: tuple[float, float, float, float]

    @field_validator("quaternion")
    @classmethod
    def _unit(cls, value: tuple[float, float, float, float]) -> tuple[float, float, float, float]:
        norm = float(np.linalg.norm(value))
        if not np.isfinite(norm) or abs(norm - 1.0) > 1e-6:
            raise ValueError(f"must be a unit quaternion (x, y, z, w), got {list(value)} of norm {norm}")
        return value

    def matrix(self) -> NDArray[np.float64]:
        return pose_matrix(self.position, self.quaternion)

    @classmethod
    def from_matrix(cls, matrix: NDArray[np.float64]) -> "Pose":
        matrix = np.asarray(matrix, dtype=np.float64)
        return cls(position=tuple(float(v) for v in matrix[:3, 3]), quaternion=matrix_to_quaternion(matrix[:3, :3]))


class RobotRef(_Strict):
    name: str
    #: Absolute path of the URDF the plan was made for.
    urdf: str


class Task(_Strict):
    start: Pose
    goal: Pose


class ArmPair(_Strict):
    left: float
    right: float


class Handover(_Strict):
    pose: Pose
    #: Each arm's manipulability at the handover pose (from the reachability map).
    manipulability: ArmPair


class GraspUsed(_Strict):
    arm: Literal["left", "right"]
    #: "start": picked up there; "handover": taken over there.
    at: Literal["start", "handover"]
    tcp_in_object: Pose
    width: float
    pregrasp_distance: float
    retreat_distance: float
    #: The arm's manipulability where it takes the object and where it leaves it.
    manipulability: tuple[float, float]


class Trajectory(_Strict):
    #: Every actuated joint: both arms, then the finger joints.
    joint_names: list[str]
    time: list[float]
    position: list[list[float]]

    @model_validator(mode="after")
    def _consistent(self) -> "Trajectory":
        if len(self.position) != len(self.time):
            raise ValueError(f"position has {len(self.position)} rows, time {len(self.time)} values")
        for i, row in enumerate(self.position):
            if len(row) != len(self.joint_names):
                raise ValueError(f"position[{i}] has {len(row)} values, joint_names {len(self.joint_names)}")
        if any(b < a for a, b in zip(self.time, self.time[1:])):
            raise ValueError("time must not decrease")
        return self

    @property
    def duration(self) -> float:
        return self.time[-1] - self.time[0] if self.time else 0.0

    def positions(self) -> NDArray[np.float64]:
        return np.asarray(self.position, dtype=np.float64).reshape(len(self.time), len(self.joint_names))

    def at(self, t: Union[float, NDArray[np.float64]]) -> NDArray[np.float64]:
        """Joint positions at time(s) ``t``, linearly interpolated between samples."""
        times = np.asarray(self.time)
        positions = self.positions()
        t = np.atleast_1d(np.asarray(t, dtype=np.float64))
        out = np.column_stack([np.interp(t, times, positions[:, j]) for j in range(positions.shape[1])])
        return out[0] if out.shape[0] == 1 else out


class Hold(_Strict):
    arm: Literal["left", "right"]
    tcp_link: str
    t_start: float
    t_end: float
    #: The object's pose in ``tcp_link``'s frame while held: object pose = pose of tcp_link ∘
    #: object_in_tcp. (For a config with ``tip_link`` and ``tcp_offset``, tcp_link is the tip link.)
    object_in_tcp: Pose


class Segment(_Strict):
    #: What the motion does, e.g. "left: approach".
    name: str
    t_start: float
    t_end: float


class Timing(_Strict):
    total_s: float
    stages: dict[str, float]


class Plan(_Strict):
    format: Literal["twohands-plan/1"] = FORMAT
    robot: RobotRef
    #: The scene as loaded, in the schema of docs/scene-format.md (mesh paths absolute).
    scene: dict
    task: Task
    strategy: Literal["single_left", "single_right", "handover_left_to_right", "handover_right_to_left", "infeasible"]
    reason: str
    handover: Optional[Handover] = None
    grasps: list[GraspUsed] = Field(default_factory=list)
    #: None for an infeasible task.
    trajectory: Optional[Trajectory] = None
    holds: list[Hold] = Field(default_factory=list)
    #: The plan's motions in order, each arm's and gripper's, with their time spans.
    segments: list[Segment] = Field(default_factory=list)
    timing: Timing
    #: Rejected options: stage → reason → count.
    report: dict[str, dict[str, int]] = Field(default_factory=dict)

    @property
    def feasible(self) -> bool:
        return self.strategy != "infeasible"

    def save(self, path: Union[str, Path]) -> Path:
        path = Path(path)
        path.write_text(json.dumps(self.model_dump(mode="json"), indent=1) + "\n")
        return path

    @classmethod
    def load(cls, path: Union[str, Path]) -> "Plan":
        from .scene import SceneError

        path = Path(path)
        try:
            data = json.loads(path.read_text())
        except json.JSONDecodeError as error:
            raise SceneError(f"{path}: not JSON: {error}") from None
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            found = data.get("format") if isinstance(data, dict) else type(data).__name__
            raise SceneError(f"{path}: format: expected '{FORMAT}', got {found!r}")
        try:
            return cls.model_validate(data)
        except Exception as error:  # pydantic's ValidationError names the field
            raise SceneError(f"{path}: {error}") from None

    def holding(self, t: float) -> list[Hold]:
        """The holds in force at time ``t`` (two during the exchange)."""
        return [hold for hold in self.holds if hold.t_start <= t <= hold.t_end]
