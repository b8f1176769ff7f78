"""Continuous motion checks: a segment is free only if every configuration on it is.

Discrete checks look at states every ``max_step``, so a hand can pass through a thin plate between
two of them. ``continuous=True`` certifies the stretches between the states too (docs/collision.md).
The references are coal (through Pinocchio) and twohands' own per-state checks, both at a
0.0005 rad step, on short segments whose ends are free, near and through thin plates and rods, and
with the two hands close together.
"""

from __future__ import annotations

import numpy as np
import pytest

import twohands
from twohands.collision import CollisionChecker

from test_collision_oracle import CoalOracle, about_x, obstacle, signed_distance

FINE_STEP = 0.0005  # rad: the references' step
SEGMENTS = 2000


def thin_scene() -> list:
    """A 5 mm shelf, a 5 mm divider, a 1 cm rod and an 8 mm post where the default robot's hands work."""
    return [
        obstacle("shelf", {"type": "box", "size": [0.3, 0.3, 0.005]}, (0.65, 0.35, 0.72)),
        obstacle("divider", {"type": "box", "size": [0.25, 0.005, 0.2]}, (0.8, 0.0, 0.75)),
        obstacle("rod", {"type": "cylinder", "radius": 0.005, "length": 0.3}, (0.75, -0.3, 0.7), about_x(np.pi / 2)),
        obstacle("post", {"type": "cylinder", "radius": 0.004, "length": 0.4}, (0.5, -0.15, 0.8)),
    ]


