"""Collision-free IK, analytic branch enumeration and the minimum-distance query."""

from __future__ import annotations

import numpy as np
import pytest

import twohands
from twohands.collision import CollisionChecker


@pytest.fixture(scope="module")
def checker(default_robot: twohands.Robot) -> CollisionChecker:
    return CollisionChecker(default_robot, twohands.Scene.default())


def test_collision_free_solutions_reach_the_target_and_are_free(checker: CollisionChecker, default_robot: twohands.Robot) -> None:
    left, right = default_robot.arms["left"], default_robot.arms["right"]
    rng = np.random.default_rng(4)
    solved = 0
    for q in left.random_configurations(60, seed=9):
        target = left.fk(q)
        other = right.random_configurations(1, int(rng.integers(1 << 30)))[0]
        try:
            solutions = checker.ik("left", target, other_q=other, max_solutions=4)
        except twohands.IkError:
            continue
        solved += 1
        manipulability = [s.manipulability for s in solutions]
        assert manipulability == sorted(manipulability, reverse=True)
        for solution, m in ((s.q, s.manipulability) for s in solutions):
            np.testing.assert_allclose(left.fk(solution), target, atol=1e-8)
            assert (solution >= left.lower).all() and (solution <= left.upper).all()
            assert not checker.in_collision(checker.configuration(solution, other), mode="exact")
            assert m == pytest.approx(left.manipulability(solution))
        distinct = [s.q for s in solutions]
        for i in range(len(distinct)):
            for j in range(i):
                assert np.linalg.norm(distinct[i] - distinct[j]) > 1e-3
    assert solved > 15


def test_seed_distance_ranking(checker: CollisionChecker, default_robot: twohands.Robot) -> None:
    left = default_robot.arms["left"]
    target = left.fk(left.home)
    solutions = checker.ik("left", target, seed=left.home, ranking="seed_distance", max_solutions=5)
    distances = [s.seed_distance for s in solutions]
    assert distances == sorted(distances)
    assert distances[0] < 1e-6  # home itself is free, and nothing is closer to home than home


def test_the_other_arm_and_held_objects_block_solutions(default_robot: twohands.Robot) -> None:
    left, right = default_robot.arms["left"], default_robot.arms["right"]
    checker = CollisionChecker(default_robot)
    # The right gripper parked exactly where the left one is asked to go: no free solution.
    target = right.fk(right.home).copy()
    with pytest.raises(twohands.IkError, match="no collision-free IK solution"):
        checker.ik("left", target, other_q=right.home, max_solutions=1)
    # The same target is fine once the right arm is out of the way.
    away = np.array([-0.74, -0.5, 0.672, 1.9, -0.322, -0.807, 0.245])
    assert not checker.in_collision(checker.configuration(left.home, away), mode="exact")
    assert checker.ik("left", target, other_q=away, max_solutions=1)


def test_ik_settings_reach_the_solver(checker: CollisionChecker, default_robot: twohands.Robot) -> None:
    """The solver runs with the IkSettings given (the run's seed among them), not its defaults."""
    left = default_robot.arms["left"]
    target = left.fk(left.random_configurations(1, seed=21)[0])
    found = checker.ik("left", target, solver="numeric", max_solutions=3, settings=twohands.IkSettings(random_seed=7))
    again = checker.ik("left", target, solver="numeric", max_solutions=3, settings=twohands.IkSettings(random_seed=7))
    assert [s.q.tolist() for s in found] == [s.q.tolist() for s in again]
    starved = twohands.IkSettings(max_iterations=1, max_restarts=0)
    with pytest.raises(twohands.IkError):
        checker.ik("left", target, solver="numeric", settings=starved)
    _, success = checker.ik_batch("left", target[None], solver="numeric", settings=starved)
    assert not success.any()
    assert checker.ik_batch("left", target[None], solver="numeric")[1].all()


