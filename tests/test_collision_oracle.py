"""Collision checking against coal (through Pinocchio), on the default robot and on Baxter.

Both sides check the same pairs: every pair of collision bodies that twohands' allowed-collision
matrix (ACM) keeps, and every moving link against every obstacle. coal's verdict is the reference:

* no false negatives: whatever coal finds in collision, fast mode and exact mode flag;
* exact mode flags nothing coal finds free, unless the geometry is within 1e-4 m;
* fast mode's false-positive rate (coal-free configurations that fast flags) is measured, overall
  and near obstacles (coal distance robot-obstacle under 5 cm).

Half of the configurations are uniform within the joint limits, half put a TCP near an obstacle,
so that near-contact cases are plentiful. Figures are printed (``pytest -s``) and kept in
docs/benchmarks.md.
"""

from __future__ import annotations

import warnings
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
import pytest

import twohands
from twohands.collision import CollisionChecker
from twohands.scene import Obstacle

from conftest import example_robot_data_dir

SAMPLES = 10_000
NEAR_DISTANCE = 0.05  # m: coal-free configurations closer than this to an obstacle are "near"
EXACT_TOLERANCE = 1e-4  # m: exact mode may flag geometry this close that coal finds free
NEAR_FP_TARGET = 0.05  # the fast mode's false-positive rate near obstacles should stay below this


def obstacle(name: str, shape: dict, position, orientation=(0.0, 0.0, 0.0, 1.0)) -> Obstacle:
    return Obstacle.model_validate({"name": name, "shape": shape, "pose": {"position": list(position), "orientation": list(orientation)}})


def about_x(angle: float) -> tuple[float, float, float, float]:
    return (np.sin(angle / 2), 0.0, 0.0, np.cos(angle / 2))


def about_z(angle: float) -> tuple[float, float, float, float]:
    return (0.0, 0.0, np.sin(angle / 2), np.cos(angle / 2))


def default_robot_shelf_scene() -> list[Obstacle]:
    """A post, a shelf, a rotated box and a horizontal bar where the default robot's arms reach (shoulders at z = 1.1 m)."""
    return [
        obstacle("post", {"type": "cylinder", "radius": 0.05, "length": 0.9}, (0.55, 0.0, 0.95)),
        obstacle("shelf", {"type": "box", "size": [0.30, 0.60, 0.03]}, (0.60, -0.40, 0.85)),
        obstacle("crate", {"type": "box", "size": [0.25, 0.20, 0.30]}, (0.50, 0.45, 0.75), about_z(0.5)),
        # Axis along y (rotated about x): checks both sides agree on the cylinder's axis.
        obstacle("bar", {"type": "cylinder", "radius": 0.03, "length": 0.8}, (0.40, 0.0, 1.25), about_x(np.pi / 2)),
    ]


def baxter_scene() -> list[Obstacle]:
    """Baxter's arms mount at z = 0.12 m; these sit 0.6-0.9 m in front of its torso at arm height."""
    return [
        obstacle("table", {"type": "box", "size": [0.60, 1.40, 0.05]}, (0.85, 0.0, -0.20)),
        obstacle("post", {"type": "cylinder", "radius": 0.06, "length": 0.8}, (0.70, 0.30, 0.10)),
        obstacle("shelf", {"type": "box", "size": [0.30, 0.50, 0.03]}, (0.75, -0.35, 0.35), about_z(-0.3)),
        obstacle("bar", {"type": "cylinder", "radius": 0.04, "length": 0.7}, (0.65, 0.0, 0.55), about_x(np.pi / 2)),
    ]


def coal_shape(shape: dict) -> coal.CollisionGeometry:
    if shape["type"] == "box":
        return coal.Box(*shape["size"])  # full sizes, like the scene format
    if shape["type"] == "cylinder":
        return coal.Cylinder(shape["radius"], shape["length"])  # along z, centred, like URDF
    if shape["type"] == "sphere":
        return coal.Sphere(shape["radius"])
    if shape["type"] == "capsule":
        return coal.Capsule(shape["radius"], shape["length"])
    raise ValueError(f"no coal shape for {shape['type']}")


