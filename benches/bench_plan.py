"""The planner on a seeded suite of random tasks, against OMPL's RRTConnect on the same arm queries.

Run: uv run --extra dev python benches/bench_plan.py [--tasks 200] [--ompl-tasks 40] [--seed 0]

The suite (``random_tasks``): on the default robot, a bottle or a box starts on a table at the
front left and goes to a cart at the right (a left-to-right handover), the mirror of that (right
to left), or stays on the table, in one arm's region (single arm). Every plan is timed per stage.
Beside it, in the same run, the arm-level path queries that the plans solved with IK-BiRRT (each
transit and carry: one arm from where it was to where it went, the other arm still, the object
resting or held as the plan had it) are solved again by OMPL's RRTConnect with simplification,
twice: with a validity checker written in Python over Pinocchio and coal (what a user would
write: the URDF's collision geometry, the same link pairs twohands checks, the obstacles and the
object), and with twohands' own checker as OMPL's validity checker (which isolates the planner
from the checker). OMPL's motions are checked at states 0.05 rad apart (L2; twohands checks
continuously, which is stricter).
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

import twohands
from twohands.collision import CollisionChecker
from twohands.plan import Plan
from twohands.poses import matrix_to_quaternion
from twohands.reach import ReachabilityMap, ReachSettings
from twohands.scene import Obstacle, Scene
from twohands.scene import Pose as ScenePose

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
from test_collision_oracle import coal_shape, fresh_guesses  # noqa: E402

#: Arm motions found by IK-BiRRT (the others are straight lines or the grippers).
PATH_SEGMENTS = ("to the pregrasp", "carry to the handover", "to the handover pregrasp", "home", "carry to the goal", "carry")
OMPL_TIME_LIMIT = 5.0
OMPL_STEP = 0.05

TABLE = {"name": "table", "shape": {"type": "box", "size": [0.70, 1.00, 0.72]}, "pose": {"position": [0.75, 0.45, 0.36]}}
CART = {"name": "cart", "shape": {"type": "box", "size": [0.50, 0.40, 0.60]}, "pose": {"position": [0.15, -0.80, 0.30]}}


def mirrored(obstacle: dict) -> dict:
    x, y, z = obstacle["pose"]["position"]
    return {**obstacle, "pose": {"position": [x, -y, z]}}


def random_tasks(count: int, seed: int) -> list[tuple[str, dict]]:
    """(kind, scene dict) for ``count`` tasks: handovers either way and single-arm tasks, in turn."""
    rng = np.random.default_rng(seed)
    tasks = []
    for index in range(count):
        kind = ("left_to_right", "right_to_left", "single")[index % 3]
        if rng.uniform() < 0.5:
            radius, length = rng.uniform(0.03, 0.04), rng.uniform(0.18, 0.28)
            shape, height = {"type": "cylinder", "radius": float(radius), "length": float(length)}, length
        else:
            side, height = rng.uniform(0.045, 0.06), rng.uniform(0.12, 0.2)
            shape = {"type": "box", "size": [float(side), float(side), float(height)]}
        turn = rng.uniform(-np.pi, np.pi)
        orientation = [0.0, 0.0, float(np.sin(turn / 2)), float(np.cos(turn / 2))]
        table_z, cart_z = 0.72 + height / 2, 0.60 + height / 2
        start = [rng.uniform(0.48, 0.62), rng.uniform(0.35, 0.6), table_z]
        if kind == "single":
            goal = [rng.uniform(0.45, 0.62), rng.uniform(0.25, 0.6), table_z]
            while np.hypot(goal[0] - start[0], goal[1] - start[1]) < 0.12:
                goal = [rng.uniform(0.45, 0.62), rng.uniform(0.25, 0.6), table_z]
        else:
            goal = [rng.uniform(0.08, 0.25), rng.uniform(-0.75, -0.62), cart_z]
        obstacles = [TABLE, CART]
        if kind == "right_to_left" or (kind == "single" and index % 2 == 1):
            start, goal = [start[0], -start[1], start[2]], [goal[0], -goal[1], goal[2]]
            obstacles = [mirrored(TABLE), mirrored(CART)]
        scene = {
            "name": f"task{index}",
            "obstacles": obstacles,
            "object": {"name": "object", "shape": shape},
            "start": {"position": [float(v) for v in start], "orientation": orientation},
            "goal": {"position": [float(v) for v in goal], "orientation": orientation},
            "planner": {"seed": 0},
        }
        tasks.append((kind, scene))
    return tasks


@dataclass
class ArmQuery:
    arm: str
    start: np.ndarray
    goal: np.ndarray
    #: Both arms at the start (the other arm stays there).
    dual_start: np.ndarray
    #: Every joint of the trajectory at the start, fingers included, by name.
    joints: dict[str, float]
    #: None: the object rests at ``rest`` (4x4); else (arm, object_in_tcp 4x4).
    held: tuple[str, np.ndarray] | None
    rest: np.ndarray


def arm_queries(plan: Plan, robot: twohands.Robot) -> list[ArmQuery]:
    """The IK-BiRRT queries a plan solved."""
    trajectory = plan.trajectory
    assert trajectory is not None
    split = robot.arms["left"].dof
    dof = split + robot.arms["right"].dof
    rest = plan.task.start.matrix()
    queries = []
    for segment in plan.segments:
        arm, _, what = segment.name.partition(": ")
        holds = [h for h in plan.holds if h.t_start <= (segment.t_start + segment.t_end) / 2 <= h.t_end]
        if what in PATH_SEGMENTS and segment.t_end > segment.t_start:
            a, b = trajectory.at(segment.t_start)[:dof], trajectory.at(segment.t_end)[:dof]
            moving = slice(0, split) if arm == "left" else slice(split, dof)
            held = (holds[0].arm, holds[0].object_in_tcp.matrix()) if holds else None
            joints = dict(zip(trajectory.joint_names, trajectory.at(segment.t_start)))
            queries.append(ArmQuery(arm, a[moving], b[moving], a, joints, held, rest))
        if what == "open":
            # The object rests where the hand that lets go put it (at the goal, or in the other hand).
            rest = plan.task.goal.matrix()
    return queries


class PinCoalValidity:
    """A validity checker as a user writes it: Pinocchio's kinematics and coal's collisions on the
    URDF's geometry, the link pairs twohands' ACM keeps, the obstacles and the object."""

    def __init__(self, robot: twohands.Robot, checker: CollisionChecker, scene: Scene, query: ArmQuery) -> None:
        urdf = str(robot.urdf_path)
        self.model = pin.buildModelFromUrdf(urdf)
        self.data = self.model.createData()
        geometry = pin.buildGeomFromUrdf(self.model, urdf, pin.COLLISION)
        self.index = [self.model.idx_qs[self.model.getJointId(name)] for arm in ("left", "right") for name in robot.arms[arm].joint_names]
        self.q = pin.neutral(self.model)
        for name, value in query.joints.items():
            self.q[self.model.idx_qs[self.model.getJointId(name)]] = value
        allowed = set(checker.allowed_pairs())
        names = [self.model.frames[g.parentFrame].name for g in geometry.geometryObjects]
        robot_count = len(names)
        obstacles = [(o.name, o.shape.model_dump(), o.pose.matrix()) for o in scene.obstacles]
        shape = scene.object.shape.model_dump()
        exempt: set[str] = set()
        if query.held is None:
            obstacles.append(("object", shape, query.rest))
        else:
            arm, object_in_tcp = query.held
            frame_id = self.model.getFrameId(robot.arms[arm].tcp_link)
            frame = self.model.frames[frame_id]
            geometry.addGeometryObject(pin.GeometryObject("object", frame.parentJoint, frame_id, frame.placement * pin.SE3(object_in_tcp), coal_shape(shape)))
            names.append("object")
            exempt = set(robot.arms[arm].gripper_links)
        for name, obstacle_shape, pose in obstacles:
            geometry.addGeometryObject(pin.GeometryObject(name, 0, 0, pin.SE3(pose), coal_shape(obstacle_shape)))
            names.append(name)
        world = set(range(robot_count + (query.held is not None), len(names)))
        for i in range(len(names)):
            for j in range(i + 1, len(names)):
                if i in world and j in world:
                    continue
                pair = tuple(sorted((names[i], names[j])))
                if names[i] == names[j] or pair in allowed or (names[i] == "object" and names[j] in exempt) or (names[j] == "object" and names[i] in exempt):
                    continue
                geometry.addCollisionPair(pin.CollisionPair(i, j))
        self.geometry = geometry
        self.geometry_data = fresh_guesses(pin.GeometryData(geometry))
        self.moving = slice(0, robot.arms["left"].dof) if query.arm == "left" else slice(robot.arms["left"].dof, len(self.index))

    def __call__(self, arm_q: np.ndarray) -> bool:
        dual = self.q.copy()
        dual[self.index[self.moving]] = arm_q
        return not pin.computeCollisions(self.model, self.data, self.geometry, self.geometry_data, dual, True)


class TwohandsValidity:
    """twohands' checker as OMPL's validity checker, with the query's obstacles and object."""

    def __init__(self, robot: twohands.Robot, scene: Scene, query: ArmQuery, base: CollisionChecker) -> None:
        self.checker = base
        self.dual = query.dual_start.copy()
        split = robot.arms["left"].dof
        self.moving = slice(0, split) if query.arm == "left" else slice(split, len(self.dual))

    def __call__(self, arm_q: np.ndarray) -> bool:
        self.dual[self.moving] = arm_q
        return not self.checker.in_collision(self.dual, "exact")


