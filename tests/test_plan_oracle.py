"""The default scene's plan against the Pinocchio + coal oracle, and the oracle against planted faults.

Each fault is planted in a copy of the default plan and must add a violation of its kind that
the plan itself does not have: a check that cannot fail would pass any plan.
"""

from __future__ import annotations

import numpy as np
import pytest

import twohands
from twohands.collision import CollisionChecker
from twohands.plan import Plan, Trajectory
from twohands.planner import plan_task as plan
from twohands.scene import Scene

from plan_oracle import JOINT_STEP, PlanOracle, check_plan, dense_states, inspect_plan


@pytest.fixture(scope="module")
def default_scene() -> Scene:
    return Scene.default()


@pytest.fixture(scope="module")
def default_plan(default_scene: Scene, default_robot: twohands.Robot, default_map: twohands.ReachabilityMap) -> Plan:
    return plan(default_scene, robot=default_robot, reach_map=default_map)


@pytest.fixture(scope="module")
def baseline(default_plan: Plan, default_scene: Scene, default_robot: twohands.Robot) -> list[str]:
    return check_plan(default_plan, default_scene, default_robot)


def with_positions(plan_: Plan, positions: np.ndarray) -> Plan:
    trajectory = Trajectory(joint_names=plan_.trajectory.joint_names, time=plan_.trajectory.time, position=positions.tolist())
    return plan_.model_copy(update={"trajectory": trajectory})


def segment(plan_: Plan, name: str):
    return next(s for s in plan_.segments if s.name == name)


def row_at(plan_: Plan, t: float) -> int:
    return int(np.searchsorted(plan_.trajectory.time, t))


def new_violations(found: list[str], baseline: list[str], kind: str) -> list[str]:
    return [v for v in found if v.startswith(kind) and v not in baseline]


def test_default_plan_passes_the_oracle(default_plan: Plan, default_scene: Scene, default_robot: twohands.Robot) -> None:
    assert default_plan.strategy == "handover_left_to_right", default_plan.reason
    check = inspect_plan(default_plan, default_scene, default_robot)
    # The dense check visits at least one state per 0.5° of the largest joint motion.
    assert check.states > 1000
    assert not check.violations, "\n".join(check.violations)


def test_the_oracle_skips_only_pairs_twohands_disables_as_adjacent_or_static(default_scene: Scene, default_robot: twohands.Robot) -> None:
    """The oracle compares every pair of links but those joined in Pinocchio's tree or fixed to the
    same joint: stricter than twohands' ACM, whose sampled "never" pairs (and "always" ones, where
    a robot has them) it checks too."""
    oracle = PlanOracle(default_scene, default_robot)
    allowed = {tuple(sorted(pair)): reason for pair, reason in CollisionChecker(default_robot).allowed_pairs().items()}
    compared = {tuple(sorted((oracle.names[i], oracle.names[j]))) for i, j in oracle.pairs}
    links = sorted(oracle.robot_links)
    skipped = {(a, b) for a in links for b in links if a < b} - compared
    assert skipped and all(allowed.get(pair) in ("adjacent", "static") for pair in skipped), {pair: allowed.get(pair) for pair in skipped}
    assert "never" in {reason for pair, reason in allowed.items() if pair in compared}
    obstacles = {item.name for item in default_scene.obstacles} | {default_scene.object.name}
    assert {(link, other) for link in links for other in obstacles} <= {(a, b) if a in oracle.robot_links else (b, a) for a, b in compared}


def test_dense_states_keep_within_the_step() -> None:
    times = np.array([0.0, 1.0, 1.5, 3.0])
    positions = np.array([[0.0, 0.0], [0.3, 0.01], [0.3, 0.01], [-0.2, 0.0]])
    t, q = dense_states(times, positions, np.array([False, True]), 0.0, 3.0)
    assert t[0] == 0.0 and t[-1] == 3.0 and np.all(np.diff(t) >= 0)
    steps = np.abs(np.diff(q, axis=0))
    assert steps[:, 0].max() <= JOINT_STEP + 1e-12 and steps[:, 1].max() <= 2e-4 + 1e-12
    # 0.8 rad of motion in 0.5° steps, not more than a few extra states.
    assert len(t) <= 0.8 / JOINT_STEP + 60
    np.testing.assert_allclose(q, np.column_stack([np.interp(t, times, positions[:, j]) for j in range(2)]), atol=1e-12)


def test_a_hand_moved_into_the_table_is_a_collision(default_plan: Plan, default_scene: Scene, default_robot: twohands.Robot, baseline: list[str]) -> None:
    left = default_robot.arms["left"]
    # The left TCP 5 cm below the table's top, pointing down.
    inside = np.eye(4)
    inside[:3, :3] = np.diag([1.0, -1.0, -1.0])
    inside[:3, 3] = (0.55, 0.30, 0.67)
    into_the_table = left.ik(inside)
    positions = default_plan.trajectory.positions().copy()
    moving = segment(default_plan, "left: to the pregrasp")
    k = row_at(default_plan, (moving.t_start + moving.t_end) / 2)
    positions[k, :7] = into_the_table
    found = new_violations(check_plan(with_positions(default_plan, positions), default_scene, default_robot), baseline, "collision")
    assert any("table" in v and "left_" in v for v in found), found


