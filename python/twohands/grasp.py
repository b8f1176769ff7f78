"""Grasps of the object: the planner's grasp sets (in the object frame) and horizontal side grasps
(TCP poses in the world frame)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from .collision import _shape_arguments
from .robot import Robot


@dataclass(frozen=True)
class Grasp:
    """One grasp of a grasp set: the TCP pose in the object frame with the jaws closed on it."""

    #: Index in its grasp set (the planner intersects sets at two poses by id).
    id: int
    tcp_in_object: NDArray[np.float64]
    #: The object's width between the jaws [m].
    width: float


def grasp_set(robot: Robot, arm: str, shape: dict, base_dir: Optional[str] = None) -> list[Grasp]:
    """The grasp set the planner samples (Algorithm 2) for ``arm``'s gripper on an object of
    ``shape`` (a scene shape, as a dict; a relative mesh path is read from ``base_dir``)."""
    return [Grasp(id, tcp, width) for id, tcp, width in _core.grasp_set(robot._core, arm, _shape_arguments(shape, base_dir))]


def side_grasp_pose(position: ArrayLike, heading: float) -> NDArray[np.float64]:
    """The TCP pose (4x4) at ``position`` whose approach axis (TCP z) is horizontal at ``heading``
    (radians about world z, 0 = along world x), with the fingers closing horizontally (TCP y)."""
    approach = np.array([np.cos(heading), np.sin(heading), 0.0])
    closing = np.array([-np.sin(heading), np.cos(heading), 0.0])
    pose = np.eye(4)
    pose[:3, :3] = np.column_stack([np.cross(closing, approach), closing, approach])
    pose[:3, 3] = np.asarray(position, dtype=np.float64)
    return pose


def side_grasp_poses(position: ArrayLike, headings: int = 16) -> NDArray[np.float64]:
    """Side grasps (headings, 4, 4) at ``position``, at ``headings`` headings evenly spread over the turn."""
    if headings < 1:
        raise ValueError(f"headings: must be at least 1, got {headings}")
    return np.stack([side_grasp_pose(position, heading) for heading in np.linspace(-np.pi, np.pi, headings, endpoint=False)])
