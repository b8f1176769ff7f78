"""CollisionChecker behaviour on the default robot and scene: contacts, held objects, motions, errors.

Configurations are found without IK: by searching random samples for the wanted situation.
The comparison against coal is in test_collision_oracle.py.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np
import pytest

import twohands
from twohands.collision import CollisionChecker

BOTTLE = {"type": "cylinder", "radius": 0.035, "length": 0.28}
# Held along the TCP axis, centred 10 cm out (z -4..+24 cm in the TCP frame): it runs between
# the open fingers (z -5..+2 cm) and stops 1 cm short of the palm, clear of the wrist's spheres.
#: Wide enough that the open jaws sink into it: it touches its own gripper, which must not count.
WIDE_CAN = {"type": "cylinder", "radius": 0.06, "length": 0.28}
BOTTLE_IN_TCP = np.array([[1.0, 0, 0, 0], [0, 1.0, 0, 0], [0, 0, 1.0, 0.10], [0, 0, 0, 1.0]])


@pytest.fixture(scope="module")
def scene() -> twohands.Scene:
    return twohands.Scene.default()


@pytest.fixture(scope="module")
def checker(default_robot: twohands.Robot, scene: twohands.Scene) -> CollisionChecker:
    return CollisionChecker(default_robot, scene)


@pytest.fixture(scope="module")
def home(checker: CollisionChecker, default_robot: twohands.Robot) -> np.ndarray:
    return checker.configuration(default_robot.arms["left"].home, default_robot.arms["right"].home)


def random_dual(robot: twohands.Robot, count: int, seed: int) -> np.ndarray:
    return np.hstack([robot.arms["left"].random_configurations(count, seed=seed), robot.arms["right"].random_configurations(count, seed=seed + 1)])


def box_depth(points: np.ndarray, obstacle) -> np.ndarray:
    """How far world points lie inside a box obstacle (negative outside)."""
    pose = obstacle.pose.matrix()
    local = (points - pose[:3, 3]) @ pose[:3, :3]
    return (np.asarray(obstacle.shape.size) / 2 - np.abs(local)).min(axis=1)


@pytest.fixture(scope="module")
def left_in_table(checker: CollisionChecker, default_robot: twohands.Robot, scene: twohands.Scene, home: np.ndarray) -> np.ndarray:
    """Right arm at home, the left arm's TCP 5 cm or more inside the table; the rest free."""
    left = default_robot.arms["left"]
    candidates = left.random_configurations(20_000, seed=5)
    depth = box_depth(left.fk_batch(candidates)[:, :3, 3], scene.obstacle("table"))
    for arm_q in candidates[np.argsort(-depth)][:200]:
        q = checker.configuration(arm_q, home[left.dof :])
        pairs = checker.collisions(q, "exact")
        if pairs and all("table" in p for p in pairs):
            return q
    pytest.fail("no left arm configuration reaches into the table without other contacts")


def test_home_is_collision_free(checker: CollisionChecker, home: np.ndarray) -> None:
    for mode in ("fast", "exact"):
        assert not checker.in_collision(home, mode)
        assert checker.collisions(home, mode) == []


def test_arm_pushed_into_the_table_collides_with_it(checker: CollisionChecker, left_in_table: np.ndarray) -> None:
    for mode in ("fast", "exact"):
        assert checker.in_collision(left_in_table, mode)
        pairs = checker.collisions(left_in_table, mode)
        table_pairs = [p for p in pairs if "table" in p]
        assert table_pairs, f"{mode}: {pairs}"
        assert all(other.startswith("left_") for p in table_pairs for other in p if other != "table"), pairs


