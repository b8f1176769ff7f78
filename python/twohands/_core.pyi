"""Type stubs of the Rust extension `twohands._core` (thin bindings of twohands-core).

The public API is the Python package (`twohands.Robot`, `Arm`, `ReachabilityMap`, `CollisionChecker`,
...); these classes are what it wraps.
"""

from os import PathLike
from typing import Optional

import numpy as np
from numpy.typing import ArrayLike, NDArray
from typing_extensions import Self

__version__: str
DIRECTION_BINS: int
CHUNK_SAMPLES: int
EXACT_MARGIN: float
COLLISION_CACHE_VERSION: int

F64 = NDArray[np.float64]

class TwohandsError(ValueError): ...
class UrdfError(TwohandsError): ...
class RobotConfigError(TwohandsError): ...
class IkError(TwohandsError): ...

class Robot:
    @staticmethod
    def load(urdf_path: str | PathLike[str], config_yaml: str, config_origin: str, package_dirs: list[str] = ...) -> Robot: ...
    name: str
    hash: str
    urdf_path: Optional[str]
    config_yaml: str
    link_names: list[str]
    joint_names: list[str]
    fixed_configuration: F64
    def arm(self, name: str) -> Arm: ...
    def link_poses(self, q: F64) -> F64: ...
    def link_geometry(self, link: str, kind: str) -> list[LinkGeometry]: ...

class LinkGeometry:
    """One shape of a link; the fields its type lacks are None."""

    type: str  # "box", "cylinder", "capsule", "sphere" or "mesh"
    origin: F64  # (4, 4), in the link frame
    size: Optional[list[float]]  # a box's full sizes
    radius: Optional[float]
    length: Optional[float]
    path: Optional[str]  # a mesh's file
    scale: Optional[list[float]]  # a mesh's scale per axis

class ArmInfo:
    joint_names: list[str]
    lower: F64
    upper: F64
    velocity_limits: F64
    effort_limits: F64
    acceleration_limits: Optional[F64]
    home: F64
    base_link: str
    tcp_link: str
    base_pose: F64
    link_names: list[str]
    gripper_links: list[str]
    finger_joints: list[str]
    model_q_indices: list[int]
    gripper: Optional[GripperInfo]

class GripperInfo:
    closed: list[float]
    open: list[float]
    max_opening: Optional[float]
    closed_width: float
    palm_depth: Optional[float]

class Arm:
    name: str
    dof: int
    def info(self) -> ArmInfo: ...
    def finger_values(self, width: float) -> list[float]: ...
    def fk(self, q: F64) -> F64: ...
    def jacobian(self, q: F64) -> F64: ...
    def manipulability(self, q: F64) -> float: ...
    def link_poses(self, q: F64) -> F64: ...
    def fk_batch(self, configurations: F64, threads: int = 0) -> F64: ...
    def jacobian_batch(self, configurations: F64, threads: int = 0) -> F64: ...
    def manipulability_batch(self, configurations: F64, threads: int = 0) -> F64: ...

class IkSettings:
    def __init__(self, *, position_tolerance: Optional[float] = None, orientation_tolerance: Optional[float] = None, max_iterations: Optional[int] = None,
                 max_restarts: Optional[int] = None, redundancy_steps: Optional[int] = None, random_seed: Optional[int] = None,
                 damping_floor: Optional[float] = None) -> None: ...
    position_tolerance: float
    orientation_tolerance: float
    max_iterations: int
    max_restarts: int
    redundancy_steps: int
    random_seed: int
    damping_floor: float

class ArmIk:
    @staticmethod
    def from_robot(robot: Robot, arm: str) -> ArmIk: ...
    dof: int
    solvers: list[str]
    analytic_unavailable_reason: Optional[str]
    def srs_geometry(self) -> Optional[tuple[tuple[float, float], list[float], list[float]]]: ...
    def solve(self, target: F64, seed: Optional[F64] = None, solver: str = "auto", settings: Optional[IkSettings] = None) -> tuple[F64, tuple[float, float, int]]: ...
    def solve_batch(self, targets: F64, seeds: Optional[F64] = None, solver: str = "auto", threads: int = 0,
                    settings: Optional[IkSettings] = None) -> tuple[F64, NDArray[np.bool_]]: ...
    def analytic_solutions(self, target: F64, psi: Optional[float] = None, samples: int = 64, seed: Optional[F64] = None) -> tuple[F64, F64]: ...

