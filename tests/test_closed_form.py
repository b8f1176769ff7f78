"""Closed-form facts of the default robot's LWA 4D arms."""

from __future__ import annotations

import numpy as np

import twohands

# J2 above the base, J2→J4, J4→J6, J7→flange (the LWA 4D's published geometry),
# then the gripper: palm 0.06 and the TCP 0.05 beyond it, between the fingertips.
LWA4D_LENGTHS = (0.240, 0.328, 0.323, 0.0824)
GRIPPER_LENGTH = 0.06 + 0.05


def test_stretched_arm_reaches_sum_of_link_lengths(default_robot: twohands.Robot) -> None:
    for arm in default_robot.arms.values():
        tcp = arm.fk(np.zeros(7))
        base = arm.base_pose
        expected = base[:3, 3] + base[:3, 2] * (sum(LWA4D_LENGTHS) + GRIPPER_LENGTH)
        np.testing.assert_allclose(tcp[:3, 3], expected, atol=1e-12)
        # Stretched out, the TCP keeps the base orientation's approach axis.
        np.testing.assert_allclose(tcp[:3, 2], base[:3, 2], atol=1e-12)


def test_singular_configurations_have_zero_manipulability(default_robot: twohands.Robot) -> None:
    rng = np.random.default_rng(5)
    for arm in default_robot.arms.values():
        assert arm.manipulability(np.zeros(7)) < 1e-7
        for q in arm.random_configurations(100, seed=int(rng.integers(1000))):
            elbow_straight = q.copy()
            elbow_straight[3] = 0.0  # J4 = 0: the elbow is stretched, the arm loses a radial direction
            # J2 = 0 aligns J1 with J3 and J6 = 0 aligns J5 with J7: each costs one of the 7 joints,
            # one alone leaves rank 6 (the arm is redundant), both together leave rank 5.
            shoulder_and_wrist_aligned = q.copy()
            shoulder_and_wrist_aligned[[1, 5]] = 0.0
            assert arm.manipulability(elbow_straight) < 1e-7  # round-off only: typical values are ~0.05
            assert arm.manipulability(shoulder_and_wrist_aligned) < 1e-7
            assert arm.manipulability(q) > 0.0


def test_arms_mirror_each_other(default_robot: twohands.Robot) -> None:
    left, right = default_robot.arms["left"], default_robot.arms["right"]
    mirror_signs = np.array([-1, 1, -1, 1, -1, 1, -1.0])
    configurations = left.random_configurations(500, seed=2)
    left_positions = left.fk_batch(configurations)[:, :3, 3]
    right_positions = right.fk_batch(configurations * mirror_signs)[:, :3, 3]
    np.testing.assert_allclose(right_positions, left_positions * [1, -1, 1], atol=1e-12)
    np.testing.assert_allclose(left.manipulability_batch(configurations), right.manipulability_batch(configurations * mirror_signs), atol=1e-12)


def test_default_robot_layout(default_robot: twohands.Robot) -> None:
    left, right = default_robot.arms["left"], default_robot.arms["right"]
    shoulders = [arm.link_poses(np.zeros(7))[f"{arm.name}_arm_2_link"][:3, 3] for arm in (left, right)]
    assert all(0.85 <= s[2] <= 1.2 for s in shoulders)  # J2 sits 0.24 m down the tilted mount axis
    mounts = [arm.base_pose[:3, 3] for arm in (left, right)]
    assert 0.3 <= np.linalg.norm(mounts[0] - mounts[1]) <= 0.4
    assert all(1.0 <= m[2] <= 1.2 for m in mounts)
    np.testing.assert_allclose(left.lower, [-3.12, -2.12, -3.12, -2.16, -3.12, -2.07, -2.94])
    np.testing.assert_allclose(left.velocity_limits, [0.436, 0.436, 0.419, 0.419, 0.436, 1.257, 1.257])
    assert left.finger_joints == ["left_finger_1_joint", "left_finger_2_joint"]
    # Home puts both grippers in front of the torso, mirrored.
    home_left, home_right = left.fk(left.home)[:3, 3], right.fk(right.home)[:3, 3]
    assert home_left[0] > 0.3
    np.testing.assert_allclose(home_left, home_right * [1, -1, 1], atol=1e-9)
