"""Bad input gets a clear error naming the field and the value, from Python."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

import twohands
from twohands.collision import CollisionChecker

URDF_HEAD = '<robot name="r"><link name="world"/><link name="base"/><link name="tool"/>'
GOOD_JOINTS = (
    '<joint name="mount" type="fixed"><parent link="world"/><child link="base"/></joint>'
    '<joint name="j1" type="revolute"><parent link="base"/><child link="tool"/><axis xyz="0 0 1"/>'
    '<limit lower="-1" upper="1" velocity="1" effort="1"/></joint>'
)


def write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def load(tmp_path: Path, urdf_text: str, config: dict | None = None) -> twohands.Robot:
    urdf = write(tmp_path, "robot.urdf", urdf_text)
    config = config or {"arms": {"left": {"base_link": "base", "tcp_link": "tool"}, "right": {"base_link": "base", "tcp_link": "tool"}}}
    return twohands.Robot.from_urdf(urdf, config)


@pytest.mark.parametrize(
    "joints, fragments",
    [
        ('<joint name="j" type="fixed"><parent link="world"/><child link="nowhere"/></joint>', ["joint 'j' child", "'nowhere'"]),
        ('<joint name="j" type="hinge"><parent link="world"/><child link="base"/></joint>', ["hinge"]),
        ('<joint name="j" type="planar"><parent link="world"/><child link="base"/></joint>', ["joint 'j' type", "planar"]),
        ('<joint name="j" type="fixed"><parent link="world"/><child link="base"/><origin xyz="nan 0 0"/></joint>', ["origin xyz[0]", "NaN"]),
        (
            '<joint name="j" type="prismatic"><parent link="world"/><child link="base"/><limit lower="0.5" upper="0.1" velocity="1" effort="1"/></joint>',
            ["joint 'j' limit", "lower 0.5 is greater than upper 0.1"],
        ),
        ('<joint name="a" type="fixed"><parent link="world"/><child link="base"/></joint>', ["2 root links", "world, tool"]),
        (
            '<joint name="a" type="fixed"><parent link="world"/><child link="base"/></joint>'
            '<joint name="b" type="fixed"><parent link="base"/><child link="tool"/></joint>'
            '<joint name="c" type="fixed"><parent link="tool"/><child link="base"/></joint>',
            ["two parent joints", "'c'"],
        ),
    ],
)
def test_malformed_urdf(tmp_path: Path, joints: str, fragments: list[str]) -> None:
    with pytest.raises(twohands.UrdfError) as error:
        load(tmp_path, URDF_HEAD + joints + "</robot>")
    for fragment in fragments:
        assert fragment in str(error.value)


def test_not_xml(tmp_path: Path) -> None:
    with pytest.raises(twohands.UrdfError, match="malformed URDF"):
        load(tmp_path, "<robot name='r'><link name='a'>")


def test_missing_files(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="nope.urdf"):
        twohands.Robot.from_urdf(tmp_path / "nope.urdf", {"arms": {}})
    with pytest.raises(FileNotFoundError):
        twohands.Robot.from_config(tmp_path / "nope.yaml")


@pytest.mark.parametrize(
    "config, fragments",
    [
        ({"arms": {"left": {"base_link": "base", "tcp_link": "tool"}}}, ["arms", "'left' and 'right'"]),
        ({"arms": {"left": {"base_link": "tool", "tcp_link": "base"}, "right": {"base_link": "base", "tcp_link": "tool"}}}, ["arms.left.tcp_link", "does not connect"]),
        ({"arms": {"left": {"base_link": "base", "tcp_link": "tool", "home": [5.0]}, "right": {"base_link": "base", "tcp_link": "tool"}}}, ["arms.left.home[0]", "5"]),
        ({"arms": {"left": {"base_link": "base", "tcp_link": "tool", "colour": "red"}, "right": {"base_link": "base", "tcp_link": "tool"}}}, ["unknown field `colour`"]),
        ({"arms": {"left": {"base_link": "base"}, "right": {"base_link": "base", "tcp_link": "tool"}}}, ["arms.left.tcp_link", "missing"]),
        ({"arms": {"left": {"base_link": "base", "tcp_link": "tool", "tcp_offset": {"xyz": [0, 0, 1]}}, "right": {"base_link": "base", "tcp_link": "tool"}}}, ["arms.left.tcp_offset", "tip_link"]),
    ],
)
def test_bad_config(tmp_path: Path, config: dict, fragments: list[str]) -> None:
    # The two arms may not share joints, so the good case needs a second chain; the bad cases fail before that.
    with pytest.raises(twohands.RobotConfigError) as error:
        load(tmp_path, URDF_HEAD + GOOD_JOINTS + "</robot>", config)
    for fragment in fragments:
        assert fragment in str(error.value), str(error.value)


def test_shared_joints_are_rejected(tmp_path: Path) -> None:
    with pytest.raises(twohands.RobotConfigError, match="share joints"):
        load(tmp_path, URDF_HEAD + GOOD_JOINTS + "</robot>")


def test_config_file_errors_give_line(tmp_path: Path) -> None:
    urdf = write(tmp_path, "robot.urdf", URDF_HEAD + GOOD_JOINTS + "</robot>")
    config = write(tmp_path, "robot.yaml", yaml.safe_dump({"urdf": "robot.urdf", "arms": {"left": {"base_link": "base", "tcp_lnk": "tool"}}}))
    with pytest.raises(twohands.RobotConfigError, match=r"unknown field `tcp_lnk`.*line"):
        twohands.Robot.from_config(config)
    del urdf


def test_wrong_shapes_and_dtypes(default_robot: twohands.Robot) -> None:
    arm = default_robot.arms["left"]
    with pytest.raises(ValueError, match=r"q: expected shape \(7,\), got \(6,\)"):
        arm.fk(np.zeros(6))
    with pytest.raises(ValueError, match=r"expected shape \(7,\), got \(1, 7\)"):
        arm.jacobian(np.zeros((1, 7)))
    with pytest.raises(ValueError, match=r"configurations: expected shape \(N, 7\), got \(10, 6\)"):
        arm.fk_batch(np.zeros((10, 6)))
    with pytest.raises(ValueError, match=r"expected shape \(N, 7\), got \(7,\)"):
        arm.manipulability_batch(np.zeros(7))
    with pytest.raises(ValueError, match="dtype"):
        arm.fk(np.array(["a"] * 7))
    with pytest.raises(ValueError, match="dtype"):
        arm.fk(np.zeros(7, dtype=complex))
    with pytest.raises(ValueError, match=r"q\[2\]"):
        arm.manipulability(np.array([0, 0, np.nan, 0, 0, 0, 0.0]))
    bad = np.zeros((5, 7))
    bad[3, 4] = np.inf
    with pytest.raises(ValueError, match=r"configurations\[3, 4\]"):
        arm.fk_batch(bad)
    with pytest.raises(ValueError, match=r"expected shape \(18,\)"):
        default_robot.link_poses(np.zeros(3))


def test_inputs_need_no_copy_and_other_layouts_work(default_robot: twohands.Robot) -> None:
    arm = default_robot.arms["right"]
    configurations = arm.random_configurations(64, seed=0)
    expected = arm.fk_batch(configurations)
    np.testing.assert_array_equal(arm.fk_batch(np.asfortranarray(configurations)), expected)
    np.testing.assert_array_equal(arm.fk_batch(configurations.astype(np.float32).astype(np.float64)[:, :].copy()), arm.fk_batch(configurations.astype(np.float32)))
    np.testing.assert_array_equal(arm.fk_batch(np.repeat(configurations, 2, axis=0)[::2]), expected)
    assert arm.fk_batch(np.zeros((0, 7))).shape == (0, 4, 4)


def test_checks_read_other_layouts_as_their_rows(default_robot: twohands.Robot) -> None:
    """The checker's calls that read numpy arrays in place take Fortran-ordered and strided arrays
    by their rows, as C-ordered ones."""
    checker = CollisionChecker(default_robot)
    starts = np.hstack([default_robot.arms["left"].random_configurations(40, seed=1), default_robot.arms["right"].random_configurations(40, seed=2)])
    ends = np.roll(starts, 1, axis=0)
    for rows in (3, 40):  # on the kept workspace, and batched
        a, b = starts[:rows], ends[:rows]
        expected = checker.check_motions(a, b, 0.05)
        assert 0 < expected.sum() < rows or rows < 10
        for layout in (np.asfortranarray, lambda x: np.repeat(x, 2, axis=0)[::2]):
            np.testing.assert_array_equal(checker.check_motions(layout(a), layout(b), 0.05), expected)
            np.testing.assert_array_equal(checker.check_motions_counted(layout(a), layout(b), 0.05)[0], expected)
    verdicts = checker.check_batch(starts)
    assert [checker.in_collision(np.repeat(q, 2)[::2]) for q in starts] == verdicts.tolist()
    assert [checker.check_motion(np.repeat(q, 2)[::2], q) for q in starts] == verdicts.tolist()


def test_joint_values_far_outside_the_limits_are_refused_by_name(default_robot: twohands.Robot) -> None:
    """A limited joint more than a turn outside its limits is no pose of the arm: every check
    refuses it, naming the entry and the joint, rather than answer for links it cannot place."""
    checker = CollisionChecker(default_robot)
    q = checker.configuration(default_robot.arms["left"].home, default_robot.arms["right"].home)
    far = q.copy()
    far[9] = 1e12
    message = "1000000000000 is more than a turn outside the limits .* of joint 'right_arm_3_joint'"
    for call, field in (
        (lambda: checker.in_collision(far), r"q\[9\]"),
        (lambda: checker.check_motion(q, far), r"end\[9\]"),
        (lambda: checker.check_motions(q[None], far[None]), r"ends\[0, 9\]"),
        (lambda: checker.check_batch(far[None]), r"configurations\[0, 9\]"),
        (lambda: checker.ik("left", default_robot.arms["left"].fk(default_robot.arms["left"].home), other_q=far[7:]), r"other_q\[2\]"),
    ):
        with pytest.raises(ValueError, match=f"{field}: {message}"):
            call()
    within = q.copy()
    within[9] += 2 * np.pi  # a turn out: the same links, checked where they are
    assert checker.in_collision(within) == checker.in_collision(q)


def test_srdf_errors_and_unknown_links(default_robot: twohands.Robot, tmp_path: Path) -> None:
    """A malformed SRDF is an error naming the file; pairs naming links the robot lacks are left
    out with a warning, and the rest still apply."""
    broken = tmp_path / "broken.srdf"
    broken.write_text('<robot name="x"><disable_collisions link1="left_arm_1_link"')
    with pytest.raises(ValueError, match="broken.srdf: .*malformed XML"):
        CollisionChecker(default_robot, srdf=broken, use_cache=False)
    partial = tmp_path / "partial.srdf"
    partial.write_text(
        '<robot name="dual_lwa4d"><disable_collisions link1="left_gripper_palm" link2="right_gripper_palm" reason="User"/>'
        '<disable_collisions link1="left_arm_1_link" link2="no_such_link" reason="Never"/></robot>'
    )
    with pytest.warns(UserWarning, match="partial.srdf: .*lacks, ignored: no_such_link"):
        checker = CollisionChecker(default_robot, srdf=partial, use_cache=False)
    allowed = checker.allowed_pairs()
    assert allowed.get(("left_gripper_palm", "right_gripper_palm"), allowed.get(("right_gripper_palm", "left_gripper_palm"))) == "user"


def test_ik_errors_name_the_seed_and_the_other_arm(default_robot: twohands.Robot) -> None:
    arm = default_robot.arms["left"]
    target = arm.fk(arm.home)
    checker = CollisionChecker(default_robot)
    for call, field in (
        (lambda: arm.ik(target, seed=np.zeros(3)), "seed"),
        (lambda: arm.ik_batch(np.stack([target, target]), seeds=np.zeros((2, 3))), "seeds"),
        (lambda: checker.ik("left", target, seed=np.zeros(2)), "seed"),
        (lambda: checker.ik("left", target, other_q=np.zeros(2)), "other_q"),
        (lambda: checker.ik_batch("left", np.stack([target, target]), seeds=np.zeros((2, 3))), "seeds"),
    ):
        with pytest.raises(ValueError, match=rf"^{field}: expected shape"):
            call()


def test_ik_counts_name_the_field(default_robot: twohands.Robot) -> None:
    """Negative or zero counts raise TwohandsError naming the field (not pyo3's OverflowError)."""
    arm = default_robot.arms["left"]
    target = arm.fk(arm.home)
    for call, message in (
        (lambda: arm.ik(target, max_restarts=-1), "max_restarts: must be an integer of at least 0, got -1"),
        (lambda: arm.ik_batch(target[None], max_restarts=-1), "max_restarts: must be an integer of at least 0, got -1"),
        (lambda: arm.ik(target, max_iterations=0), "max_iterations: must be an integer of at least 1, got 0"),
        (lambda: arm.ik(target, redundancy_steps=-5), "redundancy_steps: must be an integer of at least 1, got -5"),
        (lambda: arm.ik(target, random_seed=-1), r"random_seed: must be an integer in 0\.\.2\^64, got -1"),
        (lambda: arm.ik_batch(target[None], threads=-1), "threads: must be an integer of at least 0, got -1"),
        (lambda: arm.ik_all(target, samples=0), "samples: must be an integer of at least 1, got 0"),
        (lambda: arm.ik_all(target, samples=-3), "samples: must be an integer of at least 1, got -3"),
    ):
        with pytest.raises(twohands.TwohandsError, match=f"{message}$"):
            call()
    assert len(arm.ik_all(target, samples=8)[0]) >= 1


def test_batch_counts_name_the_field(default_robot: twohands.Robot) -> None:
    """Every batch takes its thread count as the IK batch does: any int, negatives refused by name;
    so do the settings' counts."""
    arm = default_robot.arms["left"]
    checker = twohands.CollisionChecker(default_robot)
    q = np.zeros((2, 7))
    dual = np.tile(checker.configuration(arm.home, default_robot.arms["right"].home), (2, 1))
    huge = 1 << 70
    for call, message in (
        (lambda: arm.fk_batch(q, threads=-1), "threads: must be an integer of at least 0, got -1"),
        (lambda: arm.jacobian_batch(q, threads=-2), "threads: must be an integer of at least 0, got -2"),
        (lambda: arm.manipulability_batch(q, threads=-1), "threads: must be an integer of at least 0, got -1"),
        (lambda: checker.check_batch(dual, threads=-1), "threads: must be an integer of at least 0, got -1"),
        (lambda: checker.check_motions(dual, dual, threads=-1), "threads: must be an integer of at least 0, got -1"),
        (lambda: checker.check_motions_counted(dual, dual, threads=huge), f"threads: must be an integer of at least 0, got {huge}"),
        (lambda: checker.ik("left", arm.fk(arm.home), max_solutions=0), "max_solutions: must be an integer of at least 1, got 0"),
        (lambda: twohands.HandoverSettings(max_candidates=-1), "max_candidates: must be an integer of at least 1, got -1"),
        (lambda: twohands.HandoverSettings(vicinity_voxels=0.0), "vicinity_voxels: must be positive, got 0"),
    ):
        with pytest.raises(twohands.TwohandsError, match=f"{message}$"):
            call()
    assert arm.fk_batch(q, threads=1).shape == (2, 4, 4) and not checker.check_batch(dual, threads=2).any()
