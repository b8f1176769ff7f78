from __future__ import annotations

import glob
import os
import sys
from pathlib import Path

import pytest
import yaml

import twohands


def urdf_mimics(urdf: Path) -> dict[str, tuple[str, float, float]]:
    """The URDF's mimic joints, read apart from twohands: joint -> (joint it follows, multiplier, offset)."""
    import xml.etree.ElementTree as ElementTree

    mimics = {}
    for joint in ElementTree.parse(urdf).getroot().findall("joint"):
        mimic = joint.find("mimic")
        if mimic is not None and joint.get("type") != "fixed":
            mimics[joint.get("name")] = (mimic.get("joint"), float(mimic.get("multiplier", 1.0)), float(mimic.get("offset", 0.0)))
    return mimics


class PinocchioConfiguration:
    """twohands' dual configuration (left arm, then right arm) as a Pinocchio q of `model` (built from
    the robot's URDF); the other joints stay at twohands' fixed configuration (fingers, head), and
    mimic joints (ordinary joints to Pinocchio) follow the URDF's rule. Continuous joints are
    (cos, sin) pairs in Pinocchio."""

    def __init__(self, robot: twohands.Robot, model) -> None:
        import numpy as np

        self.model = model
        self.base = robot.fixed_configuration.copy()
        self.left, self.right = robot.arms["left"].model_q_indices, robot.arms["right"].model_q_indices
        self.split = robot.arms["left"].dof
        joints = [model.joints[model.getJointId(name)] for name in robot.joint_names]
        self.q_index = np.array([joint.idx_q for joint in joints])
        self.continuous = np.array([joint.nq == 2 for joint in joints])
        position = {name: i for i, name in enumerate(robot.joint_names)}
        self.mimics = [
            (model.joints[model.getJointId(name)].idx_q, position[leader], multiplier, offset)
            for name, (leader, multiplier, offset) in urdf_mimics(robot.urdf_path).items()
            if model.existJointName(name)
        ]

    def __call__(self, dual_q):
        import numpy as np
        import pinocchio as pin

        full = self.base.copy()
        full[self.left] = dual_q[: self.split]
        full[self.right] = dual_q[self.split :]
        q = pin.neutral(self.model)
        plain = ~self.continuous
        q[self.q_index[plain]] = full[plain]
        q[self.q_index[self.continuous]] = np.cos(full[self.continuous])
        q[self.q_index[self.continuous] + 1] = np.sin(full[self.continuous])
        for index, leader, multiplier, offset in self.mimics:
            q[index] = multiplier * full[leader] + offset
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
            # l_gripper_r_finger_joint mimics the left finger joint.
            "gripper": {"links": ["left_gripper_base_link", "l_gripper_l_finger", "l_gripper_r_finger"], "finger_joints": ["l_gripper_l_finger_joint"]},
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


@pytest.fixture(scope="session")
def default_plan(default_robot: twohands.Robot, default_map: twohands.ReachabilityMap):
    """The default scene's plan, planned once per session for the simulation and render tests."""
    from sim_plans import planned

    plan = planned("default", default_robot, default_map)
    assert plan.trajectory is not None, plan.reason
    return plan


#: Every robot of the package's registry; the robot-level checks run once per robot.
SHIPPED_ROBOTS = twohands.Robot.registry()


@pytest.fixture(scope="session")
def shipped_robots() -> dict[str, twohands.Robot]:
    """The registry's robots, each loaded once per session."""
    return {name: twohands.Robot.shipped(name) for name in SHIPPED_ROBOTS}


def robot_from(request: pytest.FixtureRequest, key: str) -> twohands.Robot:
    """A robot by test key: "shipped:NAME" for a registry robot, else a fixture's name."""
    if key.startswith("shipped:"):
        return request.getfixturevalue("shipped_robots")[key.removeprefix("shipped:")]
    return request.getfixturevalue(key)


#: The keys of robot_from: the test-made Baxter (a tip link with an offset on one side), then the registry.
ROBOT_KEYS = ["baxter"] + [f"shipped:{name}" for name in SHIPPED_ROBOTS]