def twohands_checker_for(robot: twohands.Robot, scene: Scene, query: ArmQuery) -> CollisionChecker:
    checker = CollisionChecker(robot, scene, mode="exact")
    if query.held is None:
        pose = ScenePose(position=tuple(float(v) for v in query.rest[:3, 3]), orientation=matrix_to_quaternion(query.rest[:3, :3]))
        checker.set_obstacles([*scene.obstacles, Obstacle(name="object", shape=scene.object.shape, pose=pose)])
    else:
        checker.attach(query.held[0], scene.object.shape.model_dump(), query.held[1])
    return checker


def layout_key(scene: Scene) -> str:
    return str([o.pose.position for o in scene.obstacles])


def ompl_solve(robot: twohands.Robot, query: ArmQuery, is_valid) -> tuple[bool, float, int]:
    """(solved, seconds, validity calls) of RRTConnect + simplification on one arm query."""
    from ompl import base as ob
    from ompl import geometric as og
    arm = robot.arms[query.arm]
    space = ob.RealVectorStateSpace(arm.dof)
    bounds = ob.RealVectorBounds(arm.dof)
    for j in range(arm.dof):
        bounds.setLow(j, float(arm.lower[j]))
        bounds.setHigh(j, float(arm.upper[j]))
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)
    calls = [0]
    buffer = np.empty(arm.dof)

    def validity(state) -> bool:
        calls[0] += 1
        for j in range(arm.dof):
            buffer[j] = state[j]
        return bool(is_valid(buffer))

    setup.setStateValidityChecker(validity)
    setup.getSpaceInformation().setStateValidityCheckingResolution(OMPL_STEP / space.getMaximumExtent())
    start, goal = space.allocState(), space.allocState()
    for j in range(arm.dof):
        start[j], goal[j] = float(query.start[j]), float(query.goal[j])
    setup.setStartAndGoalStates(start, goal)
    setup.setPlanner(og.RRTConnect(setup.getSpaceInformation()))
    began = time.perf_counter()
    solved = bool(setup.solve(OMPL_TIME_LIMIT)) and setup.haveExactSolutionPath()
    if solved:
        setup.simplifySolution()
    return solved, time.perf_counter() - began, calls[0]


