"""Planning a scene's task end to end: ``twohands.plan_task(scene)`` returns a :class:`~twohands.plan.Plan`.

The reachability map is the prior (which arm, which handover pose), grasps and IK the judge;
Algorithms 1 and 2 of the paper, IK-BiRRT paths and their timing run in the core
(docs/planning.md). The result is the plan file's model, so that what is planned here is what a
viewer, a simulation or a robot reads back.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal, Optional

import numpy as np

from . import _arrays, _core
from .collision import CollisionChecker, _shape_arguments
from .plan import ArmPair, GraspUsed, Handover, Hold, Plan, Pose, RobotRef, Task, Timing, Trajectory
from .reach import ReachabilityMap, ReachSettings
from .robot import IkSettings, Robot
from .scene import Scene
from .task import default_usable_mask

PlannerSettings = _core.PlannerSettings
Solver = Literal["auto", "analytic", "numeric"]


def scene_as_loaded(scene: Scene) -> dict:
    """The scene in its file schema, with every mesh path absolute (so that a plan's scene reads back anywhere)."""
    data = scene.model_dump(mode="json", exclude_none=True)
    base = Path(scene.base_dir) if scene.base_dir else Path.cwd()
    shapes = [obstacle["shape"] for obstacle in data["obstacles"]] + [data["object"]["shape"]]
    for shape in shapes:
        if shape["type"] == "mesh" and not Path(shape["path"]).is_absolute():
            shape["path"] = str((base / shape["path"]).resolve())
    robot = data["robot"]
    for key in ("config", "urdf"):
        if robot.get(key) and not Path(robot[key]).is_absolute():
            robot[key] = str((base / robot[key]).resolve())
    return data


def plan_task(
    scene: Scene,
    *,
    seed: Optional[int] = None,
    robot: Optional[Robot] = None,
    checker: Optional[CollisionChecker] = None,
    reach_map: Optional[ReachabilityMap] = None,
    settings: Optional[PlannerSettings] = None,
    solver: Solver = "auto",
    ik_settings: Optional[IkSettings] = None,
    progress: bool = False,
) -> Plan:
    """Plans the scene's task: one arm, a handover either way, or an honest ``infeasible``.

    ``seed`` (default: the scene's ``planner.seed``) seeds every random process: the map, grasp
    sampling, IK restarts and path searches; the same seed gives the same plan. ``robot``,
    ``checker`` and ``reach_map`` may be passed to reuse what was built for the scene's robot.
    Bad input (a NaN pose, a zero time limit) raises; a task that cannot be done returns a plan
    whose ``strategy`` is ``infeasible``, with the ``reason`` and the ``report`` of every
    rejected option.
    """
    seed = scene.planner.seed if seed is None else seed
    if settings is None:
        settings = PlannerSettings(seed=seed, time_limit=scene.planner.time_limit, object_clearance=scene.planner.object_clearance)
    robot = robot or scene.load_robot()
    checker = checker or CollisionChecker(robot, scene)
    reach_map = reach_map or ReachabilityMap.for_robot(robot, ReachSettings(seed=seed), progress=progress)
    if ik_settings is None:
        ik_settings = IkSettings(random_seed=seed)
    start, goal = scene.start.matrix(), scene.goal.matrix()
    usable = default_usable_mask(reach_map)
    planned = _core.plan_task(
        checker,
        robot.arms["left"]._ik_core(),
        robot.arms["right"]._ik_core(),
        reach_map._core,
        scene.object.name,
        _shape_arguments(scene.object.shape.model_dump(), scene.base_dir),
        _arrays.transform(start, "scene.start").ravel().tolist(),
        _arrays.transform(goal, "scene.goal").ravel().tolist(),
        (usable, usable),
        settings,
        solver,
        ik_settings,
    )
    return plan_from_core(planned, robot, scene)


def plan_from_core(planned: _core.PlannedTask, robot: Robot, scene: Scene) -> Plan:
    """The plan file's model of a core result."""
    handover = None
    if planned.handover is not None:
        pose, (left, right) = planned.handover
        handover = Handover(pose=Pose.from_matrix(pose), manipulability=ArmPair(left=left, right=right))
    grasps = [
        GraspUsed(
            arm=g.arm,
            at=g.at,
            tcp_in_object=Pose.from_matrix(g.tcp_in_object),
            width=g.width,
            pregrasp_distance=g.pregrasp_distance,
            retreat_distance=g.retreat_distance,
            manipulability=g.manipulability,
        )
        for g in planned.grasps
    ]
    trajectory = None
    if planned.joint_names:
        positions = np.asarray(planned.positions)
        trajectory = Trajectory(joint_names=list(planned.joint_names), time=planned.times.tolist(), position=positions.tolist())
    holds = [Hold(arm=h.arm, tcp_link=h.tcp_link, t_start=h.t_start, t_end=h.t_end, object_in_tcp=Pose.from_matrix(h.object_in_tcp)) for h in planned.holds]
    stages: dict[str, float] = {}
    for name, seconds in planned.stage_seconds:
        stages[name] = stages.get(name, 0.0) + seconds
    return Plan(
        robot=RobotRef(name=robot.name, urdf=str(Path(robot.urdf_path).resolve())),
        scene=scene_as_loaded(scene),
        task=Task(start=Pose.from_matrix(scene.start.matrix()), goal=Pose.from_matrix(scene.goal.matrix())),
        strategy=planned.strategy,
        reason=planned.reason,
        handover=handover,
        grasps=grasps,
        trajectory=trajectory,
        holds=holds,
        segments=[{"name": name, "t_start": a, "t_end": b} for name, a, b in planned.segments],
        timing=Timing(total_s=planned.total_seconds, stages=stages),
        report=planned.report,
    )
