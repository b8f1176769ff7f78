"""The robot registry (Baxter and PR2 from example-robot-data), config files from pip packages,
SRDF states as home, and ``robot init`` against the shipped configs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh
import yaml
from typer.testing import CliRunner

import twohands
from twohands.cli import app
from twohands.collision import load_mesh
from twohands.robot import shipped_robot_dir, srdf_group_states
from twohands.robot_init import propose_config

from conftest import SHIPPED_ROBOTS, example_robot_data_dir

runner = CliRunner()
ROBOTS = example_robot_data_dir()
INIT_CASES = {
    "baxter": (ROBOTS / "baxter_description/urdf/baxter.urdf", ROBOTS / "baxter_description/srdf/baxter_manipulation.srdf"),
    "pr2": (ROBOTS / "pr2_description/urdf/pr2.urdf", ROBOTS / "pr2_description/srdf/pr2.srdf"),
    "pr2 without SRDF": (ROBOTS / "pr2_description/urdf/pr2.urdf", None),
}


def test_registry_lists_the_shipped_robots() -> None:
    assert {"dual_lwa4d", "baxter", "pr2"} <= set(twohands.Robot.registry())
    with pytest.raises(ValueError, match="no shipped robot named 'nope'.*baxter.*pr2"):
        twohands.Robot.shipped("nope")


def test_shipped_robots_take_their_files_from_the_pip_package(shipped_robots: dict[str, twohands.Robot]) -> None:
    for name in ("baxter", "pr2"):
        robot = shipped_robots[name]
        assert robot.urdf_path.resolve().is_relative_to(ROBOTS.resolve()) and robot.srdf_path is not None and robot.srdf_path.is_file()
        # Both arms are 7-DOF and not SRS, so IK is numeric.
        assert [arm.dof for arm in robot.arms.values()] == [7, 7] and all(arm.ik_solvers == ("numeric",) for arm in robot.arms.values())
    pr2 = shipped_robots["pr2"]
    assert pr2.fixed_configuration[pr2.joint_names.index("torso_lift_joint")] == 0.2
    # The mimic finger joints are no configuration variables; the actuated one stands open.
    assert "r_gripper_r_finger_joint" not in pr2.joint_names and pr2.arms["right"].finger_joints == ["r_gripper_l_finger_joint"]
    assert pr2.fixed_configuration[pr2.joint_names.index("r_gripper_l_finger_joint")] == pytest.approx(0.548)


def test_a_missing_pip_package_is_named(tmp_path: Path) -> None:
    config = tmp_path / "robot.yaml"
    config.write_text(yaml.safe_dump({"urdf": {"package": "no-such-robot-package", "path": "robot.urdf"}, "arms": {}}))
    with pytest.raises(twohands.RobotConfigError, match="urdf.package: the pip package 'no-such-robot-package' is not installed.*pip install"):
        twohands.Robot.from_config(config)
    config.write_text(yaml.safe_dump({"urdf": {"package": "example-robot-data", "path": "robots/nope.urdf"}, "arms": {}}))
    with pytest.raises(twohands.RobotConfigError, match="urdf.path: 'robots/nope.urdf' is not a file of example-robot-data"):
        twohands.Robot.from_config(config)
    config.write_text(yaml.safe_dump({"urdf": {"package": "example-robot-data"}, "arms": {}}))
    with pytest.raises(twohands.RobotConfigError, match=r"urdf: expected a path or \{package: NAME, path: PATH\}"):
        twohands.Robot.from_config(config)


def test_home_from_an_srdf_state(tmp_path: Path) -> None:
    data = yaml.safe_load((shipped_robot_dir("pr2") / "robot.yaml").read_text())
    for arm in data["arms"].values():
        del arm["home"]
    data["arms"]["left"]["home_state"] = "tuck_left_arm"
    config = tmp_path / "pr2.yaml"
    config.write_text(yaml.safe_dump(data))
    robot = twohands.Robot.from_config(config)
    state = srdf_group_states(robot.srdf_path)["tuck_left_arm"]
    np.testing.assert_array_equal(robot.arms["left"].home, [state[joint] for joint in robot.arms["left"].joint_names])
    data["arms"]["right"]["home_state"] = "tuck_left_arm"
    config.write_text(yaml.safe_dump(data))
    with pytest.raises(twohands.RobotConfigError, match="arms.right.home_state: state 'tuck_left_arm' gives no value for joints"):
        twohands.Robot.from_config(config)


def test_a_mimic_finger_joint_is_refused(baxter_urdf: Path) -> None:
    config = {
        "arms": {
            "left": {"base_link": "left_arm_mount", "tcp_link": "left_gripper", "gripper": {"finger_joints": ["l_gripper_r_finger_joint"]}},
            "right": {"base_link": "right_arm_mount", "tcp_link": "right_gripper"},
        }
    }
    with pytest.raises(twohands.RobotConfigError, match="gripper.finger_joints.0.*mimics 'l_gripper_l_finger_joint'"):
        twohands.Robot.from_urdf(baxter_urdf, config)


@pytest.mark.parametrize("case", list(INIT_CASES))
def test_robot_init_reproduces_the_shipped_arm_chains(tmp_path: Path, shipped_robots: dict[str, twohands.Robot], case: str) -> None:
    """The proposed config loads, and its arms are the shipped config's: base link, TCP link (or tip
    link and offset), joints, finger joints; for Baxter the SRDF's neutral state is home."""
    name = case.split()[0]
    urdf, srdf = INIT_CASES[case]
    output = tmp_path / "robot.yaml"
    text = propose_config(urdf, srdf, output)
    output.write_text(text)
    proposed, shipped = twohands.Robot.from_config(output), shipped_robots[name]
    shipped_config = yaml.safe_load((shipped_robot_dir(name) / "robot.yaml").read_text())
    proposed_config = yaml.safe_load(text)
    for side in ("left", "right"):
        mine, theirs = proposed.arms[side], shipped.arms[side]
        assert (mine.base_link, mine.tcp_link, mine.joint_names, mine.finger_joints) == (theirs.base_link, theirs.tcp_link, theirs.joint_names, theirs.finger_joints)
        # The same TCP in the arm's base frame (the proposal holds PR2's torso lift at 0, the shipped config at 0.2 m).
        np.testing.assert_allclose(np.linalg.solve(mine.base_pose, mine.fk(theirs.home)), np.linalg.solve(theirs.base_pose, theirs.fk(theirs.home)), atol=1e-12)
        for key in ("base_link", "tcp_link", "tip_link", "tcp_offset"):
            assert proposed_config["arms"][side].get(key) == shipped_config["arms"][side].get(key), key
        assert set(proposed_config["arms"][side]["gripper"]["links"]) == set(shipped_config["arms"][side]["gripper"]["links"])
    assert set(proposed_config.get("fixed_joints", {})) == set(shipped_config.get("fixed_joints", {}))
    if name == "baxter":
        assert proposed_config["arms"]["left"]["home_state"] == "neutral"
    if name == "pr2":
        # The revolute fingers give no opening: the proposal says so instead of guessing one.
        assert "# max_opening: 0.0   # NEEDED" in text and "CHECK" in text


