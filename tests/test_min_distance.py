"""``min_distance`` against coal, with objects held in one hand and in both.

``min_distance`` must measure every pair that ``in_collision`` checks: the robot's pairs that the
allowed-collision matrix keeps, its moving links against the obstacles, and each held object
against the obstacles, the static links (torso, arm mounts), the other arm, its own arm's
non-gripper links and the other held object. The reference is coal (through Pinocchio for the
robot), on the same pairs; held objects are coal shapes placed at the TCP pose.
"""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin
import pytest

import twohands
from twohands.collision import CollisionChecker

from test_collision_oracle import CoalOracle, coal_shape, default_robot_shelf_scene, sample_configurations

TOLERANCE = 1e-3  # m: the issue's bound on |twohands - coal|
NEAR = 0.05  # m: a configuration is "near" a part when coal's distance to it is below this

# The reproducer of the issue: a cylinder in the right hand, close to the torso column.
CYLINDER = {"type": "cylinder", "radius": 0.03, "length": 0.20}
CYLINDER_IN_TCP = np.array([[0.0, 0, 1, 0], [0, 1, 0, 0], [-1, 0, 0, 0.015], [0, 0, 0, 1]])
BOX = {"type": "box", "size": [0.05, 0.04, 0.12]}
BOX_IN_TCP = np.array([[1.0, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.06], [0, 0, 0, 1]])
HELD = {"left": (BOX, BOX_IN_TCP), "right": (CYLINDER, CYLINDER_IN_TCP)}


class HeldObjectOracle:
    """coal distances of held objects to everything they are checked against."""

    def __init__(self, robot: twohands.Robot, oracle: CoalOracle, obstacles, held: dict) -> None:
        self.robot, self.oracle, self.held = robot, oracle, held
        self.shapes = {arm: coal_shape(shape) for arm, (shape, _) in held.items()}
        geometry = pin.buildGeomFromUrdf(oracle.model, str(robot.urdf_path), pin.COLLISION)
        self.robot_geometry = geometry
        self.robot_data = pin.GeometryData(geometry)
        self.links = [oracle.model.frames[g.parentFrame].name for g in geometry.geometryObjects]
        self.obstacles = [(item.name, coal_shape(item.shape.model_dump()), item.pose.matrix()) for item in obstacles]

    def object_pose(self, arm: str, dual_q: np.ndarray) -> np.ndarray:
        split = self.robot.arms["left"].dof
        q_arm = dual_q[:split] if arm == "left" else dual_q[split:]
        return self.robot.arms[arm].fk(q_arm) @ self.held[arm][1]

    def distances(self, dual_q: np.ndarray) -> list[tuple[float, str, str]]:
        """(distance, object, other part) for every pair a held object is checked in."""
        pin.updateGeometryPlacements(self.oracle.model, self.oracle.data, self.robot_geometry, self.robot_data, self.oracle.q(dual_q))
        poses = {arm: self.object_pose(arm, dual_q) for arm in self.held}
        out = []
        request, result = coal.DistanceRequest(), coal.DistanceResult()
        for arm, pose in poses.items():
            placement = coal.Transform3s(pose[:3, :3], pose[:3, 3])
            others = [(name, shape, coal.Transform3s(m[:3, :3], m[:3, 3])) for name, shape, m in self.obstacles]
            gripper = set(self.robot.arms[arm].gripper_links)
            for link, obj, placed in zip(self.links, self.robot_geometry.geometryObjects, self.robot_data.oMg):
                if link not in gripper:
                    others.append((link, obj.geometry, coal.Transform3s(placed.rotation, placed.translation)))
            if arm == "left" and "right" in poses:
                m = poses["right"]
                others.append(("object_right", self.shapes["right"], coal.Transform3s(m[:3, :3], m[:3, 3])))
            for name, shape, other in others:
                result.clear()
                out.append((coal.distance(self.shapes[arm], placement, shape, other, request, result), f"object_{arm}", name))
        return out


@pytest.fixture(scope="module")
def setting(default_robot: twohands.Robot):
    obstacles = list(twohands.Scene.default().obstacles) + default_robot_shelf_scene()
    checker = CollisionChecker(default_robot)
    checker.set_obstacles(obstacles)
    return checker, CoalOracle(default_robot, checker, obstacles), obstacles


def test_the_issue_reproducer_measures_the_held_object_against_the_torso(default_robot: twohands.Robot) -> None:
    checker = CollisionChecker(default_robot)
    checker.attach("right", CYLINDER, CYLINDER_IN_TCP)
    q = np.array([2.2462, 0.5816, -1.7722, -0.0773, 1.0590, -0.9953, -0.7480, -2.6627, 0.4278, 2.1420, 1.0899, 0.9597, -0.5133, -1.6685])
    distance, pair = checker.min_distance(q)
    assert pair == ("object", "torso") and distance == pytest.approx(0.0092, abs=2e-4)


@pytest.mark.parametrize("hands", [("left",), ("right",), ("left", "right")])
def test_min_distance_agrees_with_coal_with_held_objects(default_robot: twohands.Robot, setting, hands: tuple) -> None:
    checker, oracle, obstacles = setting
    held = {arm: HELD[arm] for arm in hands}
    objects = HeldObjectOracle(default_robot, oracle, obstacles, held)
    try:
        for arm, (shape, in_tcp) in held.items():
            checker.attach(arm, shape, in_tcp, name=f"object_{arm}")
        q, _ = sample_configurations(default_robot, obstacles, 7000, seed=7 + len(hands) + hands[0].startswith("r"))
        candidates = q[~checker.check_batch(q, "exact")]
        object_pairs = [objects.distances(x) for x in candidates]
        # Half the sample has a held object within NEAR of something (coal's distances choose,
        # not twohands'), half is as sampled.
        near = np.array([min(d for d, _, _ in pairs) < NEAR for pairs in object_pairs])
        chosen = np.concatenate([np.flatnonzero(near)[:350], np.flatnonzero(~near)])[:700]
        assert len(chosen) >= 680, f"only {len(chosen)} free configurations sampled"
        errors, near_obstacle, near_torso, object_closest = [], 0, 0, 0
        static_links = {body.name for body in checker.sphere_report() if not body.moving}
        obstacle_names = {item.name for item in obstacles}
        for i in chosen:
            x, pairs = candidates[i], object_pairs[i]
            distance, pair = checker.min_distance(x)
            reference = min(oracle.distance(x), min(d for d, _, _ in pairs))
            errors.append(distance - reference)
            near_obstacle += any(d < NEAR and other in obstacle_names for d, _, other in pairs)
            near_torso += any(d < NEAR and other in static_links for d, _, other in pairs)
            object_closest += pair is not None and pair[0].startswith("object_")
        errors = np.abs(errors)
        worst = int(np.argmax(errors))
        assert errors.max() <= TOLERANCE, f"|twohands - coal| up to {errors.max():.4f} m (configuration {worst}: {checker.min_distance(candidates[chosen[worst]])})"
        # The sample must exercise the pairs of the issue: held objects near obstacles and near the
        # static links, and held objects as the closest pair.
        assert near_obstacle >= 30 and near_torso >= 10 and object_closest >= 10, (near_obstacle, near_torso, object_closest)
    finally:
        for arm in hands:
            checker.detach(arm)
