"""Task evaluation (paper II-B) and handover pose selection (II-C.1)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Literal, Optional

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _arrays, _core
from .poses import matrix_to_quaternion, pose_matrix
from .reach import ARMS, ReachabilityMap

Strategy = Literal["single_left", "single_right", "handover_left_to_right", "handover_right_to_left", "infeasible"]
Criterion = Literal["average", "max_min", "product", "midpoint"]
CRITERIA: tuple[str, ...] = ("average", "max_min", "product", "midpoint")

#: Approaches from below are excluded at the start and goal: the object rests on a support there,
#: so a gripper whose approach axis (TCP z) points up within this cone of vertical cannot grasp it.
SUPPORTED_OBJECT_EXCLUDED_CONE = math.radians(45.0)


@dataclass(frozen=True)
class ArmAtPose:
    samples: int
    manipulability: float
    usable_directions: int
    reachable: bool


@dataclass(frozen=True)
class HandoverCandidate:
    position: tuple[float, float, float]
    #: (x, y, z, w)
    orientation: tuple[float, float, float, float]
    #: Projection of the position onto the start–goal segment, in [0, 1].
    t: float
    distance_to_segment: float
    manipulability: dict[str, float]
    score: float

    @property
    def pose(self) -> NDArray[np.float64]:
        return pose_matrix(self.position, self.orientation)


@dataclass(frozen=True)
class TaskDecision:
    """What the reachability map decides for a task: the strategy, why, and the handover poses."""

    strategy: Strategy
    reason: str
    start: dict[str, ArmAtPose]
    goal: dict[str, ArmAtPose]
    handover_candidates: list[HandoverCandidate] = field(default_factory=list)
    criterion: Optional[str] = None
    vicinity: Optional[float] = None
    requested_vicinity: Optional[float] = None
    vicinity_widened: bool = False
    candidates_in_vicinity: int = 0

    @property
    def handover_pose(self) -> Optional[NDArray[np.float64]]:
        """The best handover pose T_h, or None when the task needs no handover."""
        return self.handover_candidates[0].pose if self.handover_candidates else None

    def to_dict(self) -> dict:
        return asdict(self)


def default_usable_mask(reach_map: ReachabilityMap) -> int:
    """All approach directions but those from below (the object rests on a support)."""
    all_bins = (1 << _core.DIRECTION_BINS) - 1
    return all_bins & ~reach_map.cone_mask((0.0, 0.0, 1.0), SUPPORTED_OBJECT_EXCLUDED_CONE)


def evaluate_task(
    reach_map: ReachabilityMap,
    start: ArrayLike,
    goal: ArrayLike,
    criterion: Criterion = "average",
    vicinity_voxels: float = 3.0,
    max_candidates: int = 100,
    start_usable: Optional[int] = None,
    goal_usable: Optional[int] = None,
) -> TaskDecision:
    """Decides one arm, a handover either way, or infeasible; for a handover, ranks handover poses.

    ``start`` and ``goal`` are 4x4 object poses. ``criterion`` ranks the handover candidates: the
    paper's ``average`` manipulability of the two arms, ``max_min``, ``product`` or ``midpoint``.
    ``*_usable`` are masks of the approach-direction bins a grasp may use at each pose.
    """
    _check_handover_options(criterion, vicinity_voxels, max_candidates)
    default = default_usable_mask(reach_map)
    result = _core.evaluate_task(
        reach_map._core,
        _arrays.transform(start, "start"),
        _arrays.transform(goal, "goal"),
        default if start_usable is None else int(start_usable),
        default if goal_usable is None else int(goal_usable),
        criterion,
        float(vicinity_voxels),
        int(max_candidates),
    )
    states = {label: {arm: ArmAtPose(**result[label][arm]) for arm in ARMS} for label in ("start", "goal")}
    candidates, extra = ([], {}) if result["handover"] is None else _selection(result["handover"])
    return TaskDecision(result["strategy"], result["reason"], states["start"], states["goal"], candidates, **extra)


def _selection(handover: dict) -> tuple[list[HandoverCandidate], dict]:
    candidates = []
    for c in handover["candidates"]:
        pose = c["pose"]
        candidates.append(
            HandoverCandidate(
                position=tuple(float(v) for v in pose[:3, 3]),  # type: ignore[arg-type]
                orientation=matrix_to_quaternion(pose[:3, :3]),
                t=c["t"],
                distance_to_segment=c["distance"],
                manipulability=dict(zip(ARMS, c["manipulability"])),
                score=c["score"],
            )
        )
    extra = {
        "criterion": handover["criterion"],
        "vicinity": handover["vicinity"],
        "requested_vicinity": handover["requested_vicinity"],
        "vicinity_widened": handover["widened"],
        "candidates_in_vicinity": handover["total"],
    }
    return candidates, extra


def _check_handover_options(criterion: str, vicinity_voxels: float, max_candidates: int) -> None:
    if criterion not in CRITERIA:
        raise ValueError(f"criterion: expected one of {', '.join(CRITERIA)}, got {criterion!r}")
    if not (math.isfinite(vicinity_voxels) and vicinity_voxels > 0):
        raise ValueError(f"vicinity_voxels: must be positive, got {vicinity_voxels}")
    if max_candidates < 1:
        raise ValueError(f"max_candidates: must be at least 1, got {max_candidates}")


@dataclass(frozen=True)
class HandoverSelection:
    candidates: list[HandoverCandidate]
    criterion: str
    vicinity: float
    requested_vicinity: float
    vicinity_widened: bool
    candidates_in_vicinity: int


def handover_candidates(
    reach_map: ReachabilityMap,
    start: ArrayLike,
    goal: ArrayLike,
    criterion: Criterion = "average",
    vicinity_voxels: float = 3.0,
    max_candidates: int = 100,
) -> HandoverSelection:
    """Ranks the voxels both arms reach near the start–goal segment (II-C.1), whatever the strategy.

    Position: the voxel centre. Rotation: slerp(R_start, R_goal, t), t the projection onto the segment.
    When no voxel lies within the vicinity, it doubles until one does (``vicinity_widened``).
    """
    _check_handover_options(criterion, vicinity_voxels, max_candidates)
    result = _core.handover_candidates(
        reach_map._core, _arrays.transform(start, "start"), _arrays.transform(goal, "goal"), criterion, float(vicinity_voxels), int(max_candidates)
    )
    candidates, extra = _selection(result)
    return HandoverSelection(candidates, **extra)