def test_grippers_brought_together_collide(checker: CollisionChecker, default_robot: twohands.Robot) -> None:
    left, right = default_robot.arms["left"], default_robot.arms["right"]
    q_left, q_right = left.random_configurations(3000, seed=21), right.random_configurations(3000, seed=22)
    p_left, p_right = left.fk_batch(q_left)[:, :3, 3], right.fk_batch(q_right)[:, :3, 3]
    distance = np.linalg.norm(p_left[:, None, :] - p_right[None, :, :], axis=2)
    close = np.argwhere(distance < 0.02)
    assert len(close) > 10, "no pair of TCPs within 2 cm in the sample"
    finger_pairs = {p: r for p, r in checker.allowed_pairs().items() if {p[0].split("_")[0], p[1].split("_")[0]} == {"left", "right"} and all(n in left.gripper_links + right.gripper_links for n in p)}
    found = 0
    for i, j in close[np.argsort(distance[close[:, 0], close[:, 1]])]:
        q = checker.configuration(q_left[i], q_right[j])
        for mode in ("fast", "exact"):
            # Each TCP has a 1 cm ball of finger around it (closed fingers: 2 x 3 x 7 cm about the TCP
            # axis, the TCP 2 cm below the tips), so TCPs under 2 cm apart put finger inside finger.
            assert checker.in_collision(q, mode), (
                f"TCPs {distance[i, j]:.4f} m apart at q = {q.round(6).tolist()}: {mode} finds no collision "
                f"(reports {checker.collisions(q, mode)}); ACM: {finger_pairs}"
            )
        pairs = checker.collisions(q, "exact")
        if any({a.split("_")[0], b.split("_")[0]} == {"left", "right"} for a, b in pairs):
            found += 1
    # TCPs 2 cm apart put the fingers inside each other: the two arms collide (other contacts may come too).
    assert found >= len(close) // 2, f"{found} of {len(close)} close pairs report a left-right pair"


def test_held_object_collides_with_the_other_arm_not_its_gripper(checker: CollisionChecker, default_robot: twohands.Robot) -> None:
    left = default_robot.arms["left"]
    links = default_robot.link_poses(default_robot.full_configuration(left.home))
    tcp = left.fk(left.home)
    for finger in ("left_finger_1_link", "left_finger_2_link"):
        # The jaws stand open: each finger box (2 x 1.5 x 7 cm, from its link origin up) is 5 cm off
        # the TCP axis, inside the held can's radius (6 cm) over z -4..+2 cm.
        finger_in_tcp = np.linalg.solve(tcp, links[finger])
        assert abs(finger_in_tcp[2, 3] + 0.05) < 1e-9 and np.isclose(abs(finger_in_tcp[1, 3]), 0.05) and abs(finger_in_tcp[0, 3]) < 1e-9
    configurations = random_dual(default_robot, 20_000, seed=31)
    try:
        free = ~checker.check_batch(configurations, "exact")
        checker.attach("left", WIDE_CAN, BOTTLE_IN_TCP, name="bottle")
        with_bottle = checker.check_batch(configurations, "exact")
        hits = np.flatnonzero(free & with_bottle)
        chosen = None
        for i in hits:
            pairs = checker.collisions(configurations[i], "exact")
            assert all(p[0] == "bottle" or p[1] == "bottle" for p in pairs), pairs
            others = {name for p in pairs for name in p if name != "bottle"}
            assert not any(name in left.gripper_links for name in others), f"bottle-left gripper contact reported: {pairs}"
            if others and all(name.startswith("right_") for name in others):
                chosen = i
                assert checker.in_collision(configurations[i], "fast")
                break
        assert chosen is not None, f"no sampled configuration puts the bottle into the right arm ({len(hits)} bottle contacts)"
        q = configurations[chosen]
    finally:
        checker.detach("left")
    assert checker.collisions(q, "exact") == []  # detached: the arms alone are free there


def test_held_object_at_home_is_free(checker: CollisionChecker, home: np.ndarray) -> None:
    try:
        checker.attach("left", BOTTLE, BOTTLE_IN_TCP, name="bottle")
        for mode in ("fast", "exact"):
            assert checker.collisions(home, mode) == [], mode
    finally:
        checker.detach("left")