def test_robot_init_refuses_a_single_arm(tmp_path: Path) -> None:
    with pytest.raises(twohands.TwohandsError, match="no two chains of at least 4 actuated joints"):
        propose_config(ROBOTS / "panda_description/urdf/panda.urdf")


def test_robot_commands_take_a_shipped_robot(tmp_path: Path) -> None:
    result = runner.invoke(app, ["robot", "--robot", "pr2"], env={"COLUMNS": "200"})
    assert result.exit_code == 0, result.output
    assert "torso_lift_link" in result.output and "r_gripper_tool_frame" in result.output
    result = runner.invoke(app, ["robot", "--robot", "pr2", "--config", "x.yaml"])
    assert result.exit_code != 0 and "give either --robot" in result.output
    output = tmp_path / "baxter.yaml"
    urdf, srdf = INIT_CASES["baxter"]
    result = runner.invoke(app, ["robot", "init", str(urdf), "--srdf", str(srdf), "-o", str(output)])
    assert result.exit_code == 0, result.output
    assert yaml.safe_load(output.read_text())["arms"]["left"]["base_link"] == "left_arm_mount"


def test_each_shipped_robot_has_its_scene() -> None:
    for name in twohands.Robot.registry():
        scene = twohands.Scene.for_robot(name)
        assert scene.robot.shipped == name and scene.obstacles
    moved = twohands.Scene.default().with_robot("baxter")
    assert moved.robot.shipped == "baxter" and moved.obstacles == twohands.Scene.default().obstacles
    with pytest.raises(twohands.scene.SceneError, match="no shipped scene for robot 'nope'"):
        twohands.Scene.for_robot("nope")


