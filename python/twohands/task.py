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

#: How handover candidates are ranked and how many are kept, the core's own type: ``criterion``
#: ("average", the paper's, "max_min", "product" or "midpoint"), ``vicinity_voxels`` (3),
#: ``max_candidates`` (100); validated when it is made.
HandoverSettings = _core.HandoverSettings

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
    settings: HandoverSettings = HandoverSettings(),
    start_usable: Optional[int] = None,
    goal_usable: Optional[int] = None,
) -> TaskDecision:
    """Decides one arm, a handover either way, or infeasible; for a handover, ranks handover poses.

    ``start`` and ``goal`` are 4x4 object poses. ``settings`` ranks the handover candidates
    (:class:`HandoverSettings`: by default the paper's ``average`` manipulability of the two arms).
    ``*_usable`` are masks of the approach-direction bins a grasp may use at each pose.
    """
    default = default_usable_mask(reach_map)
    result = _core.evaluate_task(
        reach_map._core,
        _arrays.transform(start, "start"),
        _arrays.transform(goal, "goal"),
        default if start_usable is None else int(start_usable),
        default if goal_usable is None else int(goal_usable),
        settings,
    )
    states = {label: {arm: _arm_at_pose(at) for arm, at in zip(ARMS, arms)} for label, arms in (("start", result.start), ("goal", result.goal))}
    if result.handover is None:
        return TaskDecision(result.strategy, result.reason, states["start"], states["goal"])  # type: ignore[arg-type]
    selection = _selection(result.handover)
    return TaskDecision(
        result.strategy,  # type: ignore[arg-type]
        result.reason,
        states["start"],
        states["goal"],
        selection.candidates,
        selection.criterion,
        selection.vicinity,
        selection.requested_vicinity,
        selection.vicinity_widened,
        selection.candidates_in_vicinity,
    )


def _arm_at_pose(at: _core.ArmAtPose) -> ArmAtPose:
    return ArmAtPose(at.samples, at.manipulability, at.usable_directions, at.reachable)


@dataclass(frozen=True)
class HandoverSelection:
    candidates: list[HandoverCandidate]
    criterion: str
    vicinity: float
    requested_vicinity: float
    vicinity_widened: bool
    candidates_in_vicinity: int


def _selection(selection: _core.HandoverSelection) -> HandoverSelection:
    candidates = [
        HandoverCandidate(
            position=tuple(float(v) for v in c.pose[:3, 3]),  # type: ignore[arg-type]
            orientation=matrix_to_quaternion(c.pose[:3, :3]),
            t=c.t,
            distance_to_segment=c.distance,
            manipulability=dict(zip(ARMS, c.manipulability)),
            score=c.score,
        )
        for c in selection.candidates
    ]
    return HandoverSelection(candidates, selection.criterion, selection.vicinity, selection.requested_vicinity, selection.widened, selection.total)


def handover_candidates(reach_map: ReachabilityMap, start: ArrayLike, goal: ArrayLike, settings: HandoverSettings = HandoverSettings()) -> HandoverSelection:
    """Ranks the voxels both arms reach near the start–goal segment (II-C.1), whatever the strategy.

    Position: the voxel centre. Rotation: slerp(R_start, R_goal, t), t the projection onto the segment.
    When no voxel lies within the vicinity, it doubles until one does (``vicinity_widened``).
    """
    return _selection(_core.handover_candidates(reach_map._core, _arrays.transform(start, "start"), _arrays.transform(goal, "goal"), settings))
