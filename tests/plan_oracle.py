"""A plan checked densely against Pinocchio and coal, apart from twohands' own checker and kinematics.

``check_plan(plan, scene, robot)`` returns the violations it finds (an empty list: the plan is ok).
Pinocchio computes the forward kinematics of the full URDF (arm and finger joints as the
trajectory gives them), coal the contacts; the object is placed as the plan's ``holds`` say
(TCP link pose ∘ ``object_in_tcp`` while held; outside any hold it rests where it was last put,
at ``scene.start`` until the first hold). What is checked:

* collisions, at states of the linearly interpolated trajectory no farther apart than
  ``JOINT_STEP`` (0.5°) in any revolute joint and ``FINGER_STEP`` in any prismatic one (every point
  of the trajectory is within that step of a checked state): robot links against each other,
  robot against obstacles, robot against the object, object against obstacles. A pair collides
  when coal's signed distance is below ``-PENETRATION`` (contacts within 0.1 mm are allowed).
  Link pairs that are adjacent in Pinocchio's kinematic tree, or rigidly attached to the same
  joint, are not compared; every other pair is, so this is stricter than twohands' sampled ACM
  (its "never" and "always" pairs are checked too). Allowed: the holding arm's gripper links
  touching the object while it holds it, and during that arm's "approach", "retreat", "close"
  and "open" segments; the object sunk up to ``SUPPORT_PENETRATION`` into an obstacle it rests on
  (one it touches at a rest pose) during the "lift" and "place" segments and while resting;
* joint positions within the URDF's limits; finite-difference velocities within the URDF's
  limits and accelerations within the robot config's ``acceleration_limits`` (twice the velocity
  limit where none is given, fingers included), each with ``RATE_TOLERANCE`` for the sampling;
* the trajectory starts and ends at the robot config's ``home``; where a hold begins the object
  is where it was (it never jumps), two holds in force together agree on the object's pose, and
  the object's final pose is within ``GOAL_POSITION`` and ``GOAL_ANGLE`` of ``scene.goal``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin

import twohands
from twohands.plan import Hold, Plan
from twohands.scene import Scene

from conftest import example_robot_data_dir, urdf_mimics
from test_collision_oracle import coal_shape, fresh_guesses, pinocchio_adjacent

JOINT_STEP = np.deg2rad(0.5)  # rad, revolute joints between checked states
FINGER_STEP = 2e-4  # m, prismatic joints between checked states
PENETRATION = 1e-4  # m: a pair collides when coal's signed distance is below -PENETRATION
SUPPORT_CONTACT = 1e-3  # m: an obstacle this close to the object at a rest pose is its support
SUPPORT_PENETRATION = 1e-3  # m the object may sink into its support while lifted, placed or resting
RATE_TOLERANCE = 0.05  # relative, on velocity and acceleration limits (finite differences)
LIMIT_TOLERANCE = 1e-9  # rad or m, on position limits and on the home configuration's rounding
HOME_TOLERANCE = 1e-6  # rad
GOAL_POSITION = 1e-3  # m
GOAL_ANGLE = np.deg2rad(0.5)  # rad
HOLD_GRIPPER_SEGMENTS = ("approach", "retreat", "close", "open")
SUPPORT_SEGMENTS = ("lift", "place")


def srdf_disabled(path) -> set[tuple[str, str]]:
    """The link pairs an SRDF's ``disable_collisions`` elements name, read apart from twohands."""
    import xml.etree.ElementTree as ElementTree

    root = ElementTree.parse(path).getroot()
    return {tuple(sorted((item.get("link1"), item.get("link2")))) for item in root.iter("disable_collisions")}