def percentile(values: list[float], q: float) -> float:
    return float(np.percentile(values, q)) if values else float("nan")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", type=int, default=200)
    parser.add_argument("--ompl-tasks", type=int, default=40, help="Planned tasks whose arm queries OMPL solves too.")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--quick", action="store_true", help="A few tasks: checks that the benchmark runs.")
    args = parser.parse_args()
    if args.quick:
        args.tasks, args.ompl_tasks = 3, 1
    from ompl import util as ou

    ou.setLogLevel(ou.LOG_ERROR)
    # OMPL's generator takes its seed once, before any sampling.
    ou.RNG.setSeed(args.seed + 1)
    print(f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, twohands {twohands.__version__}")
    robot = twohands.Robot.default()
    reach_map = ReachabilityMap.for_robot(robot, ReachSettings(seed=0), progress=False)
    checkers: dict[str, CollisionChecker] = {}
    results = []
    for kind, data in random_tasks(args.tasks, args.seed):
        scene = Scene.from_dict(data)
        layout = layout_key(scene)
        if layout not in checkers:
            checkers[layout] = CollisionChecker(robot, scene)
        began = time.perf_counter()
        plan = twohands.plan_task(scene, robot=robot, checker=checkers[layout], reach_map=reach_map)
        wall = time.perf_counter() - began
        results.append((kind, scene, plan, wall))
    feasible = [r for r in results if r[2].feasible]
    print(f"\nplanner suite: {len(results)} random tasks (seed {args.seed}), {len(feasible)} planned ({100 * len(feasible) / len(results):.1f}%)")
    for kind in ("left_to_right", "right_to_left", "single"):
        of_kind = [r for r in results if r[0] == kind]
        planned = [r for r in of_kind if r[2].feasible]
        strategies: dict[str, int] = {}
        for r in planned:
            strategies[r[2].strategy] = strategies.get(r[2].strategy, 0) + 1
        print(f"  {kind:<14} {len(planned)}/{len(of_kind)} planned; strategies {strategies}")
    totals = [r[2].timing.total_s for r in feasible]
    print(f"\n{'stage':<36} {'median ms':>10} {'p95 ms':>10}")
    print(f"{'full plan (core, all stages)':<36} {1e3 * percentile(totals, 50):>10.1f} {1e3 * percentile(totals, 95):>10.1f}")
    print(f"{'full plan (Python call, wall)':<36} {1e3 * percentile([r[3] for r in feasible], 50):>10.1f} {1e3 * percentile([r[3] for r in feasible], 95):>10.1f}")
    stage_names = sorted({name for r in feasible for name in r[2].timing.stages})
    for name in stage_names:
        values = [r[2].timing.stages[name] for r in feasible if name in r[2].timing.stages]
        print(f"  {name:<34} {1e3 * percentile(values, 50):>10.1f} {1e3 * percentile(values, 95):>10.1f}")
    handovers = [r[2] for r in feasible if r[2].handover is not None]
    if handovers:
        m = [min(p.handover.manipulability.left, p.handover.manipulability.right) for p in handovers]
        print(f"\nhandover manipulability (the smaller arm's): median {np.median(m):.4f}, min {np.min(m):.4f}")
    durations = [r[2].trajectory.duration for r in feasible]
    print(f"trajectory duration: median {percentile(durations, 50):.1f} s, p95 {percentile(durations, 95):.1f} s")
    lengths = []
    for r in feasible:
        positions = r[2].trajectory.positions()
        lengths.append(float(np.abs(np.diff(positions[:, : robot.arms["left"].dof + robot.arms["right"].dof], axis=0)).max(axis=1).sum()))
    print(f"joint path length (L-inf, both arms): median {percentile(lengths, 50):.1f} rad")
    infeasible = [r for r in results if not r[2].feasible]
    for kind, scene, plan, _ in infeasible[:5]:
        print(f"  not planned: {scene.name} ({kind}): {plan.reason[:200]}")

    # The same arm queries through OMPL's RRTConnect.
    compared = feasible[: args.ompl_tasks]
    rows = {"twohands (IK-BiRRT + shortcut, whole plan)": [], "OMPL RRTConnect + twohands checker": [], "OMPL RRTConnect + Pinocchio/coal (Python)": []}
    solved = {name: 0 for name in rows}
    queries_total = 0
    for _, scene, plan, _ in compared:
        queries = arm_queries(plan, robot)
        queries_total += len(queries)
        rows["twohands (IK-BiRRT + shortcut, whole plan)"].append(plan.timing.total_s)
        solved["twohands (IK-BiRRT + shortcut, whole plan)"] += len(queries)
        for name, make in (
            ("OMPL RRTConnect + twohands checker", lambda q: TwohandsValidity(robot, scene, q, twohands_checker_for(robot, scene, q))),
            ("OMPL RRTConnect + Pinocchio/coal (Python)", lambda q: PinCoalValidity(robot, checkers[layout_key(scene)], scene, q)),
        ):
            total = 0.0
            for query in queries:
                ok, seconds, _ = ompl_solve(robot, query, make(query))
                solved[name] += ok
                total += seconds
            rows[name].append(total)
    if compared:
        print(f"\narm queries of {len(compared)} plans ({queries_total} IK-BiRRT queries), per plan:")
        base = np.asarray(rows["twohands (IK-BiRRT + shortcut, whole plan)"])
        print(f"{'implementation':<48} {'median ms':>10} {'p95 ms':>10} {'solved':>8} {'vs twohands':>12}")
        for name, values in rows.items():
            v = np.asarray(values)
            ratio = np.median(v / base)
            print(f"{name:<48} {1e3 * np.median(v):>10.1f} {1e3 * np.percentile(v, 95):>10.1f} {solved[name]:>8} {ratio:>11.1f}x")
        print("(twohands' row is its whole plan: grasps, Algorithms 1 and 2, every path, shortcuts and timing; OMPL's rows solve only the plan's path queries.)")


if __name__ == "__main__":
    main()