def test_ik_batch_matches_single(checker: CollisionChecker, default_robot: twohands.Robot) -> None:
    left = default_robot.arms["left"]
    targets = left.fk_batch(left.random_configurations(40, seed=12))
    solutions, success = checker.ik_batch("left", targets)
    assert success.shape == (40,) and success.sum() > 10
    for target, solution, ok in zip(targets, solutions, success):
        if ok:
            np.testing.assert_allclose(left.fk(solution), target, atol=1e-8)
            assert not checker.in_collision(checker.configuration(solution, default_robot.arms["right"].home), mode="exact")
        else:
            assert np.isnan(solution).all()
    with pytest.raises(ValueError, match=r"targets: expected shape \(N, 4, 4\)"):
        checker.ik_batch("left", targets[:, :3, :])


def test_analytic_branches_at_one_arm_angle(default_robot: twohands.Robot) -> None:
    arm = default_robot.arms["right"]
    target = arm.fk(arm.home)
    solutions, angles = arm.ik_all(target, arm_angle=0.3)
    assert 1 <= len(solutions) <= 8 and np.all(angles == 0.3)
    np.testing.assert_allclose(arm.fk_batch(solutions), np.broadcast_to(target, (len(solutions), 4, 4)), atol=1e-9)
    many, swept = arm.ik_all(target, samples=32)
    assert len(many) > len(solutions) and len(np.unique(swept)) > 8
    np.testing.assert_allclose(arm.fk_batch(many), np.broadcast_to(target, (len(many), 4, 4)), atol=1e-9)
    far = target.copy()
    far[0, 3] += 3.0
    assert len(arm.ik_all(far, arm_angle=0.0)[0]) == 0


def test_min_distance_matches_coal(default_robot: twohands.Robot, checker: CollisionChecker) -> None:
    """The closest pair's distance against coal (through Pinocchio) on the pairs twohands checks
    (its ACM's, and moving links with obstacles; test_collision_oracle.CoalOracle), both ways:
    neither side finds a pair closer than the other does."""
    from test_collision_oracle import CoalOracle

    scene = twohands.Scene.default()
    oracle = CoalOracle(default_robot, checker, list(scene.obstacles))
    rng = np.random.default_rng(2)
    compared, to_obstacles = 0, 0
    for _ in range(2000):
        q = checker.configuration(*(a.random_configurations(1, int(rng.integers(1 << 30)))[0] for a in default_robot.arms.values()))
        if checker.in_collision(q, mode="exact"):
            continue
        distance, pair = checker.min_distance(q)
        assert distance == pytest.approx(oracle.distance(q), abs=1e-6), (q.tolist(), pair)
        compared += 1
        to_obstacles += pair is not None and bool({*pair} & {o.name for o in scene.obstacles})
    assert compared > 200 and to_obstacles > 5, (compared, to_obstacles)


def test_mesh_obstacles_from_a_scene_file(tmp_path, default_robot: twohands.Robot) -> None:
    """A mesh obstacle (STL next to the scene file) blocks like the box it is made of."""
    import trimesh
    import yaml

    trimesh.creation.box(extents=(0.3, 0.3, 0.3)).export(tmp_path / "crate.stl")
    left = default_robot.arms["left"]
    tcp = left.fk(left.home)[:3, 3]
    scene_data = {
        "object": {"shape": {"type": "cylinder", "radius": 0.03, "length": 0.2}},
        "start": {"position": tcp.tolist()},
        "goal": {"position": [0.2, -0.6, 0.8]},
        "obstacles": [{"name": "crate", "shape": {"type": "mesh", "path": "crate.stl"}, "pose": {"position": tcp.tolist()}}],
    }
    (tmp_path / "scene.yaml").write_text(yaml.safe_dump(scene_data))
    scene = twohands.Scene.from_yaml(tmp_path / "scene.yaml")
    checker = CollisionChecker(default_robot, scene)
    home = checker.configuration(left.home, default_robot.arms["right"].home)
    for mode in ("fast", "exact"):
        assert any("crate" in pair for pair in checker.collisions(home, mode)), mode
    moved = scene_data | {"obstacles": [{**scene_data["obstacles"][0], "pose": {"position": [0.9, 0.9, 2.0]}}]}
    (tmp_path / "far.yaml").write_text(yaml.safe_dump(moved))
    assert not CollisionChecker(default_robot, twohands.Scene.from_yaml(tmp_path / "far.yaml")).in_collision(home, mode="exact")