def test_motion_checks(checker: CollisionChecker, home: np.ndarray, left_in_table: np.ndarray) -> None:
    for mode in ("fast", "exact"):
        flags, states = checker.check_motions_counted(home[None], left_in_table[None], 0.01, mode)
        assert flags.tolist() == [True] and states >= 2
        flags, states = checker.check_motions_counted(home[None], home[None], 0.01, mode)
        assert flags.tolist() == [False] and 1 <= states <= 2
    # The colliding state is the segment's end; a segment that stops short of the table is free
    # if every state on it is: check it state by state.
    steps = np.linspace(0, 1, 101)[:, None]
    states = home + steps * (left_in_table - home)
    first_hit = int(np.argmax(checker.check_batch(states, "exact")))
    assert first_hit > 0
    stop = states[first_hit - 1]
    # The states a check at max_step 0.0025 visits (every 1/n of the segment, n steps of at most
    # max_step in the joint that moves most): all free, so the segment is.
    n = int(np.ceil(np.abs(stop - home).max() / 0.0025))
    fine = home + np.linspace(0, 1, n + 1)[:, None] * (stop - home)
    assert not checker.check_batch(fine, "exact").any()
    assert checker.check_motions(home[None], stop[None], 0.0025, "exact").tolist() == [False]


def test_single_motion_checks_match_batched_ones(checker: CollisionChecker, default_robot: twohands.Robot, home: np.ndarray, left_in_table: np.ndarray) -> None:
    """``check_motion`` (one segment per call, on the checker's reused workspace) gives the
    verdicts of ``check_motions``, also over runs of segments that hold one arm still, which the
    workspace then checks once, with other calls in between."""
    rng = np.random.default_rng(8)
    split = default_robot.arms["left"].dof
    starts, ends = [], []
    for run in range(30):
        held = home + rng.uniform(-0.3, 0.3, home.shape) * (2.5 if run % 6 == 5 else 1.0)
        moving = slice(0, split) if run % 2 == 0 else slice(split, len(home))
        for _ in range(6):
            start, end = held.copy(), held.copy()
            start[moving] = home[moving] + rng.uniform(-0.6, 0.6, split)
            end[moving] = start[moving] + rng.uniform(-0.6, 0.6, split)
            starts.append(start)
            ends.append(end)
    starts, ends = np.array(starts), np.array(ends)
    for mode in ("fast", "exact"):
        batched = checker.check_motions(starts, ends, 0.01, mode, threads=1)
        assert 20 < batched.sum() < len(batched) - 20, batched.sum()
        single = []
        for k, (start, end) in enumerate(zip(starts, ends)):
            single.append(checker.check_motion(start, end, 0.01, mode))
            if k % 7 == 3:
                checker.in_collision(left_in_table, mode)
        assert np.array_equal(np.array(single), batched), mode
        # Small batches run on the same reused workspace as single calls.
        chunked = np.concatenate([checker.check_motions(starts[k : k + 5], ends[k : k + 5], 0.01, mode) for k in range(0, len(starts), 5)])
        assert np.array_equal(chunked, batched), mode
    assert checker.check_motion(home, left_in_table, 0.01) and not checker.check_motion(home.tolist(), home, 0.01)


def test_batch_matches_single(checker: CollisionChecker, default_robot: twohands.Robot) -> None:
    configurations = random_dual(default_robot, 600, seed=41)
    for mode in ("fast", "exact"):
        single = np.array([checker.in_collision(q, mode) for q in configurations])
        assert 0 < single.sum() < len(single)
        assert np.array_equal(checker.check_batch(configurations, mode, threads=1), single)
        assert np.array_equal(checker.check_batch(configurations, mode, threads=0), single)
        reported = np.array([bool(checker.collisions(q, mode)) for q in configurations])
        differ = np.flatnonzero(reported != single)
        assert not len(differ), (
            f"{mode}: collisions() and in_collision() disagree on {len(differ)} of {len(single)} configurations; first: "
            + "; ".join(f"q = {configurations[i].round(6).tolist()}: in_collision {single[i]}, collisions {checker.collisions(configurations[i], mode)}" for i in differ[:2])
        )
    # Exact mode only confirms what fast mode finds.
    assert not (checker.check_batch(configurations, "exact") & ~checker.check_batch(configurations, "fast")).any()
    # Motions of zero length are single states.
    assert np.array_equal(checker.check_motions(configurations, configurations, 0.01, "fast"), checker.check_batch(configurations, "fast"))


