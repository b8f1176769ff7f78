"""twohands: bimanual handover planning for fixed dual-arm robots."""

from ._core import IkError, RobotConfigError, TwohandsError, UrdfError
from ._core import __version__ as __version__
from .collision import CollisionChecker
from .plan import Plan
from .planner import PlannerSettings, plan_task
from .reach import ReachabilityMap, ReachSettings
from .robot import Arm, IkSettings, Robot
from .scene import Scene, SceneError
from .task import HandoverCandidate, HandoverSettings, TaskDecision, evaluate_task, handover_candidates
from .trajectory import Trajectory, TrajectorySamples, time_parameterize

__all__ = [
    "Arm",
    "CollisionChecker",
    "HandoverCandidate",
    "HandoverSettings",
    "IkError",
    "IkSettings",
    "Plan",
    "PlannerSettings",
    "ReachSettings",
    "ReachabilityMap",
    "Robot",
    "RobotConfigError",
    "Scene",
    "SceneError",
    "TaskDecision",
    "Trajectory",
    "TrajectorySamples",
    "TwohandsError",
    "UrdfError",
    "__version__",
    "evaluate_task",
    "handover_candidates",
    "plan_task",
    "time_parameterize",
]
