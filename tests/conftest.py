from __future__ import annotations

import glob
import os
import sys
from pathlib import Path

import pytest
import yaml

import twohands


class PinocchioConfiguration:
    """twohands' dual configuration (left arm, then right arm) as a Pinocchio q of `model` (built from
    the robot's URDF); the other joints stay at twohands' fixed configuration (fingers, head)."""

    def __init__(self, robot: twohands.Robot, model) -> None:
        import numpy as np

        self.model = model
        self.base = robot.fixed_configuration.copy()
        self.left, self.right = robot.arms["left"].model_q_indices, robot.arms["right"].model_q_indices
        self.split = robot.arms["left"].dof
        joints = [model.joints[model.getJointId(name)] for name in robot.joint_names]
        assert all(joint.nq == 1 for joint in joints), "continuous joints would need (cos, sin)"
        self.q_index = np.array([joint.idx_q for joint in joints])

    def __call__(self, dual_q):
        import pinocchio as pin

        full = self.base.copy()
        full[self.left] = dual_q[: self.split]
        full[self.right] = dual_q[self.split :]
        q = pin.neutral(self.model)
        q[self.q_index] = full
        return q


def example_robot_data_dir() -> Path:
    """Robots of the example-robot-data pip package (it has no loader, so find them by path)."""
    for entry in sys.path:
        candidate = Path(entry) / "cmeel.prefix" / "share" / "example-robot-data" / "robots"
        if candidate.is_dir():
            return candidate
    matches = glob.glob(os.path.join(sys.prefix, "**", "example-robot-data", "robots"), recursive=True)
    if matches:
        return Path(matches[0])
    raise RuntimeError("example-robot-data is not installed; it is a dev dependency (uv sync --extra dev)")


BAXTER_CONFIG = {
    "name": "baxter",
    "arms": {
        # The left arm ends at a tip link with an explicit TCP offset, the right at a TCP link of the URDF,
        # so both ways of naming the TCP are checked against Pinocchio.
        "left": {
            "base_link": "left_arm_mount",
            "tip_link": "left_hand_link",
            "tcp_offset": {"xyz": [0.0, 0.01, 0.12], "rpy": [0.1, -0.2, 0.3]},
            "gripper": {"links": ["left_gripper_base_link", "l_gripper_l_finger", "l_gripper_r_finger"],
                        "finger_joints": ["l_gripper_l_finger_joint", "l_gripper_r_finger_joint"]},
        },
        "right": {"base_link": "right_arm_mount", "tcp_link": "right_gripper"},
    },
}


@pytest.fixture(scope="session")
def default_robot() -> twohands.Robot:
    return twohands.Robot.default()


@pytest.fixture(scope="session")
def baxter_urdf() -> Path:
    return example_robot_data_dir() / "baxter_description" / "urdf" / "baxter.urdf"


@pytest.fixture(scope="session")
def baxter_config_path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("baxter") / "baxter.yaml"
    path.write_text(yaml.safe_dump(BAXTER_CONFIG, sort_keys=False))
    return path


@pytest.fixture(scope="session")
def baxter(baxter_urdf: Path, baxter_config_path: Path) -> twohands.Robot:
    return twohands.Robot.from_urdf(baxter_urdf, baxter_config_path)


@pytest.fixture(scope="session", autouse=True)
def isolated_cache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Maps built by the tests go to a temporary cache, never the user's."""
    path = tmp_path_factory.mktemp("cache")
    os.environ["TWOHANDS_CACHE_DIR"] = str(path)
    return path


@pytest.fixture(scope="session")
def default_map(default_robot: twohands.Robot) -> twohands.ReachabilityMap:
    """The default map (default settings), as the CLI and the demo use it."""
    return twohands.ReachabilityMap.for_robot(default_robot, twohands.ReachSettings(), progress=False)
