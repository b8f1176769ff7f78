"""Scenes: the robot, obstacles, the manipulated object, start and goal. Format: docs/scene-format.md."""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path
from typing import Annotated, Literal, Optional, Union

import numpy as np
import yaml
from numpy.typing import NDArray
from pydantic import BaseModel, ConfigDict, Field, PositiveFloat, ValidationError, field_validator, model_validator

from ._core import TwohandsError
from .poses import normalized_quaternion, pose_matrix
from .robot import Robot

DEFAULT_SCENE = "fig1_bottle_to_cart"
#: The shipped scene each shipped robot is demonstrated on (``twohands demo --robot NAME``).
ROBOT_SCENES = {"dual_lwa4d": DEFAULT_SCENE, "baxter": "baxter_box_handover", "pr2": "pr2_box_handover"}


class SceneError(TwohandsError):
    """A scene file that cannot be used; the message names the field and the value."""


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Pose(_Strict):
    position: tuple[float, float, float]
    #: Quaternion (x, y, z, w); normalised with a warning when its norm is close to 1.
    orientation: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)

    @field_validator("position")
    @classmethod
    def _finite(cls, value: tuple[float, float, float]) -> tuple[float, float, float]:
        if not all(np.isfinite(value)):
            raise ValueError(f"must be finite, got {list(value)}")
        return value

    @field_validator("orientation")
    @classmethod
    def _unit(cls, value: tuple[float, float, float, float]) -> tuple[float, float, float, float]:
        return normalized_quaternion(value, "orientation")

    def matrix(self) -> NDArray[np.float64]:
        return pose_matrix(self.position, self.orientation)


class Box(_Strict):
    type: Literal["box"]
    size: tuple[PositiveFloat, PositiveFloat, PositiveFloat]


class Cylinder(_Strict):
    type: Literal["cylinder"]
    radius: PositiveFloat
    #: Along the shape's z axis, centred on its origin.
    length: PositiveFloat


class Capsule(_Strict):
    type: Literal["capsule"]
    radius: PositiveFloat
    length: PositiveFloat


class Sphere(_Strict):
    type: Literal["sphere"]
    radius: PositiveFloat


class Mesh(_Strict):
    type: Literal["mesh"]
    #: Relative to the scene file.
    path: str
    #: Per axis, nonzero: a negative factor mirrors the mesh.
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)

    @field_validator("scale")
    @classmethod
    def _nonzero(cls, value: tuple[float, float, float]) -> tuple[float, float, float]:
        if not all(np.isfinite(value)) or any(v == 0 for v in value):
            raise ValueError(f"must be nonzero and finite per axis, got {list(value)}")
        return value


Shape = Annotated[Union[Box, Cylinder, Capsule, Sphere, Mesh], Field(discriminator="type")]


class Obstacle(_Strict):
    name: str
    shape: Shape
    pose: Pose


class SceneObject(_Strict):
    name: str = "object"
    shape: Shape


class RobotSource(_Strict):
    #: A shipped robot's name, or a config file (with its own 'urdf' key, or with 'urdf' here).
    shipped: Optional[str] = None
    config: Optional[str] = None
    urdf: Optional[str] = None

    @model_validator(mode="after")
    def _one_source(self) -> "RobotSource":
        if (self.shipped is None) == (self.config is None):
            raise ValueError("give either 'shipped' (a shipped robot's name) or 'config' (a robot config file)")
        if self.urdf is not None and self.config is None:
            raise ValueError("'urdf' needs 'config', which names the two arms")
        return self


class PlannerSettings(_Strict):
    seed: int = Field(0, ge=0)
    time_limit: PositiveFloat = 10.0
    #: How far [m] the arms' paths keep from the object (docs/planning.md).
    object_clearance: float = Field(0.005, ge=0.0, le=0.1)