def fresh_guesses(data: pin.GeometryData) -> pin.GeometryData:
    """Starts every GJK query from the default guess.

    Pinocchio's GeometryData warm-starts GJK with the guess cached by the previous query of the
    pair (``enable_cached_gjk_guess``, on by default). With it, coal's verdict on a configuration
    depends on the configurations queried before: on the default robot it missed ~1% of
    cylinder-cylinder contacts (up to 2.6 cm deep, where coal's own distance is negative) when
    the same configurations were visited in another order. Without it, coal agrees with a fresh
    ``coal.collide`` on every pair.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        for request in list(data.collisionRequests) + list(data.distanceRequests):
            request.enable_cached_gjk_guess = False
            request.gjk_initial_guess = coal.GJKInitialGuess.DefaultGuess
    return data


class CoalOracle:
    """The robot and the obstacles in coal, with the pairs twohands checks.

    The URDF's collision geometry comes through ``pin.buildGeomFromUrdf`` (meshes via assimp);
    obstacles are coal primitives fixed to the universe. Pairs: robot-robot pairs the ACM keeps
    (none within one link, none between static links), and moving link-obstacle pairs.
    A second set, the pairs the ACM disabled as 'never', is checked apart to measure the ACM.
    """

    def __init__(self, robot: twohands.Robot, checker: CollisionChecker, obstacles: list[Obstacle]) -> None:
        self.robot = robot
        urdf = str(robot.urdf_path)
        self.model = pin.buildModelFromUrdf(urdf)
        self.data = self.model.createData()
        package_dirs = [str(example_robot_data_dir().parent.parent)]
        geometry = pin.buildGeomFromUrdf(self.model, urdf, pin.COLLISION, package_dirs=package_dirs)
        links = [self.model.frames[g.parentFrame].name for g in geometry.geometryObjects]
        obstacle_names = set()
        for item in obstacles:
            placement = pin.SE3(item.pose.matrix())
            geometry.addGeometryObject(pin.GeometryObject(item.name, 0, 0, placement, coal_shape(item.shape.model_dump())))
            links.append(item.name)
            obstacle_names.add(item.name)
        self.names = links
        report = {body["name"]: body for body in checker.sphere_report()}
        moving = {name for name, body in report.items() if body["moving"]}
        allowed = checker.allowed_pairs()
        missing = set(links) - set(report) - obstacle_names
        assert not missing, f"coal geometry on links twohands has no collision body for: {missing}"

        checked, never = [], []
        for i in range(len(links)):
            for j in range(i + 1, len(links)):
                a, b = links[i], links[j]
                if a == b:
                    continue
                if a in obstacle_names or b in obstacle_names:
                    # Obstacle-obstacle and obstacle-static link pairs cannot change: not checked.
                    link = b if a in obstacle_names else a
                    if link in moving:
                        checked.append((i, j))
                    continue
                if a not in moving and b not in moving:
                    continue
                reason = allowed.get(tuple(sorted((a, b))))
                if reason is None:
                    checked.append((i, j))
                elif reason == "never":
                    never.append((i, j))
        self.obstacle_pairs = [(i, j) for i, j in checked if links[i] in obstacle_names or links[j] in obstacle_names]
        self.checked_names = [(links[i], links[j]) for i, j in checked]
        self.never_names = [(links[i], links[j]) for i, j in never]
        self.geometry, self.geometry_data = self._with_pairs(geometry, checked)
        self.never, self.never_data = self._with_pairs(geometry, never)
        self.obstacles, self.obstacles_data = self._with_pairs(geometry, self.obstacle_pairs)

        # twohands' dual configuration (left arm, right arm) to Pinocchio's q; other joints stay
        # at twohands' fixed configuration (fingers, head).
        self.base = robot.fixed_configuration.copy()
        self.left = robot.arms["left"].model_q_indices
        self.right = robot.arms["right"].model_q_indices
        self.split = robot.arms["left"].dof
        self.joints = [self.model.joints[self.model.getJointId(name)] for name in robot.joint_names]
        assert all(joint.nq == 1 for joint in self.joints), "continuous joints would need (cos, sin)"
        self.q_index = np.array([joint.idx_q for joint in self.joints])

    @staticmethod
    def _with_pairs(geometry: pin.GeometryModel, pairs: list) -> tuple[pin.GeometryModel, pin.GeometryData]:
        model = geometry.copy()
        model.removeAllCollisionPairs()
        for i, j in pairs:
            model.addCollisionPair(pin.CollisionPair(i, j))
        return model, fresh_guesses(pin.GeometryData(model))

    def q(self, dual_q: np.ndarray) -> np.ndarray:
        full = self.base.copy()
        full[self.left] = dual_q[: self.split]
        full[self.right] = dual_q[self.split :]
        q = pin.neutral(self.model)
        q[self.q_index] = full
        return q

    def collides(self, dual_q: np.ndarray) -> bool:
        return pin.computeCollisions(self.model, self.data, self.geometry, self.geometry_data, self.q(dual_q), True)

    def colliding_pairs(self, dual_q: np.ndarray) -> list[tuple[str, str]]:
        pin.computeCollisions(self.model, self.data, self.geometry, self.geometry_data, self.q(dual_q), False)
        return [self.checked_names[k] for k, r in enumerate(self.geometry_data.collisionResults) if r.isCollision()]

    def colliding_never_pairs(self, dual_q: np.ndarray) -> list[tuple[str, str]]:
        pin.computeCollisions(self.model, self.data, self.never, self.never_data, self.q(dual_q), False)
        return [self.never_names[k] for k, r in enumerate(self.never_data.collisionResults) if r.isCollision()]

    def never_collides(self, dual_q: np.ndarray) -> bool:
        return pin.computeCollisions(self.model, self.data, self.never, self.never_data, self.q(dual_q), True)

    def obstacle_distance(self, dual_q: np.ndarray) -> float:
        """Smallest distance between a moving link and an obstacle."""
        if not self.obstacle_pairs:
            return np.inf
        pin.computeDistances(self.model, self.data, self.obstacles, self.obstacles_data, self.q(dual_q))
        return min(r.min_distance for r in self.obstacles_data.distanceResults)

    def distance(self, dual_q: np.ndarray) -> float:
        """Smallest distance over every checked pair."""
        model = self.geometry
        pin.computeDistances(self.model, self.data, model, self.geometry_data, self.q(dual_q))
        return min(r.min_distance for r in self.geometry_data.distanceResults)


def signed_distance(points: np.ndarray, item: Obstacle) -> np.ndarray:
    """Signed distance from world points (N, 3) to a box or cylinder obstacle."""
    pose = item.pose.matrix()
    local = (points - pose[:3, 3]) @ pose[:3, :3]
    shape = item.shape.model_dump()
    if shape["type"] == "box":
        excess = np.abs(local) - np.asarray(shape["size"]) / 2
        return np.linalg.norm(np.maximum(excess, 0), axis=1) + np.minimum(excess.max(axis=1), 0)
    radial = np.hypot(local[:, 0], local[:, 1]) - shape["radius"]
    axial = np.abs(local[:, 2]) - shape["length"] / 2
    return np.hypot(np.maximum(radial, 0), np.maximum(axial, 0)) + np.minimum(np.maximum(radial, axial), 0)


def sample_configurations(robot: twohands.Robot, obstacles: list[Obstacle], count: int, seed: int, near: float = 0.25) -> tuple[np.ndarray, np.ndarray]:
    """``count`` dual configurations: half uniform, 40% with a TCP within ``near`` of an obstacle,
    10% with the two TCPs within 5 cm of each other (handover-like: the grippers meet).

    Returns the configurations and the kind of each row (0 uniform, 1 near an obstacle, 2 grippers together).
    """
    rng = np.random.default_rng(seed)
    left, right = robot.arms["left"], robot.arms["right"]
    together = count // 10
    biased = (count * 2) // 5
    uniform = count - biased - together

    def pool(arm: twohands.Arm, salt: int) -> np.ndarray:
        candidates = arm.random_configurations(40 * biased, seed=seed * 10 + salt)
        tcp = arm.fk_batch(candidates)[:, :3, 3]
        distance = np.min([signed_distance(tcp, item) for item in obstacles], axis=0)
        close = candidates[distance < near]
        assert len(close) > 0, f"no {arm.name} arm configuration puts the TCP within {near} m of an obstacle"
        return close

    left_pool, right_pool = pool(left, 1), pool(right, 2)
    q = np.hstack([left.random_configurations(count, seed=seed * 10 + 3), right.random_configurations(count, seed=seed * 10 + 4)])
    # Near obstacles: each arm from its pool with probability 0.6, at least one of the two.
    which = rng.random((biased, 2)) < 0.6
    which[~which.any(axis=1), rng.integers(0, 2)] = True
    rows = np.arange(uniform, uniform + biased)
    for column, (arm_pool, columns) in enumerate(((left_pool, slice(0, left.dof)), (right_pool, slice(left.dof, None)))):
        chosen = rows[which[:, column]]
        q[chosen, columns] = arm_pool[rng.integers(0, len(arm_pool), len(chosen))]
    # Grippers together: pairs of arm samples whose TCPs are within 5 cm.
    q_left, q_right = left.random_configurations(3000, seed=seed * 10 + 5), right.random_configurations(3000, seed=seed * 10 + 6)
    p_left, p_right = left.fk_batch(q_left)[:, :3, 3], right.fk_batch(q_right)[:, :3, 3]
    pairs = np.vstack([np.argwhere(np.linalg.norm(p_left[k : k + 250, None] - p_right[None], axis=2) < 0.05) + [k, 0] for k in range(0, len(p_left), 250)])
    assert len(pairs) > 0, "no pair of arm samples brings the TCPs within 5 cm"
    pick = pairs[rng.integers(0, len(pairs), together)]
    q[uniform + biased :] = np.hstack([q_left[pick[:, 0]], q_right[pick[:, 1]]])
    kinds = np.zeros(count, dtype=int)
    kinds[uniform : uniform + biased] = 1
    kinds[uniform + biased :] = 2
    return q, kinds


# Baxter's URDF has collision cylinders that overlap across a joint in most configurations
# (coal: upper_shoulder-upper_elbow in ~70% of uniform samples), too few for the sampled ACM's
# 'always' (95%) and too many to leave any configuration free. MoveIt users disable such pairs in
# the SRDF; the "baxter_srdf" case does so, on both sides, so that coal-free samples exist.
BAXTER_SRDF_PAIRS = [
    (f"{side}_{a}", f"{side}_{b}")
    for side in ("left", "right")
    for a, b in (("upper_shoulder", "upper_elbow"), ("upper_elbow_visual", "upper_forearm"), ("upper_forearm_visual", "wrist"))
]


def srdf_text(pairs: list[tuple[str, str]]) -> str:
    lines = "".join(f'  <disable_collisions link1="{a}" link2="{b}" reason="Default"/>\n' for a, b in pairs)
    return f'<?xml version="1.0"?>\n<robot name="baxter">\n{lines}</robot>\n'


@dataclass
class OracleResult:
    case: str
    samples: int
    coal_collisions: int
    fn_fast: int
    fn_exact: int
    fn_examples: list
    coal_free: int
    fast_fp: int
    near_free: int
    near_fp: int
    near_fp_obstacle: int  # near, coal-free, and fast flags a link-obstacle pair
    exact_disagreements: int
    exact_extra: list
    never_only: int
    fp_pairs: list  # most frequent pairs fast flags in coal-free configurations
    never_pairs: list  # most frequent 'never' pairs coal finds colliding where the checked pairs are free
    obstacle_hits: dict  # per obstacle: configurations where coal finds it in collision

    @property
    def fast_fp_rate(self) -> float:
        return self.fast_fp / max(self.coal_free, 1)

    @property
    def near_fp_rate(self) -> float:
        return self.near_fp / max(self.near_free, 1)

    @property
    def near_fp_obstacle_rate(self) -> float:
        return self.near_fp_obstacle / max(self.near_free, 1)

    def summary(self) -> str:
        return (
            f"[{self.case}] {self.samples} configurations, coal collisions {self.coal_collisions}; "
            f"false negatives: fast {self.fn_fast}, exact {self.fn_exact}; "
            f"fast FP rate {self.fast_fp_rate:.1%} ({self.fast_fp}/{self.coal_free} coal-free); "
            f"near obstacles (< {NEAR_DISTANCE * 100:.0f} cm): {self.near_fp_rate:.1%} ({self.near_fp}/{self.near_free}), "
            f"with a link-obstacle pair flagged {self.near_fp_obstacle_rate:.1%} ({self.near_fp_obstacle}); "
            f"exact disagreements {self.exact_disagreements} (coal distance >= {EXACT_TOLERANCE:g} m: {len(self.exact_extra)}); "
            f"coal collisions only in ACM 'never' pairs: {self.never_only} {self.never_pairs}; "
            f"top pairs collisions(q, 'fast') reports in fast FPs: {self.fp_pairs}"
        )


def run_oracle(robot: twohands.Robot, obstacles: list[Obstacle], case: str, seed: int, srdf=None, samples: int = SAMPLES) -> tuple[OracleResult, CoalOracle, CollisionChecker, np.ndarray]:
    checker = CollisionChecker(robot, srdf=srdf)
    checker.set_obstacles(obstacles)
    oracle = CoalOracle(robot, checker, obstacles)
    q, _ = sample_configurations(robot, obstacles, samples, seed)
    fast = checker.check_batch(q, "fast")
    exact = checker.check_batch(q, "exact")
    coal_hit = np.array([oracle.collides(x) for x in q])
    never_hit = np.array([oracle.never_collides(x) for x in q])
    free = np.flatnonzero(~coal_hit)
    distance = np.array([oracle.obstacle_distance(q[i]) for i in free])
    near = free[distance < NEAR_DISTANCE]
    obstacle_names = {item.name for item in obstacles}
    fp_pairs: Counter = Counter()
    near_obstacle = 0
    near_set = set(near.tolist())
    for i in free[fast[free]]:
        pairs = [tuple(sorted(p)) for p in checker.collisions(q[i], "fast")]
        fp_pairs.update(pairs)
        if i in near_set and any(a in obstacle_names or b in obstacle_names for a, b in pairs):
            near_obstacle += 1

    obstacle_hits = {item.name: 0 for item in obstacles}
    for i in np.flatnonzero(coal_hit):
        if oracle.obstacle_distance(q[i]) <= 0.0:
            for name in {n for pair in oracle.colliding_pairs(q[i]) for n in pair} & obstacle_names:
                obstacle_hits[name] += 1

    never_pairs: Counter = Counter()
    for i in np.flatnonzero(never_hit & ~coal_hit):
        never_pairs.update(oracle.colliding_never_pairs(q[i]))

    missed = np.flatnonzero(coal_hit & ~(fast & exact))
    examples = [(int(i), oracle.colliding_pairs(q[i]), checker.collisions(q[i], "exact"), checker.collisions(q[i], "fast")) for i in missed[:5]]
    disagreements = np.flatnonzero(~coal_hit & exact)
    exact_extra = [(int(i), d, checker.collisions(q[i], "exact")) for i in disagreements if (d := oracle.distance(q[i])) >= EXACT_TOLERANCE]
    result = OracleResult(
        case=case,
        samples=len(q),
        coal_collisions=int(coal_hit.sum()),
        fn_fast=int((coal_hit & ~fast).sum()),
        fn_exact=int((coal_hit & ~exact).sum()),
        fn_examples=examples,
        coal_free=len(free),
        fast_fp=int(fast[free].sum()),
        near_free=len(near),
        near_fp=int(fast[near].sum()),
        near_fp_obstacle=near_obstacle,
        exact_disagreements=len(disagreements),
        exact_extra=exact_extra,
        never_only=int((never_hit & ~coal_hit).sum()),
        fp_pairs=fp_pairs.most_common(4),
        never_pairs=never_pairs.most_common(4),
        obstacle_hits=obstacle_hits,
    )
    print("\n" + result.summary())
    return result, oracle, checker, q


SCENES = {"default": lambda: list(twohands.Scene.default().obstacles), "shelf": default_robot_shelf_scene, "baxter": baxter_scene}

# case: (robot fixture, scene, SRDF pairs, bound on the fast FP rate near obstacles, or None).
# The target is NEAR_FP_TARGET (5%) in every case. Fast mode takes a sphere sunk into an obstacle
# deeper than its link's cover error as a contact (the cover is within that error of the link) and
# confirms shallower hits on the true geometry, so what false positives remain come from pairs of
# links (measured at the seeds below: 0.0% near obstacles in all three cases; 0.0%, 0.3% and 0.5%
# of all coal-free samples). Before that confirmation the shelf scene was at 5.5% and Baxter at 15.4%.
CASES = {
    "default_robot/default": ("default_robot", "default", None, NEAR_FP_TARGET),
    "default_robot/shelf": ("default_robot", "shelf", None, NEAR_FP_TARGET),
    # With the sampled ACM alone, coal finds 99.4% of the samples in collision: too few free ones
    # for a false-positive rate, so this case is checked for false negatives and exact mode only.
    "baxter/baxter": ("baxter", "baxter", None, None),
    "baxter_srdf/baxter": ("baxter", "baxter", BAXTER_SRDF_PAIRS, NEAR_FP_TARGET),
}


@pytest.fixture(scope="module")
def results() -> dict:
    return {}


def result_for(request: pytest.FixtureRequest, results: dict, case: str) -> OracleResult:
    if case not in results:
        robot_fixture, scene, pairs, _ = CASES[case]
        robot = request.getfixturevalue(robot_fixture)
        srdf = None
        if pairs is not None:
            srdf = request.getfixturevalue("tmp_path_factory").mktemp("srdf") / "disabled.srdf"
            srdf.write_text(srdf_text(pairs))
        results[case] = run_oracle(robot, SCENES[scene](), case, seed=11 + list(CASES).index(case), srdf=srdf)[0]
    return results[case]


@pytest.mark.parametrize("case", list(CASES))
def test_no_false_negatives(request: pytest.FixtureRequest, results: dict, case: str) -> None:
    result = result_for(request, results, case)
    # The sample must hold many contacts, or the comparison proves little.
    assert result.coal_collisions > 500, result.summary()
    message = "configurations coal finds in collision that twohands misses (index, coal pairs, twohands exact, twohands fast):\n"
    assert result.fn_fast == 0 and result.fn_exact == 0, f"fast misses {result.fn_fast}, exact misses {result.fn_exact}; " + message + "\n".join(map(str, result.fn_examples))


@pytest.mark.parametrize("case", list(CASES))
def test_exact_mode_flags_only_contacts(request: pytest.FixtureRequest, results: dict, case: str) -> None:
    result = result_for(request, results, case)
    assert not result.exact_extra, (
        f"exact mode flags {len(result.exact_extra)} configurations coal finds free by >= {EXACT_TOLERANCE} m "
        f"(index, coal distance, twohands exact pairs): {result.exact_extra[:5]}"
    )


@pytest.mark.parametrize("case", [case for case, spec in CASES.items() if spec[3] is not None])
def test_fast_mode_false_positive_rate(request: pytest.FixtureRequest, results: dict, case: str) -> None:
    result = result_for(request, results, case)
    assert result.coal_free > 500 and result.near_free > 100, f"too few coal-free samples near obstacles: {result.summary()}"
    assert result.near_fp_rate < CASES[case][3], result.summary()
    assert result.fast_fp_rate < NEAR_FP_TARGET, result.summary()


@pytest.mark.parametrize("case", list(CASES))
def test_every_obstacle_is_exercised(request: pytest.FixtureRequest, results: dict, case: str) -> None:
    """Each box and cylinder (rotated ones included) is hit often, so both sides' shape conventions are compared."""
    result = result_for(request, results, case)
    assert min(result.obstacle_hits.values()) > 20, f"coal collisions per obstacle: {result.obstacle_hits}"