def _pad_gap(robot: twohands.Robot, side: str, finger_values: np.ndarray) -> float:
    """The gap between the jaws' pads along the TCP's closing axis (y), measured on the URDF's collision
    geometry (mesh vertices, box corners) in front of the palm: each piece belongs to the jaw it moves
    with as the jaws open, and a piece that spans the middle with the jaws open is no pad."""
    arm = robot.arms[side]
    names = list(robot.joint_names)

    def pieces(values: np.ndarray) -> list[np.ndarray]:
        q = robot.full_configuration()
        for joint, value in zip(arm.finger_joints, values):
            q[names.index(joint)] = value
        poses = robot.link_poses(q)
        tcp_inverse = np.linalg.inv(arm.fk(q[arm.model_q_indices]))
        found = []
        for link in arm.gripper_links:
            for geometry in robot.link_geometry(link, "collision"):
                if geometry.type == "mesh":
                    local = load_mesh(str(geometry.path))[0] * np.asarray(geometry.scale)
                elif geometry.type == "box":
                    local = trimesh.creation.box(extents=geometry.size).vertices
                elif geometry.type == "cylinder":
                    local = trimesh.creation.cylinder(radius=geometry.radius, height=geometry.length, sections=64).vertices
                else:
                    local = trimesh.creation.icosphere(radius=geometry.radius).vertices
                found.append((tcp_inverse @ poses[link] @ geometry.origin @ np.c_[local, np.ones(len(local))].T)[:3].T)
        return found

    opened = pieces(np.asarray(arm.gripper.open))
    plus, minus = [], []
    for at_width, at_open in zip(pieces(finger_values), opened):
        in_front = at_width[:, 2] > -arm.gripper.palm_depth
        opens_by = at_open[:, 1].mean() - at_width[:, 1].mean()
        if not in_front.any() or abs(opens_by) < 1e-6 or at_open[:, 1].min() < 0 < at_open[:, 1].max():
            continue
        (plus if opens_by > 0 else minus).append(at_width[in_front, 1])
    return float(np.concatenate(plus).min() - np.concatenate(minus).max())


#: How far [m] the pads may be from a grasp's width: prismatic jaws are linear in their joints;
#: PR2's revolute fingers are not, and the gripper interpolates linearly (2.9 mm off at 65 mm).
PAD_GAP_TOLERANCE = {"pr2": 0.0035}


@pytest.mark.parametrize("name", SHIPPED_ROBOTS)
def test_finger_values_put_the_pads_the_width_apart(shipped_robots: dict[str, twohands.Robot], name: str) -> None:
    """A grasp's finger values close the jaws to the object's width, by the URDF's geometry: Baxter's
    pads stop 16 mm apart, so its 3 cm grasps were 1.6 cm short of the box."""
    robot = shipped_robots[name]
    for side, arm in robot.arms.items():
        gripper = arm.gripper
        for width in np.linspace(gripper.closed_width + 0.005, gripper.max_opening - 0.005, 5):
            gap = _pad_gap(robot, side, arm.finger_values(width))
            assert abs(gap - width) < PAD_GAP_TOLERANCE.get(name, 0.0005), f"{name} {side}: finger values for {width * 1000:.1f} mm put the pads {gap * 1000:.1f} mm apart"