def test_default_mode_is_the_checkers(default_robot: twohands.Robot, scene: twohands.Scene) -> None:
    configurations = random_dual(default_robot, 300, seed=43)
    exact = CollisionChecker(default_robot, scene, mode="exact")
    assert np.array_equal(exact.check_batch(configurations), exact.check_batch(configurations, "exact"))
    assert [exact.in_collision(q) for q in configurations[:50]] == [exact.in_collision(q, "exact") for q in configurations[:50]]


def test_deterministic(checker: CollisionChecker, default_robot: twohands.Robot, scene: twohands.Scene) -> None:
    configurations = random_dual(default_robot, 400, seed=51)
    other = CollisionChecker(default_robot, scene, use_cache=False)
    assert other.allowed_pairs() == checker.allowed_pairs()
    for mode in ("fast", "exact"):
        first = checker.check_batch(configurations, mode)
        assert np.array_equal(first, checker.check_batch(configurations, mode))
        assert np.array_equal(first, other.check_batch(configurations, mode))
        assert [checker.collisions(q, mode) for q in configurations[:100]] == [other.collisions(q, mode) for q in configurations[:100]]
    names, centres, radii = checker.world_spheres(configurations[0])
    again = checker.world_spheres(configurations[0])
    assert names == again[0] and np.array_equal(centres, again[1]) and np.array_equal(radii, again[2])
    # A model read back from the cache may differ from a fresh fit in the last bit (seen: 1.1e-16 m).
    names2, centres2, radii2 = other.world_spheres(configurations[0])
    assert names == names2 and np.allclose(centres, centres2, rtol=0, atol=1e-12) and np.allclose(radii, radii2, rtol=0, atol=1e-12)


def test_obstacles_can_be_replaced(checker: CollisionChecker, scene: twohands.Scene, left_in_table: np.ndarray) -> None:
    try:
        checker.set_obstacles([o for o in scene.obstacles if o.name != "table"])
        assert "table" not in checker.obstacle_names
        assert not any("table" in p for p in checker.collisions(left_in_table, "exact"))
    finally:
        checker.set_obstacles(scene.obstacles)
    assert checker.obstacle_names == ["table", "cart"]
    assert any("table" in p for p in checker.collisions(left_in_table, "exact"))


@pytest.mark.parametrize(
    "call, field",
    [
        (lambda c, q: c.in_collision(q[:-1]), "q"),
        (lambda c, q: c.collisions(np.r_[q[:-1], 1.0, 2.0]), "q"),
        (lambda c, q: c.in_collision(np.where(np.arange(len(q)) == 3, np.nan, q)), "q[3]"),
        (lambda c, q: c.collisions(np.where(np.arange(len(q)) == 0, np.inf, q)), "q[0]"),
        (lambda c, q: c.check_batch(np.vstack([q, np.where(np.arange(len(q)) == 5, np.nan, q)])), "configurations[1, 5]"),
        (lambda c, q: c.check_batch(q), "configurations"),
        (lambda c, q: c.in_collision(q, mode="slow"), "mode"),
        (lambda c, q: c.check_batch(q[None], mode="slow"), "mode"),
        (lambda c, q: c.check_motions(q[None], q[None], mode="Fast"), "mode"),
        (lambda c, q: c.check_motions(q[None], np.vstack([q, q])), "ends"),
        (lambda c, q: c.check_motions(q[None], q[None], max_step=0.0), "max_step"),
        (lambda c, q: c.check_motion(q, q, max_step=float("nan")), "max_step"),
        (lambda c, q: c.check_motion(q[:-1], q), "start"),
        (lambda c, q: c.check_motion(q, np.where(np.arange(len(q)) == 2, np.nan, q)), "end[2]"),
        (lambda c, q: c.check_motion(q, q, mode="slow"), "mode"),
        (lambda c, q: c.attach("middle", BOTTLE, np.eye(4)), "arm"),
        (lambda c, q: c.detach("both"), "arm"),
        (lambda c, q: c.attach("left", BOTTLE, np.eye(3)), "object_in_tcp"),
        (lambda c, q: c.attach("left", {"type": "cylinder", "radius": -0.1, "length": 0.2}, np.eye(4)), "radius"),
        (lambda c, q: c.attach("left", {"type": "cone"}, np.eye(4)), "shape.type"),
    ],
)
def test_errors_name_the_field(checker: CollisionChecker, home: np.ndarray, call, field: str) -> None:
    with pytest.raises(ValueError, match=field.replace("[", r"\[").replace("]", r"\]")):
        call(checker, home)
    assert checker.collisions(home) == []  # nothing was left attached