class Scene(_Strict):
    name: str = "scene"
    robot: RobotSource = RobotSource(shipped="dual_lwa4d")
    obstacles: list[Obstacle] = []
    object: SceneObject
    start: Pose
    goal: Pose
    planner: PlannerSettings = PlannerSettings()
    #: Folder the relative paths are resolved from (the scene file's folder).
    base_dir: Optional[str] = Field(None, exclude=True)

    @model_validator(mode="after")
    def _unique_names(self) -> "Scene":
        names = [o.name for o in self.obstacles]
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise ValueError(f"obstacle names must be unique, repeated: {duplicates}")
        return self

    @classmethod
    def from_yaml(cls, path: str | os.PathLike[str]) -> "Scene":
        path = Path(path)
        try:
            data = yaml.safe_load(path.read_text())
        except yaml.YAMLError as error:
            raise SceneError(f"{path}: not valid YAML: {error}") from None
        if not isinstance(data, dict):
            raise SceneError(f"{path}: expected a mapping at the top level, got {type(data).__name__}")
        return cls.from_dict(data, origin=str(path), base_dir=str(path.parent))

    @classmethod
    def from_dict(cls, data: dict, origin: str = "<dict>", base_dir: str | None = None) -> "Scene":
        try:
            return cls.model_validate({**_normalize_orientations(data, origin), "base_dir": base_dir})
        except ValidationError as error:
            lines = []
            for issue in error.errors():
                location = ".".join(str(part) for part in issue["loc"])
                if issue["type"] == "value_error":
                    # The package's own validators name the value already.
                    message = issue["msg"].removeprefix("Value error, ").removeprefix(f"{issue['loc'][-1]}: " if issue["loc"] else "")
                    lines.append(f"{location}: {message}")
                else:
                    lines.append(f"{location}: {issue['msg']} (got {issue.get('input')!r})")
            raise SceneError(f"invalid scene {origin}:\n  " + "\n  ".join(lines)) from None

    @classmethod
    def default(cls) -> "Scene":
        """The paper's Fig. 1 task: a bottle on a table at the robot's front-left, to a cart at its right."""
        return cls.shipped(DEFAULT_SCENE)

    @classmethod
    def for_robot(cls, robot: str) -> "Scene":
        """The shipped scene of a shipped robot (``ROBOT_SCENES``)."""
        if robot not in ROBOT_SCENES:
            raise SceneError(f"robot: no shipped scene for robot {robot!r} (scenes exist for {', '.join(sorted(ROBOT_SCENES))})")
        return cls.shipped(ROBOT_SCENES[robot])

    def with_robot(self, robot: str) -> "Scene":
        """This scene with the shipped robot ``robot`` in place of its own."""
        return self.model_copy(update={"robot": RobotSource(shipped=robot)})

    @classmethod
    def shipped(cls, name: str) -> "Scene":
        path = Path(str(resources.files("twohands") / "scenes" / f"{name}.yaml"))
        if not path.is_file():
            raise SceneError(f"scene: no shipped scene named {name!r}")
        return cls.from_yaml(path)

    def load_robot(self) -> Robot:
        source = self.robot
        if source.shipped is not None:
            return Robot.shipped(source.shipped)
        base = Path(self.base_dir or ".")
        config = base / source.config  # type: ignore[operator]
        if source.urdf is None:
            return Robot.from_config(config)
        return Robot.from_urdf(base / source.urdf, config)

    def obstacle(self, name: str) -> Obstacle:
        for obstacle in self.obstacles:
            if obstacle.name == name:
                return obstacle
        raise KeyError(f"obstacle: no obstacle named {name!r} (have {[o.name for o in self.obstacles]})")


def _normalize_orientations(data: dict, origin: str) -> dict:
    """`data` with every near-unit quaternion of its poses normalised, each with a warning that
    names the scene and the pose (a pose's own validator cannot tell where it sits). Anything
    malformed is left for validation to report."""

    def normalized(pose: object, location: str) -> object:
        if not isinstance(pose, dict) or "orientation" not in pose:
            return pose
        try:
            orientation = normalized_quaternion(pose["orientation"], f"{origin}: {location}.orientation")
        except (ValueError, TypeError):
            return pose
        return {**pose, "orientation": orientation}

    data = {**data, **{key: normalized(data[key], key) for key in ("start", "goal") if key in data}}
    obstacles = data.get("obstacles")
    if isinstance(obstacles, list):
        data["obstacles"] = [
            {**obstacle, "pose": normalized(obstacle["pose"], f"obstacles.{i}.pose")} if isinstance(obstacle, dict) and "pose" in obstacle else obstacle
            for i, obstacle in enumerate(obstacles)
        ]
    return data
