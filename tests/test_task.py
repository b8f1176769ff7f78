"""Task evaluation and handover pose selection on constructed cases."""

from __future__ import annotations

import numpy as np
import pytest

import twohands
from twohands.poses import matrix_to_quaternion, pose_matrix, quaternion_to_matrix
from twohands.task import HandoverSettings, evaluate_task, handover_candidates


def slerp_reference(q0: np.ndarray, q1: np.ndarray, t: float) -> np.ndarray:
    """Textbook quaternion slerp along the shorter arc."""
    q0, q1 = np.asarray(q0, float), np.asarray(q1, float)
    if np.dot(q0, q1) < 0:
        q1 = -q1
    angle = np.arccos(np.clip(np.dot(q0, q1), -1, 1))
    if angle < 1e-12:
        return q0
    return (np.sin((1 - t) * angle) * q0 + np.sin(t * angle) * q1) / np.sin(angle)


def same_rotation(qa, qb, atol=1e-9) -> bool:
    return np.allclose(quaternion_to_matrix(qa), quaternion_to_matrix(qb), atol=atol)


def test_fig1_task_is_a_left_to_right_handover(default_map: twohands.ReachabilityMap) -> None:
    scene = twohands.Scene.default()
    evaluation = evaluate_task(default_map, scene.start.matrix(), scene.goal.matrix())
    assert evaluation.strategy == "handover_left_to_right"
    assert evaluation.start["left"].reachable and not evaluation.start["right"].reachable
    assert evaluation.goal["right"].reachable and not evaluation.goal["left"].reachable
    assert "left arm picks" in evaluation.reason and "right arm places" in evaluation.reason
    assert evaluation.handover_pose is not None and len(evaluation.handover_candidates) > 10


def test_reverse_task_is_right_to_left(default_map: twohands.ReachabilityMap) -> None:
    scene = twohands.Scene.default()
    assert evaluate_task(default_map, scene.goal.matrix(), scene.start.matrix()).strategy == "handover_right_to_left"


def test_far_pose_is_infeasible_with_reason(default_map: twohands.ReachabilityMap) -> None:
    scene = twohands.Scene.default()
    far = pose_matrix([3.0, 0.0, 1.0])
    evaluation = evaluate_task(default_map, scene.start.matrix(), far)
    assert evaluation.strategy == "infeasible"
    assert "goal (3.000, 0.000, 1.000) is outside both arms' workspace" in evaluation.reason
    assert "start (0.550, 0.500, 0.860) is reachable by the left arm" in evaluation.reason
    assert evaluation.handover_candidates == []
    # Start reachable only by the left arm, goal only by the left arm's unreachable side: the reason names arms.
    behind = pose_matrix([-0.6, -0.9, 0.9])
    evaluation = evaluate_task(default_map, scene.start.matrix(), behind)
    assert evaluation.strategy in ("infeasible", "handover_left_to_right")
    if evaluation.strategy == "infeasible":
        assert "unreachable for the left arm" in evaluation.reason


def test_single_arm_tasks(default_map: twohands.ReachabilityMap) -> None:
    left_only_a, left_only_b = pose_matrix([0.55, 0.50, 0.86]), pose_matrix([0.35, 0.65, 0.80])
    evaluation = evaluate_task(default_map, left_only_a, left_only_b)
    assert evaluation.strategy == "single_left" and "only the left arm" in evaluation.reason
    mirrored = [pose_matrix([0.55, -0.50, 0.86]), pose_matrix([0.35, -0.65, 0.80])]
    assert evaluate_task(default_map, *mirrored).strategy == "single_right"
    # In the middle both arms reach: the one with the higher manipulability at the two poses wins.
    a, b = pose_matrix([0.45, 0.05, 0.85]), pose_matrix([0.45, 0.10, 0.85])
    evaluation = evaluate_task(default_map, a, b)
    assert evaluation.strategy in ("single_left", "single_right")
    scores = {arm: evaluation.start[arm].manipulability + evaluation.goal[arm].manipulability for arm in ("left", "right")}
    assert evaluation.strategy == f"single_{max(scores, key=scores.get)}"
    assert "higher manipulability" in evaluation.reason


def test_unusable_approach_directions_are_named(default_map: twohands.ReachabilityMap) -> None:
    scene = twohands.Scene.default()
    evaluation = evaluate_task(default_map, scene.start.matrix(), scene.goal.matrix(), goal_usable=0)
    assert evaluation.strategy == "infeasible"
    assert "only with approach directions that no grasp can use" in evaluation.reason
    assert "right arm" in evaluation.reason