def pose_error(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """Distance [m] and rotation angle [rad] between two homogeneous transforms."""
    cosine = (np.trace(a[:3, :3].T @ b[:3, :3]) - 1.0) / 2.0
    return float(np.linalg.norm(a[:3, 3] - b[:3, 3])), float(np.arccos(np.clip(cosine, -1.0, 1.0)))


def object_geometry(shape: dict, base_dir: str | None) -> coal.CollisionGeometry:
    if shape["type"] != "mesh":
        return coal_shape(shape)
    path = Path(shape["path"])
    if not path.is_absolute():
        path = Path(base_dir or ".") / path
    return coal.MeshLoader().load(str(path), np.asarray(shape.get("scale", (1.0, 1.0, 1.0)), dtype=float))


@dataclass(frozen=True)
class Piece:
    """A span of the trajectory in which the same contacts are allowed and the object is placed the same way."""

    t_start: float
    t_end: float
    #: The holds in force (none: the object rests at ``rest``).
    holds: tuple[Hold, ...]
    rest: np.ndarray
    #: Arms whose gripper may touch the object.
    gripper_arms: frozenset[str]
    supported: bool
    label: str


class PlanOracle:
    """The scene's robot, obstacles and object in Pinocchio and coal, with every pair that can collide."""

    def __init__(self, scene: Scene, robot: twohands.Robot) -> None:
        self.scene = scene
        self.robot = robot
        urdf = str(robot.urdf_path)
        self.model = pin.buildModelFromUrdf(urdf)
        self.data = self.model.createData()
        geometry = pin.buildGeomFromUrdf(self.model, urdf, pin.COLLISION, package_dirs=[str(example_robot_data_dir().parent.parent)])
        robot_count = len(geometry.geometryObjects)
        link = [self.model.frames[g.parentFrame].name for g in geometry.geometryObjects]
        adjacent = pinocchio_adjacent(self.model, set(link))
        self.obstacle_index = {}
        for item in scene.obstacles:
            shape = object_geometry(item.shape.model_dump(), scene.base_dir)
            self.obstacle_index[item.name] = geometry.addGeometryObject(pin.GeometryObject(item.name, 0, 0, pin.SE3(item.pose.matrix()), shape))
        self.object = geometry.addGeometryObject(pin.GeometryObject(scene.object.name, 0, 0, pin.SE3.Identity(), object_geometry(scene.object.shape.model_dump(), scene.base_dir)))
        self.names = link + [g.name for g in geometry.geometryObjects[robot_count:]]
        self.robot_links = set(link)
        objects = geometry.geometryObjects
        # The pairs the robot's own SRDF disables (its vendor's word, read apart from twohands).
        disabled = srdf_disabled(robot.srdf_path) if getattr(robot, "srdf_path", None) else set()
        pairs = []
        for i in range(robot_count):
            for j in range(i + 1, robot_count):
                key = tuple(sorted((link[i], link[j])))
                if objects[i].parentJoint != objects[j].parentJoint and key not in adjacent and key not in disabled:
                    pairs.append((i, j))
        # Every robot link (static ones too: an obstacle may be put into the torso) with every
        # obstacle and the object, and the object with every obstacle.
        pairs += [(i, j) for i in range(robot_count) for j in range(robot_count, len(objects))]
        pairs += [(index, self.object) for index in self.obstacle_index.values()]
        for i, j in pairs:
            geometry.addCollisionPair(pin.CollisionPair(i, j))
        self.geometry = geometry
        self.geometry_data = fresh_guesses(pin.GeometryData(geometry))
        self.pairs = pairs
        self.gripper_pairs = {
            arm_name: [k for k, (i, j) in enumerate(pairs) if j == self.object and self.names[i] in arm.gripper_links] for arm_name, arm in robot.arms.items()
        }
        self.object_obstacle_pairs = {self.names[i]: k for k, (i, j) in enumerate(pairs) if j == self.object and i in self.obstacle_index.values()}
        # Joints outside the trajectory stay at the robot config's values (fixed joints, fingers open);
        # continuous joints are (cos, sin) pairs in Pinocchio; mimic joints follow the URDF's rule.
        joints = [self.model.joints[self.model.getJointId(name)] for name in robot.joint_names]
        self.continuous_q = np.array([joint.idx_q for joint in joints if joint.nq == 2], dtype=int)
        self.base_q = pin.neutral(self.model)
        self._place(self.base_q, np.array([joint.idx_q for joint in joints]), robot.fixed_configuration)
        self.mimic_rules = [
            (self.model.joints[self.model.getJointId(name)].idx_q, self.model.joints[self.model.getJointId(leader)].idx_q, multiplier, offset)
            for name, (leader, multiplier, offset) in urdf_mimics(robot.urdf_path).items()
            if self.model.existJointName(name)
        ]
        self.held_by_config = set(robot.joint_names) - {name for arm in robot.arms.values() for name in arm.joint_names + arm.finger_joints}

    def _place(self, q: np.ndarray, index: np.ndarray, values: np.ndarray) -> None:
        continuous = np.isin(index, self.continuous_q)
        q[index[~continuous]] = values[~continuous]
        q[index[continuous]] = np.cos(values[continuous])
        q[index[continuous] + 1] = np.sin(values[continuous])

    def configuration_map(self, joint_names: list[str]) -> tuple[np.ndarray, np.ndarray, list[str]]:
        """The Pinocchio q index of each trajectory column, which columns are prismatic, and the
        model's actuated joints the trajectory leaves out."""
        index, prismatic = [], []
        for name in joint_names:
            if not self.model.existJointName(name):
                raise ValueError(f"trajectory joint {name!r} is not a joint of {self.robot.urdf_path}")
            joint = self.model.joints[self.model.getJointId(name)]
            index.append(joint.idx_q)
            prismatic.append(joint.shortname().startswith("JointModelP"))
        mimics = set(urdf_mimics(self.robot.urdf_path))
        missing = [
            name
            for name in (self.model.names[j] for j in range(1, self.model.njoints) if self.model.joints[j].nq > 0)
            if name not in joint_names and name not in mimics and name not in self.held_by_config
        ]
        return np.asarray(index), np.asarray(prismatic), missing

    def q(self, row: np.ndarray, index: np.ndarray) -> np.ndarray:
        q = self.base_q.copy()
        self._place(q, index, np.asarray(row, dtype=float))
        for mimic, leader, multiplier, offset in self.mimic_rules:
            q[mimic] = multiplier * q[leader] + offset
        return q

    def tcp_pose(self, hold: Hold) -> np.ndarray:
        """The hold's TCP link pose at the configuration last given to ``place``."""
        frame = self.model.getFrameId(hold.tcp_link)
        if frame >= len(self.model.frames):
            raise ValueError(f"hold: tcp_link {hold.tcp_link!r} is not a frame of {self.robot.urdf_path}")
        return self.data.oMf[frame].homogeneous

    def object_poses(self, q: np.ndarray, holds: tuple[Hold, ...]) -> list[np.ndarray]:
        """The object's pose as each hold gives it, at ``q``."""
        pin.framesForwardKinematics(self.model, self.data, q)
        return [self.tcp_pose(hold) @ hold.object_in_tcp.matrix() for hold in holds]

    def contacts(self, q: np.ndarray, object_pose: np.ndarray, tolerance: np.ndarray) -> list[tuple[int, float]]:
        """Active pairs deeper than their tolerance, with coal's signed distance."""
        pin.framesForwardKinematics(self.model, self.data, q)
        pin.updateGeometryPlacements(self.model, self.data, self.geometry, self.geometry_data)
        self.geometry_data.oMg[self.object] = pin.SE3(object_pose)
        if not pin.computeCollisions(self.geometry, self.geometry_data, False):
            return []
        found = []
        for k, result in enumerate(self.geometry_data.collisionResults):
            if self.geometry_data.activeCollisionPairs[k] and result.isCollision():
                distance = pin.computeDistance(self.geometry, self.geometry_data, k).min_distance
                if distance < -tolerance[k]:
                    found.append((k, distance))
        return found

    def supports(self, rest: np.ndarray) -> set[str]:
        """Obstacles within SUPPORT_CONTACT of the object at a rest pose."""
        shape = self.geometry.geometryObjects[self.object].geometry
        placed = coal.Transform3s(rest[:3, :3], rest[:3, 3])
        out = set()
        for name, index in self.obstacle_index.items():
            item = self.geometry.geometryObjects[index]
            result = coal.DistanceResult()
            coal.distance(shape, placed, item.geometry, coal.Transform3s(item.placement.rotation, item.placement.translation), coal.DistanceRequest(), result)
            if result.min_distance < SUPPORT_CONTACT:
                out.add(name)
        return out


def dense_states(times: np.ndarray, positions: np.ndarray, prismatic: np.ndarray, t_start: float, t_end: float) -> tuple[np.ndarray, np.ndarray]:
    """States of the linearly interpolated trajectory on [t_start, t_end], each within one step
    (JOINT_STEP, FINGER_STEP) of the previous one in every joint, and every point of the
    trajectory in between within one step of the previous checked state."""
    inside = (times > t_start) & (times < t_end)
    t = np.concatenate([[t_start], times[inside], [t_end]])
    q = np.column_stack([np.interp(t, times, positions[:, j]) for j in range(positions.shape[1])])
    step = np.where(prismatic, FINGER_STEP, JOINT_STEP)
    # Subdivide so that neighbours are within one step, then keep the states where the run from
    # the last kept state would leave the step's box (a box is convex, so the segments within do not).
    counts = np.maximum(1, np.ceil((np.abs(np.diff(q, axis=0)) / step).max(axis=1, initial=0.0)).astype(int))
    fractions = [np.arange(n) / n for n in counts]
    dense_t = np.concatenate([t[k] + (t[k + 1] - t[k]) * f for k, f in enumerate(fractions)] + [t[-1:]])
    dense_q = np.concatenate([q[k] + (q[k + 1] - q[k]) * f[:, None] for k, f in enumerate(fractions)] + [q[-1:]])
    kept, anchor = [0], dense_q[0]
    for k in range(1, len(dense_q)):
        if (np.abs(dense_q[k] - anchor) > step).any():
            kept.append(k - 1)
            anchor = dense_q[k - 1]
    if kept[-1] != len(dense_q) - 1:
        kept.append(len(dense_q) - 1)
    kept = np.unique(kept)
    return dense_t[kept], dense_q[kept]


def _segment_names(plan: Plan, t: float) -> list[str]:
    return [s.name for s in plan.segments if s.t_start <= t <= s.t_end]


def pieces(plan: Plan, oracle: PlanOracle, times: np.ndarray, positions: np.ndarray, index: np.ndarray) -> list[Piece]:
    """The trajectory cut at every segment's and hold's ends."""
    cuts = {times[0], times[-1]} | {s.t_start for s in plan.segments} | {s.t_end for s in plan.segments}
    cuts |= {h.t_start for h in plan.holds} | {h.t_end for h in plan.holds}
    cuts = sorted(c for c in cuts if times[0] <= c <= times[-1])
    out = []
    rest = oracle.scene.start.matrix()
    for a, b in zip(cuts, cuts[1:]):
        if b <= a:
            continue
        middle = (a + b) / 2
        holds = tuple(h for h in plan.holds if h.t_start <= middle <= h.t_end)
        finished = [h for h in plan.holds if h.t_end <= a]
        if not holds and finished:
            last = max(finished, key=lambda h: h.t_end)
            row = np.array([np.interp(last.t_end, times, positions[:, j]) for j in range(positions.shape[1])])
            rest = oracle.object_poses(oracle.q(row, index), (last,))[0]
        segments = _segment_names(plan, middle)
        gripper_arms = {h.arm for h in holds} | {
            arm for arm in oracle.robot.arms for name in segments for kind in HOLD_GRIPPER_SEGMENTS if name == f"{arm}: {kind}"
        }
        supported = not holds or any(name == f"{arm}: {kind}" for arm in oracle.robot.arms for name in segments for kind in SUPPORT_SEGMENTS)
        label = ", ".join(segments) or "no segment"
        out.append(Piece(a, b, holds, rest, frozenset(gripper_arms), supported, label))
    return out


def check_limits(plan: Plan, oracle: PlanOracle, times: np.ndarray, positions: np.ndarray, index: np.ndarray) -> list[str]:
    model, names = oracle.model, plan.trajectory.joint_names
    out = []
    lower, upper = model.lowerPositionLimit[index].copy(), model.upperPositionLimit[index].copy()
    # Continuous joints have no position limits.
    lower[np.isin(index, oracle.continuous_q)], upper[np.isin(index, oracle.continuous_q)] = -np.inf, np.inf
    for j in np.flatnonzero((positions < lower - LIMIT_TOLERANCE).any(axis=0) | (positions > upper + LIMIT_TOLERANCE).any(axis=0)):
        k = int(np.argmax(np.maximum(lower[j] - positions[:, j], positions[:, j] - upper[j])))
        out.append(f"position: {names[j]} = {positions[k, j]:.6g} at t = {times[k]:.3f} s, outside the URDF's [{lower[j]:.6g}, {upper[j]:.6g}]")
    velocity_limit = np.array([model.velocityLimit[model.joints[model.getJointId(n)].idx_v] for n in names])
    acceleration_limit = 2.0 * velocity_limit
    for arm in oracle.robot.arms.values():
        if arm.acceleration_limits is not None:
            for name, limit in zip(arm.joint_names, arm.acceleration_limits):
                acceleration_limit[names.index(name)] = limit
    dt = np.diff(times)
    dq = np.diff(positions, axis=0)
    jumps = np.flatnonzero((dt <= 0) & (np.abs(dq) > LIMIT_TOLERANCE).any(axis=1))
    if jumps.size:
        out.append(f"velocity: the positions jump at t = {times[jumps[0]]:.3f} s ({jumps.size} samples with no time between them)")
    moving = dt > 0
    velocity = dq[moving] / dt[moving, None]
    t_mid = ((times[:-1] + times[1:]) / 2)[moving]
    acceleration = np.diff(velocity, axis=0) / (np.diff(t_mid)[:, None])
    for kind, values, limit, stamps in (("velocity", velocity, velocity_limit, t_mid), ("acceleration", acceleration, acceleration_limit, t_mid[1:])):
        ratio = np.abs(values) / limit
        for j in np.flatnonzero((ratio > 1.0 + RATE_TOLERANCE).any(axis=0)):
            k = int(np.argmax(ratio[:, j]))
            out.append(f"{kind}: {names[j]} at {values[k, j]:.4g} near t = {stamps[k]:.3f} s, {ratio[k, j]:.2f}× its limit {limit[j]:.4g}")
    return out


def check_home(plan: Plan, oracle: PlanOracle, positions: np.ndarray) -> list[str]:
    out = []
    names = plan.trajectory.joint_names
    for arm_name, arm in oracle.robot.arms.items():
        columns = [names.index(n) for n in arm.joint_names]
        for where, row in (("starts", positions[0]), ("ends", positions[-1])):
            error = np.abs(row[columns] - arm.home).max()
            if error > HOME_TOLERANCE:
                out.append(f"home: the {arm_name} arm {where} {error:.3g} rad from its home {list(arm.home)}")
    return out


def check_collisions(oracle: PlanOracle, pieces_: list[Piece], times: np.ndarray, positions: np.ndarray, index: np.ndarray, prismatic: np.ndarray) -> tuple[list[str], int]:
    """Violations, and the number of states checked."""
    first: dict[tuple[str, str], tuple[float, float, str]] = {}
    count: dict[tuple[str, str], int] = {}
    agreement: list[str] = []
    checked = 0
    data = oracle.geometry_data
    supports = set()
    for piece in pieces_:
        if not piece.holds:
            supports |= oracle.supports(piece.rest)
    for piece in pieces_:
        tolerance = np.full(len(oracle.pairs), PENETRATION)
        for k in range(len(oracle.pairs)):
            data.activateCollisionPair(k)
        for arm in piece.gripper_arms:
            for k in oracle.gripper_pairs[arm]:
                data.deactivateCollisionPair(k)
        if piece.supported:
            for name in supports:
                tolerance[oracle.object_obstacle_pairs[name]] = SUPPORT_PENETRATION
        t_states, q_states = dense_states(times, positions, prismatic, piece.t_start, piece.t_end)
        checked += len(t_states)
        for t, row in zip(t_states, q_states):
            q = oracle.q(row, index)
            poses = oracle.object_poses(q, piece.holds) if piece.holds else [piece.rest]
            if len(poses) == 2:
                distance, angle = pose_error(*poses)
                if distance > GOAL_POSITION or angle > GOAL_ANGLE:
                    agreement.append(f"exchange: at t = {t:.3f} s ({piece.label}) the two holds place the object {distance * 1e3:.2f} mm and {np.rad2deg(angle):.2f}° apart")
            for k, distance in oracle.contacts(q, poses[0], tolerance):
                pair = oracle.names[oracle.pairs[k][0]], oracle.names[oracle.pairs[k][1]]
                count[pair] = count.get(pair, 0) + 1
                if pair not in first or distance < first[pair][1]:
                    first[pair] = (t, distance, piece.label)
    out = [
        f"collision: {a} - {b} in {count[(a, b)]} checked states, deepest {-d * 1e3:.2f} mm at t = {t:.3f} s ({label})" for (a, b), (t, d, label) in first.items()
    ]
    return out + agreement[:5], checked


def check_object(plan: Plan, oracle: PlanOracle, times: np.ndarray, positions: np.ndarray, index: np.ndarray) -> list[str]:
    """The object never jumps where a hold begins, and ends at the goal."""
    out = []

    def at(t: float, holds: tuple[Hold, ...]) -> list[np.ndarray]:
        row = np.array([np.interp(t, times, positions[:, j]) for j in range(positions.shape[1])])
        return oracle.object_poses(oracle.q(row, index), holds)

    pose = oracle.scene.start.matrix()
    for hold in sorted(plan.holds, key=lambda h: h.t_start):
        holding = tuple(h for h in plan.holds if h is not hold and h.t_start <= hold.t_start <= h.t_end)
        before = at(hold.t_start, holding[:1])[0] if holding else pose
        taken = at(hold.t_start, (hold,))[0]
        distance, angle = pose_error(before, taken)
        if distance > GOAL_POSITION or angle > GOAL_ANGLE:
            out.append(f"hold: the {hold.arm} arm takes the object at t = {hold.t_start:.3f} s {distance * 1e3:.2f} mm and {np.rad2deg(angle):.2f}° from where it is")
        if not any(h.t_start <= hold.t_end < h.t_end for h in plan.holds if h is not hold):
            pose = at(hold.t_end, (hold,))[0]
    if not plan.holds:
        out.append("hold: the plan never holds the object")
    distance, angle = pose_error(pose, oracle.scene.goal.matrix())
    if distance > GOAL_POSITION or angle > GOAL_ANGLE:
        out.append(f"goal: the object ends {distance * 1e3:.2f} mm and {np.rad2deg(angle):.2f}° from scene.goal (at most {GOAL_POSITION * 1e3:g} mm, {np.rad2deg(GOAL_ANGLE):g}°)")
    return out


@dataclass
class PlanCheck:
    violations: list[str]
    #: How many states the collision check visited.
    states: int


def inspect_plan(plan: Plan, scene: Scene, robot: twohands.Robot) -> PlanCheck:
    """``check_plan`` with the number of states it checked."""
    if plan.trajectory is None or len(plan.trajectory.time) < 2:
        return PlanCheck([f"trajectory: a {plan.strategy} plan without a trajectory of two samples or more"], 0)
    oracle = PlanOracle(scene, robot)
    times = np.asarray(plan.trajectory.time, dtype=float)
    positions = plan.trajectory.positions()
    index, prismatic, missing = oracle.configuration_map(plan.trajectory.joint_names)
    violations = [f"trajectory: leaves out the actuated joints {missing}"] if missing else []
    for hold in plan.holds:
        if not times[0] <= hold.t_start <= hold.t_end <= times[-1]:
            violations.append(f"hold: the {hold.arm} arm's hold [{hold.t_start}, {hold.t_end}] is not within the trajectory's [{times[0]}, {times[-1]}]")
    violations += check_limits(plan, oracle, times, positions, index)
    violations += check_home(plan, oracle, positions)
    violations += check_object(plan, oracle, times, positions, index)
    collisions, states = check_collisions(oracle, pieces(plan, oracle, times, positions, index), times, positions, index, prismatic)
    return PlanCheck(violations + collisions, states)


def check_plan(plan: Plan, scene: Scene, robot: twohands.Robot) -> list[str]:
    """The plan's violations (empty: it passes); see the module's docstring for what is checked."""
    return inspect_plan(plan, scene, robot).violations