class VoxelGrid:
    origin: list[float]
    resolution: float
    dims: list[int]

class ReachBuilder:
    def __init__(self, robot: Robot, resolution: float, samples_per_arm: int, seed: int, checker: Optional[CollisionChecker] = None) -> None: ...
    total_chunks: int
    def grid(self) -> VoxelGrid: ...
    def add_chunks(self, arm: int, chunks: int) -> int: ...
    def chunk_configurations(self, arm: int, chunk: int) -> F64: ...
    def finish(self) -> ReachMap: ...

class ReachMap:
    @staticmethod
    def from_arrays(origin: list[float], resolution: float, dims: list[int], arm_names: list[str], samples_per_arm: int, seed: int, filter: str,
                    counts: list[NDArray[np.uint32]], manipulability: list[F64], directions: list[NDArray[np.uint64]], rejected: list[int]) -> ReachMap: ...
    arm_names: list[str]
    samples_per_arm: int
    seed: int
    filter: str
    def grid(self) -> VoxelGrid: ...
    def rejected_samples(self, arm: str) -> int: ...
    def counts(self, arm: str) -> NDArray[np.uint32]: ...
    def manipulability(self, arm: str) -> F64: ...
    def directions(self, arm: str) -> NDArray[np.uint64]: ...
    def reachable_voxels(self, arm: str) -> int: ...
    def both_reachable_voxels(self) -> int: ...
    def reachability_change(self, other: ReachMap, arm: str) -> float: ...
    def query(self, arm: str, points: F64) -> tuple[NDArray[np.uint32], F64, NDArray[np.uint64]]: ...
    def direction_bins(self) -> F64: ...
    def cone_mask(self, axis: list[float], angle: float) -> int: ...

class HandoverSettings:
    def __init__(self, *, criterion: str = "average", vicinity_voxels: float = 3.0, max_candidates: int = 100) -> None: ...
    criterion: str  # "average", "max_min", "product" or "midpoint"
    vicinity_voxels: float
    max_candidates: int

class ArmAtPose:
    samples: int
    manipulability: float
    usable_directions: int
    reachable: bool

class HandoverCandidate:
    pose: F64  # (4, 4)
    t: float
    distance: float
    manipulability: list[float]  # [left, right]
    score: float
    voxel: int

class HandoverSelection:
    candidates: list[HandoverCandidate]
    criterion: str
    vicinity: float
    requested_vicinity: float
    widened: bool
    total: int

class TaskDecision:
    strategy: str
    reason: str
    start: list[ArmAtPose]  # [left, right]
    goal: list[ArmAtPose]
    handover: Optional[HandoverSelection]

def evaluate_task(map: ReachMap, start: F64, goal: F64, start_usable: int, goal_usable: int, settings: HandoverSettings) -> TaskDecision: ...
def handover_candidates(map: ReachMap, start: F64, goal: F64, settings: HandoverSettings) -> HandoverSelection: ...
def srdf_disabled_pairs(text: str) -> list[tuple[str, str]]: ...  # raises TwohandsError on malformed XML

class BodySpheres:
    name: str
    moving: bool
    gripper: bool
    spheres: int
    max_error: float  # m

class IkSolution:
    q: F64
    manipulability: float
    seed_distance: float

class CollisionFreeSettings:
    def __init__(self, *, ranking: str = "manipulability", max_solutions: int = 8, mode: str = "exact") -> None: ...
    ranking: str
    max_solutions: int
    mode: str

