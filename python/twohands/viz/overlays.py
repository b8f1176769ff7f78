"""What the viewer's toggles draw, as plain arrays: the reachability map's voxels, the handover
candidates, the start–goal vicinity and grasp glyphs. No viser here, so each is tested alone."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, Optional

import numpy as np
from numpy.typing import NDArray

from ..collision import CollisionChecker
from ..grasp import grasp_set, resting_grasps
from ..plan import Plan
from ..reach import ReachabilityMap
from ..robot import Robot
from ..scene import Scene
from ..task import HandoverSelection, handover_candidates

MapLayer = Literal["left", "right", "both"]
MAP_LAYERS: tuple[MapLayer, ...] = ("left", "right", "both")

#: How far a glyph's fingers reach in front of the TCP, and its stem behind it [m].
FINGER_LENGTH = 0.03
STEM_LENGTH = 0.05


def reach_voxels(reach_map: ReachabilityMap, layer: MapLayer) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Centres (N, 3) of the voxels that ``layer`` reaches and their average manipulability (N,):
    one arm's, or for ``both`` the voxels both arms reach, at the mean of the two arms' values."""
    if layer == "both":
        left, right = reach_map.manipulability("left"), reach_map.manipulability("right")
        values = np.where((left > 0) & (right > 0), 0.5 * (left + right), 0.0)
    elif layer in ("left", "right"):
        values = reach_map.manipulability(layer)
    else:
        raise ValueError(f"layer: expected one of {list(MAP_LAYERS)}, got {layer!r}")
    cells = np.argwhere(values > 0)
    centres = reach_map.origin + (cells + 0.5) * reach_map.resolution
    return centres, values[values > 0]


def ramp_colours(values: NDArray[np.float64], top: Optional[float] = None) -> NDArray[np.uint8]:
    """RGB (N, 3) by viridis, from 0 (dark blue) to ``top`` (default: the largest value; yellow)."""
    from matplotlib import colormaps

    top = float(values.max()) if top is None and len(values) else (top or 1.0)
    return (colormaps["viridis"](np.clip(values / (top or 1.0), 0.0, 1.0))[:, :3] * 255).astype(np.uint8)


@dataclass(frozen=True)
class HandoverView:
    """The ranked candidates (best first) and the handover pose drawn as the chosen one: the
    plan's, or (for a scene, or a plan without a handover) the best candidate."""

    selection: HandoverSelection
    chosen: Optional[NDArray[np.float64]]


def handover_view(reach_map: ReachabilityMap, scene: Scene, plan: Optional[Plan]) -> HandoverView:
    start, goal = (plan.task.start.matrix(), plan.task.goal.matrix()) if plan else (scene.start.matrix(), scene.goal.matrix())
    selection = handover_candidates(reach_map, start, goal)
    if plan is not None and plan.handover is not None:
        chosen = plan.handover.pose.matrix()
    else:
        chosen = selection.candidates[0].pose if selection.candidates else None
    return HandoverView(selection, chosen)


def segment_frame(start: NDArray[np.float64], goal: NDArray[np.float64]) -> NDArray[np.float64]:
    """A pose at the middle of the segment from ``start`` to ``goal`` whose z axis runs along it."""
    axis = goal - start
    length = float(np.linalg.norm(axis))
    z = axis / length if length > 0 else np.array([0.0, 0.0, 1.0])
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    pose = np.eye(4)
    pose[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    pose[:3, 3] = 0.5 * (start + goal)
    return pose


def grasp_glyphs(tcp_poses: NDArray[np.float64], widths: NDArray[np.float64]) -> NDArray[np.float64]:
    """Line segments (5 N, 2, 3) of a parallel gripper at each TCP pose (N, 4, 4): a bar across the
    closing axis (TCP y) as wide as the grasp, two fingers along the approach axis (TCP z) to the
    TCP, and a stem behind the bar."""
    half = 0.5 * np.asarray(widths, dtype=np.float64)[:, None]
    origin, y, z = tcp_poses[:, :3, 3], tcp_poses[:, :3, 1], tcp_poses[:, :3, 2]
    back = origin - FINGER_LENGTH * z
    ends = [
        (back - half * y, back + half * y),
        (back - half * y, origin - half * y),
        (back + half * y, origin + half * y),
        (back, back - STEM_LENGTH * z),
        # A tick on the TCP's x side, so that a grasp and its half-turn twin differ.
        (back - STEM_LENGTH * z, back - STEM_LENGTH * z + 0.4 * STEM_LENGTH * tcp_poses[:, :3, 0]),
    ]
    return np.stack([np.stack(pair, axis=1) for pair in ends], axis=1).reshape(-1, 2, 3)


@dataclass(frozen=True)
class GraspPoses:
    """TCP poses (N, 4, 4) and jaw widths (N,) of grasps placed on the object somewhere."""

    tcp_poses: NDArray[np.float64]
    widths: NDArray[np.float64]


def object_places(scene: Scene, plan: Optional[Plan]) -> dict[str, NDArray[np.float64]]:
    """Where the object is grasped or put: the start, the plan's handover pose (when it has one) and the goal."""
    if plan is None:
        return {"start": scene.start.matrix(), "goal": scene.goal.matrix()}
    places = {"start": plan.task.start.matrix()}
    if plan.handover is not None:
        places["handover"] = plan.handover.pose.matrix()
    return {**places, "goal": plan.task.goal.matrix()}


def sampled_grasps(robot: Robot, scene: Scene, arm: str, at: NDArray[np.float64]) -> GraspPoses:
    """The planner's grasp set of ``arm`` with the object at ``at``."""
    grasps = grasp_set(robot, arm, scene.object.shape.model_dump(), base_dir=scene.base_dir)
    return GraspPoses(grasps.tcp_poses(at), grasps.width)


def feasible_grasps(checker: CollisionChecker, scene: Scene, arm: str, at: NDArray[np.float64]) -> GraspPoses:
    """The grasps of ``arm`` with a collision-free IK where the object rests at ``at``, the other arm
    at home (SampleGrasps, checked as the planner checks them)."""
    found = resting_grasps(checker, arm, scene.object.shape.model_dump(), at, object_name=scene.object.name, base_dir=scene.base_dir)
    return GraspPoses(found.grasps.tcp_poses(at)[found.accepted], found.grasps.width[found.accepted])


def accepted_grasps(scene: Scene, plan: Plan, arm: str) -> GraspPoses:
    """The plan's grasps of ``arm`` where it takes the object and where it leaves it: the first
    grasp is taken at the start and left at the handover (or the goal), the second taken at the
    handover and left at the goal."""
    places = object_places(scene, plan)
    poses, widths = [], []
    for index, used in enumerate(plan.grasps):
        if used.arm != arm:
            continue
        taken = places[used.at]
        left = places["handover"] if used.at == "start" and "handover" in places and index + 1 < len(plan.grasps) else places["goal"]
        for where in (taken, left):
            poses.append(where @ used.tcp_in_object.matrix())
            widths.append(used.width)
    if not poses:
        return GraspPoses(np.zeros((0, 4, 4)), np.zeros(0))
    return GraspPoses(np.stack(poses), np.array(widths))
