"""FK, Jacobian and manipulability against Pinocchio, on every shipped robot and on a Baxter config made here."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import twohands

from conftest import ROBOT_KEYS, PinocchioConfiguration, robot_from

SAMPLES = 1000
TOLERANCE = 1e-9


class PinocchioArm:
    """The same arm, computed by Pinocchio from the same URDF."""

    def __init__(self, robot: twohands.Robot, arm: twohands.Arm) -> None:
        self.model = pin.buildModelFromUrdf(str(robot.urdf_path))
        self.data = self.model.createData()
        self.robot = robot
        self.arm = arm
        # The TCP as an operational frame: the tip frame composed with the offset from the tip to the TCP,
        # which twohands reports implicitly as fk(q) relative to the tip link pose.
        q_zero = np.zeros(len(arm.joint_names))
        tip_name = arm.link_names[-1]
        tip_id = self.model.getFrameId(tip_name)
        tip_pose = arm.link_poses(q_zero)[tip_name]
        offset = np.linalg.solve(tip_pose, arm.fk(q_zero))
        tip_frame = self.model.frames[tip_id]
        self.tcp_id = self.model.addFrame(
            pin.Frame("twohands_tcp", tip_frame.parentJoint, tip_id, tip_frame.placement * pin.SE3(offset), pin.FrameType.OP_FRAME)
        )
        self.data = self.model.createData()
        self.v_columns = [self.model.joints[self.model.getJointId(n)].idx_v for n in arm.joint_names]
        self.full_names = robot.joint_names
        self.base_q = robot.fixed_configuration.copy()

    def q(self, arm_q: np.ndarray) -> np.ndarray:
        full = self.base_q.copy()
        full[self.arm.model_q_indices] = arm_q
        q = pin.neutral(self.model)
        for name, value in zip(self.full_names, full):
            joint = self.model.joints[self.model.getJointId(name)]
            if joint.nq == 2:  # continuous joints are (cos, sin) in Pinocchio
                q[joint.idx_q : joint.idx_q + 2] = np.cos(value), np.sin(value)
            else:
                q[joint.idx_q] = value
        return q

    def evaluate(self, arm_q: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        q = self.q(arm_q)
        pin.framesForwardKinematics(self.model, self.data, q)
        pose = self.data.oMf[self.tcp_id].homogeneous
        jacobian = pin.computeFrameJacobian(self.model, self.data, q, self.tcp_id, pin.LOCAL_WORLD_ALIGNED)[:, self.v_columns]
        manipulability = float(np.sqrt(max(np.linalg.det(jacobian @ jacobian.T), 0.0)))
        return pose, jacobian, manipulability


@pytest.mark.parametrize("robot_fixture", ROBOT_KEYS)
@pytest.mark.parametrize("arm_name", ["left", "right"])
def test_batched_kinematics_match_pinocchio(request: pytest.FixtureRequest, robot_fixture: str, arm_name: str) -> None:
    robot = robot_from(request, robot_fixture)
    arm = robot.arms[arm_name]
    oracle = PinocchioArm(robot, arm)
    configurations = arm.random_configurations(SAMPLES, seed=7)
    poses = arm.fk_batch(configurations)
    jacobians = arm.jacobian_batch(configurations)
    manipulability = arm.manipulability_batch(configurations)
    assert poses.shape == (SAMPLES, 4, 4) and jacobians.shape == (SAMPLES, 6, arm.dof) and manipulability.shape == (SAMPLES,)
    worst = np.zeros(3)
    for i, q in enumerate(configurations):
        pose, jacobian, value = oracle.evaluate(q)
        worst = np.maximum(worst, [np.abs(poses[i] - pose).max(), np.abs(jacobians[i] - jacobian).max(), abs(manipulability[i] - value)])
    assert worst.max() < TOLERANCE, f"worst errors (pose, jacobian, manipulability): {worst}"
    # The manipulability values are not all zero: a test on a degenerate sample would prove nothing.
    assert manipulability.max() > 0.01


@pytest.mark.parametrize("robot_fixture", ROBOT_KEYS)
def test_single_calls_match_pinocchio(request: pytest.FixtureRequest, robot_fixture: str) -> None:
    robot = robot_from(request, robot_fixture)
    for arm in robot.arms.values():
        oracle = PinocchioArm(robot, arm)
        for q in arm.random_configurations(50, seed=3):
            pose, jacobian, value = oracle.evaluate(q)
            np.testing.assert_allclose(arm.fk(q), pose, atol=TOLERANCE, rtol=0)
            np.testing.assert_allclose(arm.jacobian(q), jacobian, atol=TOLERANCE, rtol=0)
            assert abs(arm.manipulability(q) - value) < TOLERANCE


@pytest.mark.parametrize("robot_fixture", ROBOT_KEYS)
def test_every_link_pose_matches_pinocchio(request: pytest.FixtureRequest, robot_fixture: str) -> None:
    robot = robot_from(request, robot_fixture)
    model = pin.buildModelFromUrdf(str(robot.urdf_path))
    data = model.createData()
    # Mimic joints (Baxter's and PR2's fingers) are ordinary joints to Pinocchio: it sets them by the URDF's rule.
    pinocchio_q = PinocchioConfiguration(robot, model)
    left, right = robot.arms["left"], robot.arms["right"]
    rng = np.random.default_rng(11)
    for _ in range(20):
        dual_q = np.concatenate([arm.random_configurations(1, int(rng.integers(1 << 30)))[0] for arm in (left, right)])
        q_full = robot.full_configuration(dual_q[: left.dof], dual_q[left.dof :])
        pin.framesForwardKinematics(model, data, pinocchio_q(dual_q))
        poses = robot.link_poses(q_full)
        assert len(poses) == len(robot.link_names)
        for link, pose in poses.items():
            frame = model.getFrameId(link, pin.FrameType.BODY)
            np.testing.assert_allclose(pose, data.oMf[frame].homogeneous, atol=TOLERANCE, rtol=0, err_msg=link)


def test_threads_give_identical_results(default_robot: twohands.Robot) -> None:
    arm = default_robot.arms["left"]
    configurations = arm.random_configurations(5000, seed=1)
    serial = arm.manipulability_batch(configurations, threads=1)
    np.testing.assert_array_equal(serial, arm.manipulability_batch(configurations, threads=0))
    np.testing.assert_array_equal(serial, arm.manipulability_batch(configurations, threads=2))
    np.testing.assert_array_equal(arm.fk_batch(configurations, threads=1), arm.fk_batch(configurations))