class CollisionChecker:
    """Subclassed by `twohands.CollisionChecker`; every `q` is any array-like of `dof` values, every
    `arm` "left" or "right", and a `mode` of None the checker's `mode`."""

    def __new__(cls, robot: Robot, max_error: float, gripper_max_error: float, acm_samples: int, acm_seed: int,
                meshes: dict[str, tuple[F64, NDArray[np.int64]]], cache_json: Optional[str] = None,
                disabled_pairs: list[tuple[str, str]] = ...) -> Self: ...
    cache_json: str
    dof: int
    sphere_count: int
    obstacle_names: list[str]
    mode: str
    def sphere_report(self) -> list[BodySpheres]: ...
    def allowed_pairs(self) -> dict[tuple[str, str], str]: ...
    def _set_obstacles(self, obstacles: list[tuple[str, str, list[float], list[float], Optional[tuple[F64, NDArray[np.int64]]]]]) -> None: ...
    def _attach(self, arm: str, name: str, kind: str, params: list[float], object_in_tcp: list[float], max_error: float = 0.005,
                mesh: Optional[tuple[F64, NDArray[np.int64]]] = None) -> None: ...
    def detach(self, arm: str) -> None: ...
    def in_collision(self, q: ArrayLike, mode: Optional[str] = None) -> bool: ...
    def arm_self_collision(self, arm: str, q_arm: ArrayLike, mode: str = "exact") -> bool: ...
    def collisions(self, q: ArrayLike, mode: Optional[str] = None) -> list[tuple[str, str]]: ...
    def check_batch(self, configurations: ArrayLike, mode: Optional[str] = None, threads: int = 0) -> NDArray[np.bool_]: ...
    def check_motion(self, start: ArrayLike, end: ArrayLike, max_step: float = 0.02, mode: Optional[str] = None, continuous: bool = False,
                     depth_tolerance: float = 1e-5) -> bool: ...
    def check_motions(self, starts: ArrayLike, ends: ArrayLike, max_step: float = 0.02, mode: Optional[str] = None, threads: int = 0,
                      continuous: bool = False, depth_tolerance: float = 1e-5) -> NDArray[np.bool_]: ...
    def check_motions_counted(self, starts: ArrayLike, ends: ArrayLike, max_step: float = 0.02, mode: Optional[str] = None,
                              threads: int = 0, continuous: bool = False, depth_tolerance: float = 1e-5) -> tuple[NDArray[np.bool_], int]: ...
    def world_spheres(self, q: ArrayLike) -> tuple[list[str], F64, F64]: ...
    def min_distance(self, q: ArrayLike) -> tuple[float, Optional[tuple[str, str]]]: ...
    def _ik(self, arm_ik: ArmIk, arm: str, target: F64, other_q: Optional[ArrayLike], seed: Optional[ArrayLike], solver: str,
            ik_settings: Optional[IkSettings], settings: CollisionFreeSettings) -> list[IkSolution]: ...
    def _ik_batch(self, arm_ik: ArmIk, arm: str, targets: F64, other_q: Optional[ArrayLike], seeds: F64, solver: str,
                  ik_settings: Optional[IkSettings], settings: CollisionFreeSettings) -> tuple[F64, NDArray[np.bool_]]: ...

class Trajectory:
    @property
    def duration(self) -> float: ...
    @property
    def joints(self) -> int: ...
    @property
    def path_length(self) -> float: ...
    @property
    def pieces(self) -> int: ...
    @property
    def rests(self) -> list[float]: ...
    def sample(self, times: F64) -> tuple[F64, F64, F64, F64]: ...
    def sample_uniform(self, dt: float) -> tuple[F64, F64, F64, F64]: ...
    def path_sample(self, s: F64) -> tuple[F64, F64, F64]: ...

def time_parameterize(waypoints: F64, velocity_limits: F64, acceleration_limits: F64, max_deviation: float = 0.05,
                      path_step: float = 1e-3) -> Trajectory: ...

