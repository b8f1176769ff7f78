"""Inverse kinematics: round trips, limits, analytic vs numeric, errors, determinism."""

from __future__ import annotations

import numpy as np
import pytest

import twohands

from conftest import SHIPPED_ROBOTS

POSITION_TOLERANCE = 1e-6  # acceptance bounds of issue 4; the solvers reach ~1e-9 or better
ORIENTATION_TOLERANCE = 1e-5


def rotation_angles(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle of R_aᵀ R_b for stacks of poses, accurate for small angles."""
    chord = np.linalg.norm(a[:, :3, :3] - b[:, :3, :3], axis=(1, 2)) / (2 * np.sqrt(2))
    return 2 * np.arcsin(np.minimum(chord, 1.0))


def check_round_trip(arm: twohands.Arm, targets: np.ndarray, solutions: np.ndarray, success: np.ndarray) -> None:
    """Every solved row reaches its target and lies within the joint limits; failed rows are NaN."""
    reached = arm.fk_batch(solutions[success])
    position = np.linalg.norm(reached[:, :3, 3] - targets[success][:, :3, 3], axis=1)
    orientation = rotation_angles(reached, targets[success])
    assert position.max() < POSITION_TOLERANCE, position.max()
    assert orientation.max() < ORIENTATION_TOLERANCE, orientation.max()
    assert np.all(solutions[success] >= arm.lower) and np.all(solutions[success] <= arm.upper)
    assert np.isnan(solutions[~success]).all()


@pytest.mark.parametrize("side", ["left", "right"])
def test_analytic_round_trip_default_robot(default_robot: twohands.Robot, side: str) -> None:
    arm = default_robot.arms[side]
    assert arm.ik_solvers == ("analytic", "numeric")
    targets = arm.fk_batch(arm.random_configurations(10_000, seed=11))
    solutions, success = arm.ik_batch(targets, solver="analytic")
    assert success.mean() >= 0.995, success.mean()
    check_round_trip(arm, targets, solutions, success)
    # The closed form is exact up to rounding, far inside the default 1e-9 tolerances.
    reached = arm.fk_batch(solutions[success])
    assert np.abs(reached - targets[success]).max() < 1e-10


def test_numeric_round_trip_default_robot(default_robot: twohands.Robot) -> None:
    arm = default_robot.arms["left"]
    targets = arm.fk_batch(arm.random_configurations(10_000, seed=12))
    solutions, success = arm.ik_batch(targets, solver="numeric")
    assert success.mean() >= 0.99, success.mean()
    check_round_trip(arm, targets, solutions, success)


@pytest.mark.parametrize("side", ["left", "right"])
def test_numeric_round_trip_baxter(baxter: twohands.Robot, side: str) -> None:
    arm = baxter.arms[side]
    assert arm.ik_solvers == ("numeric",)
    targets = arm.fk_batch(arm.random_configurations(2_500, seed=13))
    solutions, success = arm.ik_batch(targets)  # "auto" is numeric on Baxter
    assert success.mean() >= 0.99, success.mean()
    check_round_trip(arm, targets, solutions, success)


#: Round trips per arm of each shipped robot (numeric IK on Baxter and PR2: their arms are not SRS).
SHIPPED_ROUND_TRIPS = 1_000


@pytest.mark.parametrize("name", SHIPPED_ROBOTS)
def test_round_trips_on_every_shipped_robot(shipped_robots: dict[str, twohands.Robot], name: str) -> None:
    """IK reaches >= 99% of poses the arm reaches (FK of uniform samples), from home, on each arm."""
    for arm in shipped_robots[name].arms.values():
        targets = arm.fk_batch(arm.random_configurations(SHIPPED_ROUND_TRIPS, seed=15))
        solutions, success = arm.ik_batch(targets)
        print(f"\n{name} {arm.name} ({'/'.join(arm.ik_solvers)}): {success.mean():.1%} of {len(targets)} round trips")
        assert success.mean() >= 0.99, f"{name} {arm.name}: {success.mean():.2%}"
        check_round_trip(arm, targets, solutions, success)


def test_solutions_checked_by_pinocchio(default_robot: twohands.Robot, baxter: twohands.Robot) -> None:
    """An independent FK (Pinocchio, from the URDF) confirms that the IK solutions reach the targets."""
    from test_kinematics_oracle import PinocchioArm

    for robot, solver in ((default_robot, "analytic"), (default_robot, "numeric"), (baxter, "numeric")):
        arm = robot.arms["left"]
        oracle = PinocchioArm(robot, arm)
        targets = arm.fk_batch(arm.random_configurations(100, seed=14))
        solutions, success = arm.ik_batch(targets, solver=solver)
        assert success.mean() >= 0.95
        for q, target in zip(solutions[success], targets[success]):
            pose, _, _ = oracle.evaluate(q)
            assert np.abs(pose - target).max() < 1e-8


def test_analytic_and_numeric_agree(default_robot: twohands.Robot) -> None:
    arm = default_robot.arms["right"]
    configurations = arm.random_configurations(1_000, seed=15)
    targets = arm.fk_batch(configurations)
    analytic, a_ok = arm.ik_batch(targets, solver="analytic")
    numeric, n_ok = arm.ik_batch(targets, solver="numeric")
    both = a_ok & n_ok
    assert both.mean() >= 0.99
    # Both reach the same target pose.
    np.testing.assert_allclose(arm.fk_batch(analytic[both]), arm.fk_batch(numeric[both]), atol=1e-8)
    # Seeded from a configuration near the analytic solution, the numeric solver converges to it.
    rng = np.random.default_rng(0)
    seeds = np.clip(analytic[a_ok] + rng.normal(scale=0.02, size=analytic[a_ok].shape), arm.lower, arm.upper)
    seeded, s_ok = arm.ik_batch(targets[a_ok], seeds=seeds, solver="numeric", max_restarts=0)
    assert s_ok.mean() >= 0.99
    check_round_trip(arm, targets[a_ok], seeded, s_ok)
    # It stays near that solution (a 7-DOF arm may slide along its self-motion, so not exactly on it).
    assert np.percentile(np.abs(seeded[s_ok] - analytic[a_ok][s_ok]).max(axis=1), 99) < 0.1


def test_single_solve_prefers_the_seed(default_robot: twohands.Robot) -> None:
    arm = default_robot.arms["left"]
    for q in arm.random_configurations(50, seed=16):
        for solver in arm.ik_solvers:
            solution = arm.ik(arm.fk(q), seed=q, solver=solver)
            np.testing.assert_allclose(solution, q, atol=1e-6)
    home_pose = arm.fk(arm.home)
    np.testing.assert_allclose(arm.ik(home_pose), arm.home, atol=1e-9)  # the default seed is home


def test_unreachable_targets(default_robot: twohands.Robot) -> None:
    arm = default_robot.arms["left"]
    far = np.eye(4)
    far[:3, 3] = [2.5, 0.3, 1.0]
    for solver in arm.ik_solvers:
        with pytest.raises(twohands.IkError, match=r"\(2\.5000, 0\.3000, 1\.0000\).*beyond the arm's reach"):
            arm.ik(far, solver=solver)
    assert issubclass(twohands.IkError, twohands.TwohandsError) and issubclass(twohands.IkError, ValueError)
    targets = np.stack([arm.fk(arm.home), far])
    solutions, success = arm.ik_batch(targets)  # no exception in a batch
    assert success.tolist() == [True, False] and np.isnan(solutions[1]).all()
    # Within reach but only with the elbow beyond its limit (|q4| ≤ 2.16): an IkError that says so.
    folded = arm.fk(np.array([0.0, 0.0, 0.0, 2.5, 0.0, 0.0, 0.0]))
    for solver in arm.ik_solvers:
        with pytest.raises(twohands.IkError, match="none found within the joint limits") as error:
            arm.ik(folded, solver=solver)
        assert "beyond" not in str(error.value)


def test_malformed_input(default_robot: twohands.Robot, baxter: twohands.Robot) -> None:
    arm = default_robot.arms["left"]
    target = arm.fk(arm.home)
    bad = target.copy()
    bad[1, 2] = np.nan
    with pytest.raises(twohands.TwohandsError, match=r"target\[6\]: must be finite, got NaN"):
        arm.ik(bad)
    skewed = target.copy()
    skewed[:3, :3] *= 1.1
    with pytest.raises(twohands.TwohandsError, match="target: rotation part is not a proper rotation"):
        arm.ik(skewed)
    with pytest.raises(ValueError, match=r"target: expected a 4x4 homogeneous transform, got shape \(3, 4\)"):
        arm.ik(target[:3])
    with pytest.raises(ValueError, match=r"seed: expected shape \(7,\)"):
        arm.ik(target, seed=np.zeros(6))
    batch = np.stack([target, skewed])
    with pytest.raises(twohands.TwohandsError, match=r"targets\[1\]: rotation part is not a proper rotation"):
        arm.ik_batch(batch)
    with pytest.raises(twohands.TwohandsError, match=r"targets: expected shape \(N, 4, 4\), got \(2, 16\)"):
        arm.ik_batch(batch.reshape(2, 16))
    with pytest.raises(twohands.TwohandsError, match=r"seeds: expected \(2, 7\) or \(1, 7\)"):
        arm.ik_batch(np.stack([target, target]), seeds=np.zeros((3, 7)))
    with pytest.raises(twohands.TwohandsError, match="solver: expected 'auto', 'analytic' or 'numeric', got 'magic'"):
        arm.ik(target, solver="magic")
    with pytest.raises(twohands.TwohandsError, match="position_tolerance: must be a positive"):
        arm.ik(target, position_tolerance=-1.0)
    with pytest.raises(twohands.TwohandsError, match="damping_floor: must be a positive finite number, got 0"):
        arm.ik(target, damping_floor=0.0)
    left = baxter.arms["left"]
    message = r"solver: 'analytic' is not available for this arm: .*shoulder: the axes of joint 1 \('left_s0'\).*do not meet"
    with pytest.raises(twohands.TwohandsError, match=message):
        left.ik(left.fk(left.home), solver="analytic")
    assert "shoulder" in left.analytic_ik_unavailable_reason
    assert arm.analytic_ik_unavailable_reason is None


def test_determinism_and_threads(default_robot: twohands.Robot, baxter: twohands.Robot) -> None:
    for arm, solver in ((default_robot.arms["left"], "analytic"), (default_robot.arms["left"], "numeric"), (baxter.arms["right"], "numeric")):
        targets = arm.fk_batch(arm.random_configurations(1_200, seed=17))
        first = arm.ik_batch(targets, solver=solver, threads=1, random_seed=5)
        again = arm.ik_batch(targets, solver=solver, threads=1, random_seed=5)
        parallel = arm.ik_batch(targets, solver=solver, threads=0, random_seed=5)
        two = arm.ik_batch(targets, solver=solver, threads=2, random_seed=5)
        for other in (again, parallel, two):
            np.testing.assert_array_equal(first[0], other[0])
            np.testing.assert_array_equal(first[1], other[1])
        # Single solves are the batch's first stream: the same answer for target 0.
        single = arm.ik(targets[0], solver=solver, random_seed=5)
        np.testing.assert_array_equal(single, first[0][0])


def test_settings_change_the_search(default_robot: twohands.Robot) -> None:
    arm = default_robot.arms["left"]
    targets = arm.fk_batch(arm.random_configurations(500, seed=18))
    _, coarse = arm.ik_batch(targets, solver="analytic", redundancy_steps=1)
    _, fine = arm.ik_batch(targets, solver="analytic")
    assert coarse.sum() < fine.sum()  # one swivel sample (the seed's) solves fewer targets
    _, one_start = arm.ik_batch(targets, solver="numeric", max_restarts=0, max_iterations=5)
    assert one_start.sum() < fine.sum()


def test_core_arm_ik_from_the_robot_model_matches(default_robot: twohands.Robot) -> None:
    """The Arm's IK runs on a chain rebuilt from its kinematics at q = 0; the model's own chain agrees."""
    arm = default_robot.arms["right"]
    direct = twohands._core.ArmIk.from_robot(default_robot._core, "right")
    targets = arm.fk_batch(arm.random_configurations(300, seed=19))
    seeds = np.tile(arm.home, (len(targets), 1))
    for solver in ("analytic", "numeric"):
        a, a_ok = direct.solve_batch(targets.reshape(-1, 16), seeds, solver)
        b, b_ok = arm.ik_batch(targets, solver=solver)
        np.testing.assert_array_equal(a_ok, b_ok)
        np.testing.assert_allclose(a[a_ok], b[b_ok], atol=1e-7)


def singular_configurations(arm: twohands.Arm, count: int, seed: int) -> np.ndarray:
    """Issue 12's targets: half with the elbow straight (q4 = 0), half stretched out (q2, q4, q6
    within ±0.02 rad of 0), the other joints uniform within the limits."""
    configurations = arm.random_configurations(count, seed=seed)
    rng = np.random.default_rng(seed + 1)
    configurations[0::2, 3] = 0.0
    configurations[1::2][:, [1, 3, 5]] = rng.uniform(-0.02, 0.02, size=(len(configurations[1::2]), 3))
    return configurations


def test_singular_configurations_are_what_they_say() -> None:
    arm = twohands.Robot.default().arms["left"]
    q = singular_configurations(arm, 10, seed=0)
    assert np.all(q[0::2, 3] == 0.0) and np.all(np.abs(q[1::2][:, [1, 3, 5]]) <= 0.02)
    assert np.all(np.abs(q[0::2, 1]) > 0) and np.all(q >= arm.lower) and np.all(q <= arm.upper)


@pytest.mark.parametrize("side", ["left", "right"])
def test_singular_targets_default_robot(default_robot: twohands.Robot, side: str) -> None:
    """Issue 12: at the default tolerances, 2,000 targets per arm (half q4 = 0, half stretched out):
    analytic ≥ 99.9%, numeric ≥ 98%, each solution within the default 1e-9 m / 1e-9 rad."""
    arm = default_robot.arms[side]
    targets = arm.fk_batch(singular_configurations(arm, 2_000, seed=31))
    for solver, required in (("analytic", 0.999), ("numeric", 0.98)):
        solutions, success = arm.ik_batch(targets, solver=solver)
        for kind, rows in (("q4 = 0", slice(0, None, 2)), ("stretched", slice(1, None, 2))):
            assert success[rows].mean() >= required, (solver, kind, success[rows].mean())
        check_round_trip(arm, targets, solutions, success)
        reached = arm.fk_batch(solutions[success])
        assert np.linalg.norm(reached[:, :3, 3] - targets[success][:, :3, 3], axis=1).max() <= 1e-9
        assert rotation_angles(reached, targets[success]).max() <= 1.5e-9  # chord formula vs log3: rounding
    # The damping floor before issue 12 (1e-6) stalls on the stretched-out targets.
    _, before = arm.ik_batch(targets[1:400:2], solver="numeric", damping_floor=1e-6, max_restarts=3)
    assert before.mean() < 0.5, before.mean()


def test_singular_targets_baxter(baxter: twohands.Robot) -> None:
    """The same kind of targets on an arm without an analytic solver (s1, e1, w1 near 0). Baxter's
    link offsets keep its Jacobian away from the LWA 4D's compound singularity, so it solved these
    (and the 600 of 50,000 configurations with the smallest σ_min, down to 1.3e-5) before issue 12 too:
    a regression guard for the arms the numeric solver matters most for."""
    for side in ("left", "right"):
        arm = baxter.arms[side]
        targets = arm.fk_batch(singular_configurations(arm, 600, seed=32))
        solutions, success = arm.ik_batch(targets)
        assert success.mean() >= 0.98, (side, success.mean())
        check_round_trip(arm, targets, solutions, success)


def test_failures_say_why(default_robot: twohands.Robot) -> None:
    arm = default_robot.arms["left"]
    target = arm.fk(np.array([0.3, 0.5, -0.2, 0.0, 0.4, 0.6, 0.1]))
    with pytest.raises(twohands.IkError, match=r"closest configuration within the joint limits is .* above the tolerance \(1\.0e-18 m"):
        arm.ik(target, solver="analytic", position_tolerance=1e-18, orientation_tolerance=1e-18)
    with pytest.raises(twohands.IkError, match=r"none found within the joint limits \(closest: .* m, .* rad\)"):
        arm.ik(target, solver="numeric", position_tolerance=1e-18, orientation_tolerance=1e-18, max_restarts=2)


def test_a_seed_outside_the_limits_is_clamped_with_a_warning(default_robot: twohands.Robot) -> None:
    arm = default_robot.arms["left"]
    checker = twohands.CollisionChecker(default_robot)
    target = arm.fk(arm.random_configurations(1, seed=33)[0])
    outside = arm.home.copy()
    outside[3] = arm.upper[3] + 2.0
    clamped = np.clip(outside, arm.lower, arm.upper)
    message = rf"seed\[3\] = {outside[3]:.6g} is outside the limits \[{arm.lower[3]:.6g}, {arm.upper[3]:.6g}\] of joint '{arm.joint_names[3]}'.*clamped"
    for solver in arm.ik_solvers:
        with pytest.warns(UserWarning, match=message):
            q = arm.ik(target, seed=outside, solver=solver)
        np.testing.assert_array_equal(q, arm.ik(target, seed=clamped, solver=solver))
    with pytest.warns(UserWarning, match=r"seeds\[1, 3\] = .* \(1 value\(s\) outside\); clamped"):
        solutions, _ = arm.ik_batch(np.stack([target, target]), seeds=np.stack([clamped, outside]))
    np.testing.assert_array_equal(solutions[0], solutions[1])
    with pytest.warns(UserWarning, match=message):
        arm.ik_all(target, seed=outside)
    with pytest.warns(UserWarning, match=message):
        checker.ik("left", target, seed=outside)
    with pytest.warns(UserWarning, match=r"seeds\[0, 3\]"):
        checker.ik_batch("left", target[None], seeds=outside[None])
