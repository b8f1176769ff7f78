"""Grasp poses of the object, as TCP poses in the world frame.

For now only horizontal side grasps, the inputs the demo checks with collision-free IK before grasp
sampling exists (paper Algorithms 1 and 2); grasp sampling will grow here.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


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