# Planning (crates/twohands-py/src/planning.rs; docs/planning.md).
class PlannerSettings:
    def __init__(
        self,
        *,
        seed: int = 0,
        time_limit: Optional[float] = None,
        criterion: Optional[str] = None,
        vicinity_voxels: Optional[float] = None,
        max_handover_candidates: Optional[int] = None,
        max_grasp_attempts: Optional[int] = None,
        lift_distance: Optional[float] = None,
        birrt_range: Optional[float] = None,
        shortcut_attempts: Optional[int] = None,
        motion_step: Optional[float] = None,
        max_deviation: Optional[float] = None,
        sample_step: Optional[float] = None,
        object_clearance: Optional[float] = None,
        grasps: Optional[GraspSetSettings] = None,
    ) -> None: ...
    seed: int
    time_limit: float

class UsedGrasp:
    arm: str
    at: str  # "start" or "handover"
    tcp_in_object: F64  # (4, 4)
    width: float
    pregrasp_distance: float
    retreat_distance: float
    manipulability: tuple[float, float]  # where taken, where left

class Hold:
    arm: str
    tcp_link: str
    t_start: float
    t_end: float
    object_in_tcp: F64  # (4, 4)

class HandoverOption:
    pose: F64  # (4, 4)
    manipulability: tuple[float, float]  # (left, right)
    score: float

class PlannedTask:
    strategy: str
    reason: str
    map_strategy: str
    map_reason: str
    handover: Optional[tuple[F64, tuple[float, float]]]
    handover_options: list[HandoverOption]
    grasps: list[UsedGrasp]
    joint_names: list[str]
    times: F64
    positions: F64  # (samples, joints)
    holds: list[Hold]
    segments: list[tuple[str, float, float]]
    report: dict[str, dict[str, int]]
    stage_seconds: list[tuple[str, float]]
    total_seconds: float

def plan_task(
    checker: CollisionChecker,
    left_ik: ArmIk,
    right_ik: ArmIk,
    reach_map: ReachMap,
    object_name: str,
    object_shape: tuple[str, list[float], Optional[tuple[NDArray[np.float64], NDArray[np.int64]]]],
    start: list[float],
    goal: list[float],
    usable: tuple[int, int],
    settings: PlannerSettings,
    solver: str = "auto",
    ik_settings: Optional[IkSettings] = None,
) -> PlannedTask: ...

# Grasps (crates/twohands-py/src/grasp.rs; docs/planning.md).
class GraspSetSettings:
    def __init__(
        self,
        *,
        side_headings: Optional[int] = None,
        levels: Optional[int] = None,
        end_rolls: Optional[int] = None,
        sphere_directions: Optional[int] = None,
        sphere_rolls: Optional[int] = None,
        mesh_samples: Optional[int] = None,
        mesh_rolls: Optional[int] = None,
        friction_angle: Optional[float] = None,
        clearance: Optional[float] = None,
        palm_clearance: Optional[float] = None,
        edge_margin: Optional[float] = None,
        pregrasp_distance: Optional[float] = None,
        retreat_distance: Optional[float] = None,
    ) -> None: ...

class GraspSet:
    tcp_in_object: NDArray[np.float64]  # (N, 4, 4)
    width: F64
    pregrasp_distance: F64
    retreat_distance: F64
    def __len__(self) -> int: ...

class RestingGrasps:
    grasps: GraspSet
    accepted: NDArray[np.int64]  # (K,) rows of grasps, best manipulability first
    q: F64  # (K, dof)
    manipulability: F64
    no_ik: int
    in_collision: int

def grasp_set(
    robot: Robot,
    arm: str,
    object_shape: tuple[str, list[float], Optional[tuple[NDArray[np.float64], NDArray[np.int64]]]],
    settings: Optional[GraspSetSettings] = None,
) -> GraspSet: ...
def resting_grasps(
    checker: CollisionChecker,
    arm_ik: ArmIk,
    arm: str,
    object_name: str,
    object_shape: tuple[str, list[float], Optional[tuple[NDArray[np.float64], NDArray[np.int64]]]],
    pose: list[float],
    settings: PlannerSettings,
    solver: str = "auto",
    ik_settings: Optional[IkSettings] = None,
) -> RestingGrasps: ...