@pytest.mark.parametrize(
    "kwargs, field",
    [({"mode": "slow"}, "mode"), ({"max_error": 0.0}, "max_error"), ({"gripper_max_error": float("nan")}, "gripper_max_error"), ({"acm_samples": 0}, "acm_samples")],
)
def test_constructor_errors_name_the_field(default_robot: twohands.Robot, kwargs: dict, field: str) -> None:
    with pytest.raises(ValueError, match=field):
        CollisionChecker(default_robot, **kwargs)


ARM_MAX_ERROR, GRIPPER_MAX_ERROR = 0.006, 0.005  # CollisionChecker's default budgets


def cover_error(robot: twohands.Robot, body: twohands._core.BodySpheres) -> float:
    """The over-approximation docs/collision.md gives for a link's sphere cover, within its error
    budget e: none for a sphere; for a cylinder of radius r, e on the side and, beyond the caps, the
    bulge R - sqrt(R² - r²) of its end spheres (R = r + e); for a box, within e of every face."""
    budget = GRIPPER_MAX_ERROR if body.gripper else ARM_MAX_ERROR
    (shape,) = robot.link_geometry(body.name, "collision")
    if shape.type == "sphere":
        return 0.0
    if shape.type == "cylinder":
        r = shape.radius
        return max(budget, (r + budget) - np.sqrt((r + budget) ** 2 - r**2))
    assert shape.type == "box", shape
    assert 0.5 * budget < body.max_error <= budget, body
    return body.max_error


def test_sphere_report(checker: CollisionChecker, default_robot: twohands.Robot) -> None:
    report = checker.sphere_report()
    names = [body.name for body in report]
    assert len(names) == len(set(names))
    gripper_links = set(default_robot.arms["left"].gripper_links) | set(default_robot.arms["right"].gripper_links)
    assert {body.name for body in report if body.gripper} == gripper_links
    arm_links = {link for arm in default_robot.arms.values() for link in arm.link_names}
    for body in report:
        if body.moving:
            assert body.spheres > 0, body
            assert body.max_error == pytest.approx(cover_error(default_robot, body), abs=5e-4), body
        else:
            assert body.spheres == 0, body
        if body.gripper:
            assert body.moving and body.max_error <= GRIPPER_MAX_ERROR, body
    moving = {body.name for body in report if body.moving}
    assert {f"{side}_arm_{k}_link" for side in ("left", "right") for k in range(1, 8)} <= moving
    assert "torso" not in moving and moving <= arm_links | gripper_links
    assert sum(body.spheres for body in report) == checker.sphere_count == len(checker.world_spheres(np.zeros(checker.dof))[2])


def test_spheres_cover_the_links(checker: CollisionChecker, default_robot: twohands.Robot) -> None:
    """Points sampled inside every moving link's primitives lie inside that link's spheres."""
    rng = np.random.default_rng(61)
    report = {body.name: body for body in checker.sphere_report()}
    for q in random_dual(default_robot, 5, seed=63):
        full = default_robot.full_configuration(q[:7], q[7:])
        poses = default_robot.link_poses(full)
        names, centres, radii = checker.world_spheres(q)
        names = np.array(names)
        for link, body in report.items():
            if not body.moving:
                continue
            mine = names == link
            for geometry in default_robot.link_geometry(link):
                n = 400
                if geometry.type == "box":
                    local = (rng.random((n, 3)) - 0.5) * np.asarray(geometry.size)
                elif geometry.type == "cylinder":
                    r = geometry.radius * np.sqrt(rng.random(n))
                    angle = rng.random(n) * 2 * np.pi
                    local = np.column_stack([r * np.cos(angle), r * np.sin(angle), (rng.random(n) - 0.5) * geometry.length])
                elif geometry.type == "sphere":
                    direction = rng.normal(size=(n, 3))
                    local = direction / np.linalg.norm(direction, axis=1, keepdims=True) * geometry.radius * rng.random((n, 1)) ** (1 / 3)
                else:
                    continue
                world = (poses[link] @ geometry.origin @ np.column_stack([local, np.ones(n)]).T).T[:, :3]
                gap = np.linalg.norm(world[:, None, :] - centres[mine][None], axis=2) - radii[mine][None]
                assert gap.min(axis=1).max() <= 1e-9, f"{link}: a point {gap.min(axis=1).max():.4f} m outside every sphere"