def test_a_velocity_spike_is_caught(default_plan: Plan, default_scene: Scene, default_robot: twohands.Robot, baseline: list[str]) -> None:
    positions = default_plan.trajectory.positions().copy()
    moving = segment(default_plan, "left: carry to the handover")
    k = row_at(default_plan, (moving.t_start + moving.t_end) / 2)
    positions[k, 0] += 0.02  # rad in one 10 ms sample: 2 rad/s against 0.436
    found = new_violations(check_plan(with_positions(default_plan, positions), default_scene, default_robot), baseline, "velocity")
    assert any("left_arm_1_joint" in v for v in found), found


def test_a_joint_past_its_limit_is_caught(default_plan: Plan, default_scene: Scene, default_robot: twohands.Robot, baseline: list[str]) -> None:
    positions = default_plan.trajectory.positions().copy()
    positions[:, 15] = np.minimum(positions[:, 15] + 0.001, 0.0505)  # the left fingers open 0.5 mm past 0.05 m at home
    found = new_violations(check_plan(with_positions(default_plan, positions), default_scene, default_robot), baseline, "position")
    assert any("left_finger_2_joint" in v for v in found), found


def test_a_goal_moved_5_mm_is_caught(default_plan: Plan, default_scene: Scene, default_robot: twohands.Robot, baseline: list[str]) -> None:
    goal = default_scene.goal
    moved = default_scene.model_copy(update={"goal": goal.model_copy(update={"position": (goal.position[0] + 0.005, *goal.position[1:])})})
    found = new_violations(check_plan(default_plan, moved, default_robot), baseline, "goal")
    assert found and "5.00 mm" in found[0], found


def shifted_hold(hold, dy: float):
    pose = hold.object_in_tcp
    return hold.model_copy(update={"object_in_tcp": pose.model_copy(update={"position": (pose.position[0], pose.position[1] + dy, pose.position[2])})})


def test_a_hold_that_teleports_the_object_is_caught(default_plan: Plan, default_scene: Scene, default_robot: twohands.Robot, baseline: list[str]) -> None:
    holds = default_plan.holds[:-1] + [shifted_hold(default_plan.holds[-1], 0.005)]
    found = check_plan(default_plan.model_copy(update={"holds": holds}), default_scene, default_robot)
    assert new_violations(found, baseline, "hold"), found
    assert new_violations(found, baseline, "goal"), found


def test_holds_that_disagree_during_the_exchange_are_caught(default_plan: Plan, default_scene: Scene, default_robot: twohands.Robot, baseline: list[str]) -> None:
    """The plan's holds meet at an instant; held on by the left hand while it opens, they overlap,
    and a right hold 5 mm off then places the object in two places at once."""
    first, second = default_plan.holds
    opened = segment(default_plan, "left: open")
    overlapping = [first.model_copy(update={"t_end": opened.t_end}), second]
    assert not new_violations(check_plan(default_plan.model_copy(update={"holds": overlapping}), default_scene, default_robot), baseline, "exchange")
    overlapping[1] = shifted_hold(second, 0.005)
    found = check_plan(default_plan.model_copy(update={"holds": overlapping}), default_scene, default_robot)
    assert any("5.00 mm" in v for v in new_violations(found, baseline, "exchange")), found


def test_not_ending_at_home_is_caught(default_plan: Plan, default_scene: Scene, default_robot: twohands.Robot, baseline: list[str]) -> None:
    home = segment(default_plan, "right: home")
    k = row_at(default_plan, (home.t_start + home.t_end) / 2)
    trajectory = Trajectory(
        joint_names=default_plan.trajectory.joint_names, time=default_plan.trajectory.time[:k], position=default_plan.trajectory.position[:k]
    )
    found = new_violations(check_plan(default_plan.model_copy(update={"trajectory": trajectory}), default_scene, default_robot), baseline, "home")
    assert any("right arm ends" in v for v in found), found


def test_the_gripper_may_touch_the_object_only_while_it_holds_it(default_plan: Plan, default_scene: Scene, default_robot: twohands.Robot, baseline: list[str]) -> None:
    """Without its holds, the plan leaves the object at the start: the left hand then lifts and carries
    it through nothing, but the right hand's grasp at the handover has no object to hold, and the
    object never reaches the goal. With holds but the left hand's hold ended at the lift, the object
    would stay in the closed fingers and collide."""
    found = check_plan(default_plan.model_copy(update={"holds": []}), default_scene, default_robot)
    assert new_violations(found, baseline, "goal"), found
    first = default_plan.holds[0]
    lift = segment(default_plan, "left: lift")
    cut = first.model_copy(update={"t_end": lift.t_end})
    found = check_plan(default_plan.model_copy(update={"holds": [cut] + default_plan.holds[1:]}), default_scene, default_robot)
    held_through = [v for v in new_violations(found, baseline, "collision") if "left_" in v and default_scene.object.name in v]
    assert held_through, found
