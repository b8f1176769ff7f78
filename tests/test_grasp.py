"""Grasp sets and SampleGrasps in Python, checked against closed forms, Pinocchio and coal."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import twohands
from twohands.collision import CollisionChecker
from twohands.grasp import GraspSetSettings, grasp_set, resting_grasps

from plan_oracle import PlanOracle
from test_plan_suite import TASKS

BOTTLE = {"type": "cylinder", "radius": 0.035, "length": 0.28}


def test_cylinder_grasps_close_on_its_surface(default_robot: twohands.Robot) -> None:
    grasps = grasp_set(default_robot, "left", BOTTLE)
    settings = GraspSetSettings(side_headings=6, levels=2, end_rolls=3)
    fewer = grasp_set(default_robot, "left", BOTTLE, settings)
    # Side grasps (headings × levels) and end grasps (2 ends × rolls), each with its half-turn twin.
    assert len(fewer) == 2 * (6 * 2 + 2 * 3) and len(grasps) > len(fewer)
    rotations = grasps.tcp_in_object[:, :3, :3]
    assert np.allclose(np.einsum("nji,njk->nik", rotations, rotations), np.eye(3), atol=1e-12)
    closing, tcp = rotations[:, :, 1], grasps.tcp_in_object[:, :3, 3]
    for sign in (1, -1):
        contact = tcp + sign * closing * grasps.width[:, None] / 2
        # On the cylinder's surface: on its side (radius) or on an end face (|z| = half length).
        on_side = np.isclose(np.hypot(contact[:, 0], contact[:, 1]), 0.035, atol=1e-9) & (np.abs(contact[:, 2]) <= 0.14 + 1e-9)
        on_end = np.isclose(np.abs(contact[:, 2]), 0.14, atol=1e-9)
        inside_section = np.hypot(contact[:, 0], contact[:, 1]) <= 0.035 + 1e-9
        assert np.all(on_side | (on_end & inside_section))
    # The palm, 0.05 m behind the TCP along the approach, clears the object (palm_clearance 5 mm).
    palm = tcp - rotations[:, :, 2] * 0.05
    outside = (np.hypot(palm[:, 0], palm[:, 1]) >= 0.035 + 0.005 - 1e-9) | (np.abs(palm[:, 2]) >= 0.14 + 0.005 - 1e-9)
    assert np.all(outside)
    world = np.eye(4)
    world[:3, 3] = [0.5, 0.4, 0.86]
    assert np.allclose(grasps.tcp_poses(world)[:, :3, 3], tcp + world[:3, 3])


def test_an_object_wider_than_the_stroke_has_no_grasps(default_robot: twohands.Robot) -> None:
    assert len(grasp_set(default_robot, "right", {"type": "sphere", "radius": 0.09})) == 0
    with pytest.raises(twohands.TwohandsError, match="grasps.levels"):
        GraspSetSettings(levels=0)


def test_accepted_grasps_reach_the_pose_and_clear_the_scene_by_pinocchio_and_coal(default_robot: twohands.Robot) -> None:
    """Every accepted grasp's joint values put the TCP at the grasp pose (Pinocchio), and the robot
    there touches nothing but the object, and that only with the grasping hand (coal)."""
    scene = TASKS["bottle_left_to_right"].scene()
    checker = CollisionChecker(default_robot, scene)
    start = scene.start.matrix()
    found = resting_grasps(checker, "left", scene.object.shape.model_dump(), start, object_name=scene.object.name)
    assert len(found.accepted) >= 10, found
    assert len(found.accepted) + found.no_ik + found.in_collision == len(found.grasps)
    assert np.all(np.diff(found.manipulability) <= 1e-12), "best manipulability first"
    oracle = PlanOracle(scene, default_robot)
    left = default_robot.arms["left"]
    tcp = oracle.model.getFrameId(left.tcp_link)
    tolerance = np.zeros(len(oracle.pairs))
    tolerance[oracle.gripper_pairs["left"]] = np.inf
    targets = found.grasps.tcp_poses(start)
    for row, q in zip(found.accepted, found.q):
        full = default_robot.full_configuration(left=q)
        index, _, _ = oracle.configuration_map(default_robot.joint_names)
        pin_q = oracle.q(full, index)
        pin.framesForwardKinematics(oracle.model, oracle.data, pin_q)
        assert np.allclose(oracle.data.oMf[tcp].homogeneous, targets[row], atol=1e-6)
        contacts = oracle.contacts(pin_q, start, tolerance)
        assert not contacts, [(oracle.names[oracle.pairs[k][0]], oracle.names[oracle.pairs[k][1]], d) for k, d in contacts]


def test_grasps_in_an_obstacle_are_rejected(default_robot: twohands.Robot) -> None:
    """The bottle sunk halfway into the table: no grasp below the table top is accepted."""
    scene = TASKS["bottle_left_to_right"].scene()
    checker = CollisionChecker(default_robot, scene)
    sunk_pose = scene.start.matrix()
    sunk_pose[2, 3] -= 0.14
    sunk = resting_grasps(checker, "left", BOTTLE, sunk_pose)
    tcp_heights = sunk.grasps.tcp_poses(sunk_pose)[sunk.accepted, 2, 3]
    assert np.all(tcp_heights > 0.72), "no accepted grasp has its TCP under the table top"
    assert len(sunk.accepted) > 0
    # A third of the side grasps' levels lie under the table top once sunk.
    assert np.sum(sunk.grasps.tcp_poses(sunk_pose)[:, 2, 3] < 0.72) >= len(sunk.grasps) // 4