def test_subclasses_keep_their_overrides(default_robot: twohands.Robot, scene: twohands.Scene, home: np.ndarray) -> None:
    """Instances bind the core's single checks directly, except where a subclass overrides them."""

    class Counting(CollisionChecker):
        calls = 0

        def in_collision(self, q, mode=None) -> bool:
            Counting.calls += 1
            return super().in_collision(q, mode)

        def check_motion(self, start, end, max_step=0.02, mode=None) -> bool:
            Counting.calls += 1
            return super().check_motion(start, end, max_step, mode)

        def check_motions(self, starts, ends, max_step=0.02, mode=None, threads=0):
            Counting.calls += 1
            return super().check_motions(starts, ends, max_step, mode, threads)

    checker = Counting(default_robot, scene)
    assert not checker.in_collision(home) and not checker.check_motion(home, home)
    assert not checker.check_motions(home[None], home[None]).any()
    assert Counting.calls == 3
    plain = CollisionChecker(default_robot, scene)
    # No Python layer between a plain checker's single checks and the core.
    core = twohands._core.CollisionChecker
    assert type(plain).check_motion is core.check_motion and type(plain).in_collision is core.in_collision
    assert type(plain).check_motions is core.check_motions and type(plain).check_motions_counted is core.check_motions_counted
    # Lists are converted as the package converts them, and refused with the field's name.
    assert plain.check_motions([home.tolist()], [home.tolist()], 0.01).tolist() == [False]
    with pytest.raises(ValueError, match="starts: expected shape"):
        plain.check_motions([home.tolist()[:5]], [home.tolist()])


def test_threads_that_wait_for_a_busy_checker_do_not_deadlock() -> None:
    """A batch computes with the GIL released, holding the checker; another thread's call that
    waits for the checker must wait without the GIL, or the batch can never take the GIL back to
    return. Run in a child process, so that a deadlock fails the test instead of hanging it."""
    script = textwrap.dedent(
        """
        import threading, time
        import numpy as np, twohands
        from twohands.collision import CollisionChecker
        robot = twohands.Robot.default()
        scene = twohands.Scene.default()
        checker = CollisionChecker(robot, scene)
        q = np.hstack([robot.arms["left"].random_configurations(300_000, seed=1), robot.arms["right"].random_configurations(300_000, seed=2)])
        batch = threading.Thread(target=lambda: checker.check_batch(q, threads=1))
        batch.start()
        time.sleep(0.02)
        checker.set_obstacles(list(scene.obstacles))  # waits for the batch, as a writer
        checker.in_collision(q[0])
        batch.join()
        print("done")
        """
    )
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0 and result.stdout.strip() == "done", result.stderr


def test_arm_configurations_split_what_configuration_joins(checker: CollisionChecker, default_robot: twohands.Robot) -> None:
    left, right = (default_robot.arms[a].random_configurations(1, seed=s)[0] for a, s in (("left", 3), ("right", 4)))
    q = checker.configuration(left, right)
    split_left, split_right = checker.arm_configurations(q.tolist())
    np.testing.assert_array_equal(split_left, left)
    np.testing.assert_array_equal(split_right, right)
    with pytest.raises(ValueError, match=r"q: expected shape \(14,\)"):
        checker.arm_configurations(q[:7])