def test_candidates_are_near_the_segment_and_reachable_by_both(default_map: twohands.ReachabilityMap) -> None:
    scene = twohands.Scene.default()
    start, goal = scene.start.matrix(), scene.goal.matrix()
    evaluation = evaluate_task(default_map, start, goal, HandoverSettings(max_candidates=1000))
    assert not evaluation.vicinity_widened
    assert evaluation.vicinity == pytest.approx(3 * default_map.resolution)
    positions = np.array([c.position for c in evaluation.handover_candidates])
    ps, pg = start[:3, 3], goal[:3, 3]
    t = np.clip((positions - ps) @ (pg - ps) / np.dot(pg - ps, pg - ps), 0, 1)
    distances = np.linalg.norm(positions - (ps + t[:, None] * (pg - ps)), axis=1)
    assert (distances <= evaluation.vicinity + 1e-12).all()
    np.testing.assert_allclose([c.t for c in evaluation.handover_candidates], t, atol=1e-12)
    assert default_map.reachable("left", positions).all() and default_map.reachable("right", positions).all()
    scores = [c.score for c in evaluation.handover_candidates]
    assert scores == sorted(scores, reverse=True)
    for c in evaluation.handover_candidates:
        assert c.score == pytest.approx(0.5 * (c.manipulability["left"] + c.manipulability["right"]))
    # The best candidate is the argmax of the mean manipulability over all qualifying voxels.
    left, right = default_map.manipulability("left"), default_map.manipulability("right")
    best = max(0.5 * (left[v] + right[v]) for v in map(tuple, np.floor((positions - default_map.origin) / default_map.resolution).astype(int)))
    assert evaluation.handover_candidates[0].score == pytest.approx(best)


def test_rotation_is_slerp_with_exact_endpoints(default_map: twohands.ReachabilityMap) -> None:
    qs = np.array([0.0, 0.0, 0.0, 1.0])
    qg = np.array([0.0, 0.0, np.sin(np.pi / 4), np.cos(np.pi / 4)])  # 90° about z
    # Start and goal both in the region both arms reach, so voxels beyond each end clamp t to 0 and 1.
    start, goal = pose_matrix([0.40, -0.05, 0.85], qs), pose_matrix([0.40, 0.05, 0.85], qg)
    selection = handover_candidates(default_map, start, goal, HandoverSettings(max_candidates=10_000))
    ts = np.array([c.t for c in selection.candidates])
    assert (ts == 0).any() and (ts == 1).any() and ((ts > 0) & (ts < 1)).any()
    for c in selection.candidates:
        assert same_rotation(c.orientation, slerp_reference(qs, qg, c.t))
        if c.t == 0:
            np.testing.assert_array_equal(c.pose[:3, :3], start[:3, :3])
        if c.t == 1:
            assert np.abs(c.pose[:3, :3] - goal[:3, :3]).max() < 1e-15


def test_vicinity_widens_when_empty(default_map: twohands.ReachabilityMap) -> None:
    # A segment entirely on the left arm's side: no voxel both arms reach lies within 3 voxels of it.
    start, goal = pose_matrix([0.2, 0.85, 0.9]), pose_matrix([0.4, 0.95, 0.9])
    selection = handover_candidates(default_map, start, goal, HandoverSettings(vicinity_voxels=1.0))
    assert selection.vicinity_widened and selection.vicinity > selection.requested_vicinity
    assert selection.candidates


def test_alternative_criteria(default_map: twohands.ReachabilityMap) -> None:
    scene = twohands.Scene.default()
    start, goal = scene.start.matrix(), scene.goal.matrix()
    results = {c: handover_candidates(default_map, start, goal, HandoverSettings(criterion=c, max_candidates=5000)) for c in ("average", "max_min", "product", "midpoint")}
    everything = results["average"].candidates
    for criterion, key in (("max_min", lambda c: min(c.manipulability.values())), ("product", lambda c: c.manipulability["left"] * c.manipulability["right"])):
        assert results[criterion].candidates[0].score == pytest.approx(max(key(c) for c in everything))
    midpoint = 0.5 * (start[:3, 3] + goal[:3, 3])
    nearest = min(np.linalg.norm(np.array(c.position) - midpoint) for c in everything)
    assert np.linalg.norm(np.array(results["midpoint"].candidates[0].position) - midpoint) == pytest.approx(nearest)
    with pytest.raises(ValueError, match="criterion"):
        HandoverSettings(criterion="best")


def test_bad_poses(default_map: twohands.ReachabilityMap) -> None:
    with pytest.raises(ValueError, match="start: expected a 4x4"):
        evaluate_task(default_map, np.eye(3), np.eye(4))
    skewed = np.eye(4)
    skewed[0, 1] = 0.5
    with pytest.raises(ValueError, match="goal: rotation part is not a proper rotation"):
        evaluate_task(default_map, np.eye(4), skewed)
    nan = np.eye(4)
    nan[1, 3] = np.nan
    with pytest.raises(ValueError, match=r"start\[7\]"):
        evaluate_task(default_map, nan, np.eye(4))


def test_quaternion_helpers_round_trip() -> None:
    rng = np.random.default_rng(0)
    for _ in range(200):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        back = matrix_to_quaternion(quaternion_to_matrix(q))
        assert same_rotation(back, q, atol=1e-12)