def segments(robot: twohands.Robot, checker: CollisionChecker, obstacles: list, count: int, seed: int, near: float = 0.04) -> tuple[np.ndarray, np.ndarray]:
    """Short segments (0.02-0.12 rad, one arm or both moving) whose ends are free: three quarters
    start with a hand within ``near`` of a thin obstacle, a quarter with the two hands 4-15 cm apart."""
    rng = np.random.default_rng(seed)
    left, right = robot.arms["left"], robot.arms["right"]

    def near_pool(arm: twohands.Arm, salt: int) -> np.ndarray:
        q = arm.random_configurations(60_000, seed=seed * 10 + salt)
        tcp = arm.fk_batch(q)[:, :3, 3]
        q = q[np.min([np.abs(signed_distance(tcp, item)) for item in obstacles], axis=0) < near]
        other = robot.arms["right" if arm.name == "left" else "left"].home
        dual = np.hstack([q, np.tile(other, (len(q), 1))]) if arm.name == "left" else np.hstack([np.tile(other, (len(q), 1)), q])
        return q[~checker.check_batch(dual, "exact")]

    left_pool, right_pool = near_pool(left, 1), near_pool(right, 2)
    starts = [np.hstack([left_pool[rng.integers(0, len(left_pool), count)], right_pool[rng.integers(0, len(right_pool), count)]])]
    q_left, q_right = left.random_configurations(4000, seed=seed * 10 + 3), right.random_configurations(4000, seed=seed * 10 + 4)
    p_left, p_right = left.fk_batch(q_left)[:, :3, 3], right.fk_batch(q_right)[:, :3, 3]
    gaps = np.linalg.norm(p_left[:, None] - p_right[None], axis=2)
    pairs = np.argwhere((gaps > 0.04) & (gaps < 0.15))
    pick = pairs[rng.integers(0, len(pairs), count // 3)]
    starts.append(np.hstack([q_left[pick[:, 0]], q_right[pick[:, 1]]]))
    start = np.vstack(starts)
    direction = rng.normal(size=start.shape)
    moving = rng.integers(0, 3, len(start))  # 0: left arm only, 1: right arm only, 2: both
    direction[moving == 0, left.dof :] = 0
    direction[moving == 1, : left.dof] = 0
    direction /= np.abs(direction).max(axis=1, keepdims=True)
    lower, upper = np.concatenate([left.lower, right.lower]), np.concatenate([left.upper, right.upper])
    end = np.clip(start + rng.uniform(0.02, 0.12, (len(start), 1)) * direction, lower, upper)
    free = ~checker.check_batch(start, "exact") & ~checker.check_batch(end, "exact")
    return start[free], end[free]


def reference(checker: CollisionChecker, start: np.ndarray, end: np.ndarray, mode: str) -> np.ndarray:
    """What a continuous check must flag: a contact at any state of a fine exact check, and in
    fast mode also whatever fast mode flags at the states of the discrete check (fast mode checks
    the states in fast mode, the segment between them exactly)."""
    dense = checker.check_motions(start, end, FINE_STEP, "exact")
    return dense | checker.check_motions(start, end, 0.02, "fast") if mode == "fast" else dense


@pytest.fixture(scope="module")
def thin(default_robot: twohands.Robot):
    obstacles = thin_scene()
    checker = CollisionChecker(default_robot)
    checker.set_obstacles(obstacles)
    start, end = segments(default_robot, checker, obstacles, 2 * SEGMENTS, seed=5)
    return checker, obstacles, start[:SEGMENTS], end[:SEGMENTS]


def test_continuous_checks_miss_nothing_coal_finds(default_robot: twohands.Robot, thin) -> None:
    checker, obstacles, start, end = thin
    assert len(start) >= 2000
    oracle = CoalOracle(default_robot, checker, obstacles)
    flagged = {mode: checker.check_motions(start, end, 0.02, mode, continuous=True) for mode in ("fast", "exact")}
    discrete = checker.check_motions(start, end, 0.02, "exact")
    misses, coal_hits, between_states = [], 0, 0
    for i in range(len(start)):
        states = int(np.ceil(np.abs(end[i] - start[i]).max() / FINE_STEP))
        hit = any(oracle.collides(start[i] + t * (end[i] - start[i])) for t in np.linspace(0, 1, states + 1))
        coal_hits += hit
        between_states += hit and not discrete[i]
        if hit and not (flagged["fast"][i] and flagged["exact"][i]):
            misses.append((i, bool(flagged["fast"][i]), bool(flagged["exact"][i])))
    assert not misses, f"{len(misses)} segments coal finds colliding at a {FINE_STEP} rad step are called free (index, fast, exact): {misses[:5]}"
    # The sample holds what the continuous mode is for: contacts between the 0.02 rad states.
    assert coal_hits >= 50 and between_states >= 5, (coal_hits, between_states)


@pytest.mark.parametrize("mode", ["fast", "exact"])
def test_continuous_checks_flag_what_dense_state_checks_flag_and_little_more(thin, mode: str) -> None:
    checker, _, start, end = thin
    continuous = checker.check_motions(start, end, 0.02, mode, continuous=True)
    dense = reference(checker, start, end, mode)
    missed = np.flatnonzero(dense & ~continuous)
    assert missed.size == 0, f"segments a {FINE_STEP} rad state check flags, called free: {missed[:10]}"
    # What it flags beyond them: contacts between the fine states, or within the depth tolerance.
    assert (continuous & ~dense).sum() <= 0.005 * len(start), (continuous & ~dense).sum()
    # The same verdicts one segment at a time, on the checker's kept workspace.
    for i in range(0, len(start), 97):
        assert checker.check_motion(start[i], end[i], 0.02, mode, continuous=True) == continuous[i]


@pytest.fixture(scope="module")
def held(default_robot: twohands.Robot):
    """A box in the left hand, a cylinder in the right, on a checker of their own."""
    obstacles = thin_scene()
    checker = CollisionChecker(default_robot)
    checker.set_obstacles(obstacles)
    checker.attach("left", {"type": "box", "size": [0.08, 0.06, 0.24]}, np.array([[1.0, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.10], [0, 0, 0, 1]]))
    checker.attach("right", {"type": "cylinder", "radius": 0.03, "length": 0.25}, np.array([[1.0, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.11], [0, 0, 0, 1]]))
    start, end = segments(default_robot, checker, obstacles, 1500, seed=6, near=0.2)
    return checker, start, end


@pytest.mark.parametrize("mode", ["fast", "exact"])
def test_continuous_checks_with_held_objects(held, mode: str) -> None:
    checker, start, end = held
    assert len(start) >= 500, len(start)
    continuous = checker.check_motions(start, end, 0.02, mode, continuous=True)
    dense = reference(checker, start, end, mode)
    assert dense.sum() >= 10, dense.sum()
    missed = np.flatnonzero(dense & ~continuous)
    assert missed.size == 0, f"segments with held objects a {FINE_STEP} rad state check flags, called free: {missed[:10]}"
    assert (continuous & ~dense).sum() <= 0.01 * len(start), (continuous & ~dense).sum()


def test_depth_tolerance_is_validated(default_robot: twohands.Robot, thin) -> None:
    checker = thin[0]
    q = checker.configuration(default_robot.arms["left"].home, default_robot.arms["right"].home)
    for bad in (0.0, -1e-3, float("nan"), float("inf")):
        with pytest.raises(twohands.TwohandsError, match="depth_tolerance"):
            checker.check_motion(q, q + 0.1, continuous=True, depth_tolerance=bad)
        with pytest.raises(twohands.TwohandsError, match="depth_tolerance"):
            checker.check_motions(q[None], q[None] + 0.1, continuous=True, depth_tolerance=bad)
