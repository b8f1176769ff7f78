"""Grasps of a parallel-jaw gripper: the grasp set of an object in its own frame, and which grasps an
arm can take, collision-free, where the object rests (the paper's SampleGrasps). The planner uses
the same sets and checks (docs/planning.md)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _arrays, _core
from .collision import CollisionChecker, _shape_arguments
from .robot import IkSettings, Robot

#: The grasp set's sampling densities and margins (fields and defaults: docs/planning.md).
GraspSetSettings = _core.GraspSetSettings


@dataclass(frozen=True)
class GraspSet:
    """Grasps in the object frame, one row each (the row is the grasp's id)."""

    #: (N, 4, 4) TCP poses in the object frame, the jaws closed on the object: z approaches, y closes.
    tcp_in_object: NDArray[np.float64]
    #: (N,) the object's width between the jaws [m].
    width: NDArray[np.float64]
    #: (N,) how far back along the approach the hand waits before, and withdraws after [m].
    pregrasp_distance: NDArray[np.float64]
    retreat_distance: NDArray[np.float64]

    def __len__(self) -> int:
        return len(self.width)

    def tcp_poses(self, object_pose: ArrayLike) -> NDArray[np.float64]:
        """(N, 4, 4) TCP poses in the world with the object at ``object_pose`` (4x4)."""
        return np.einsum("ij,njk->nik", _arrays.transform(object_pose, "object_pose"), self.tcp_in_object)

    @classmethod
    def _from_core(cls, core: _core.GraspSet) -> "GraspSet":
        return cls(core.tcp_in_object, core.width, core.pregrasp_distance, core.retreat_distance)


@dataclass(frozen=True)
class RestingGrasps:
    """An arm's grasp set at a resting pose of the object, and the grasps it can take there."""

    arm: str
    grasps: GraspSet
    #: (K,) rows of ``grasps`` with a collision-free IK, best manipulability first.
    accepted: NDArray[np.int64]
    #: (K, dof) the arm's joint values at each accepted grasp, and (K,) their manipulability.
    q: NDArray[np.float64]
    manipulability: NDArray[np.float64]
    #: Grasps out of the arm's reach, and grasps whose every IK solution collides.
    no_ik: int
    in_collision: int


def grasp_set(robot: Robot, arm: str, shape: dict, settings: Optional[GraspSetSettings] = None, base_dir: Optional[str] = None) -> GraspSet:
    """The grasp set of ``arm``'s gripper for an object of ``shape`` (the scene format's shape
    mapping, e.g. ``{"type": "cylinder", "radius": 0.035, "length": 0.28}``)."""
    return GraspSet._from_core(_core.grasp_set(robot._core, arm, _shape_arguments(shape, base_dir), settings))


def resting_grasps(
    checker: CollisionChecker,
    arm: str,
    shape: dict,
    pose: ArrayLike,
    settings: Optional[_core.PlannerSettings] = None,
    object_name: str = "object",
    base_dir: Optional[str] = None,
    ik_settings: Optional[IkSettings] = None,
) -> RestingGrasps:
    """SampleGrasps(``arm``, ``pose``): the grasps of ``arm`` with a collision-free IK when the
    object rests at ``pose`` (4x4) among the checker's obstacles and the other arm is at home,
    checked as the planner checks them (the closing gripper may touch the object)."""
    found = _core.resting_grasps(
        checker,
        checker.robot.arms[arm]._ik_core(),
        arm,
        object_name,
        _shape_arguments(shape, base_dir),
        _arrays.transform(pose, "pose").ravel().tolist(),
        settings or _core.PlannerSettings(),
        "auto",
        ik_settings,
    )
    return RestingGrasps(arm, GraspSet._from_core(found.grasps), found.accepted, found.q, found.manipulability, found.no_ik, found.in_collision)
