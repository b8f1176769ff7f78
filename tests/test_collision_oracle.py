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

import coal
import numpy as np
import pinocchio as pin
import pytest

import twohands
from twohands.collision import CollisionChecker
from twohands.scene import Obstacle

from conftest import PinocchioConfiguration, example_robot_data_dir, robot_from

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


def pr2_scene() -> list[Obstacle]:
    """PR2's shoulders sit 1.0-1.2 m up (torso lift at 0.2 m); a table, a post, a shelf and a bar in its reach."""
    return [
        obstacle("table", {"type": "box", "size": [0.60, 1.20, 0.05]}, (0.80, 0.0, 0.70)),
        obstacle("post", {"type": "cylinder", "radius": 0.05, "length": 0.8}, (0.60, 0.35, 1.00)),
        obstacle("shelf", {"type": "box", "size": [0.30, 0.50, 0.03]}, (0.65, -0.35, 1.05), about_z(-0.3)),
        obstacle("bar", {"type": "cylinder", "radius": 0.04, "length": 0.7}, (0.55, 0.0, 1.35), about_x(np.pi / 2)),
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


# twohands' ACM disables a pair as "always" colliding at 95% of 20,000 samples; coal must find it
# colliding in this share of ALWAYS_SAMPLES uniform samples. The gap is wider than the sampling
# noise (about 1.3%) because Baxter's lower_forearm-upper_forearm_visual pairs collide in 90% of
# 2,000 samples in coal, against >= 95% in twohands' (docs/benchmarks.md).
ALWAYS_FRACTION = 0.85
ALWAYS_SAMPLES = 500


def pinocchio_adjacent(model: pin.Model, links: set[str]) -> set[tuple[str, str]]:
    """Pairs of links (among ``links``, those with collision geometry) joined directly or through
    links without geometry, from Pinocchio's tree of frames (link, joint, link, ...)."""
    pairs = set()
    for frame in model.frames:
        if frame.type != pin.FrameType.BODY or frame.name not in links:
            continue
        parent = frame.parentFrame
        while parent != 0:
            above = model.frames[parent]
            if above.type == pin.FrameType.BODY and above.name in links:
                pairs.add(tuple(sorted((frame.name, above.name))))
                break
            parent = above.parentFrame
    return pairs


class CoalOracle:
    """The robot and the obstacles in coal, with pairs derived apart from twohands' own filter.

    The URDF's collision geometry comes through ``pin.buildGeomFromUrdf`` (meshes via assimp);
    obstacles are coal primitives fixed to the universe. A link moves when an arm joint supports
    it in Pinocchio's model. coal's verdicts check every pair of links that can move relative to
    each other (and every moving link against every obstacle) except the pairs disabled for a
    reason established here: adjacent in Pinocchio's tree, given in the SRDF (``srdf_pairs``), or
    always colliding, which twohands may say of a pair only where coal finds it colliding in
    ``ALWAYS_FRACTION`` of uniform samples (``always_rates``). So the pairs twohands' sampled ACM
    disabled as "never" are checked too, and a contact there counts as a miss. The pairs twohands
    does check (its ACM's, with moving link-obstacle pairs) give ``distance``.
    """

    def __init__(self, robot: twohands.Robot, checker: CollisionChecker, obstacles: list[Obstacle], srdf_pairs=(), held: dict | None = None) -> None:
        """``held`` maps an arm to the object its gripper holds, (shape dict, pose in the TCP
        frame), as ``checker.attach`` took it: coal checks it against everything but that gripper's links."""
        self.robot = robot
        urdf = str(robot.urdf_path)
        self.model = pin.buildModelFromUrdf(urdf)
        self.data = self.model.createData()
        self.q = PinocchioConfiguration(robot, self.model)
        package_dirs = [str(example_robot_data_dir().parent.parent)]
        geometry = pin.buildGeomFromUrdf(self.model, urdf, pin.COLLISION, package_dirs=package_dirs)
        links = [self.model.frames[g.parentFrame].name for g in geometry.geometryObjects]
        arm_joints = {self.model.getJointId(name) for arm in robot.arms.values() for name in arm.joint_names}
        self.moving = {self.model.frames[g.parentFrame].name for g in geometry.geometryObjects if arm_joints & set(self.model.supports[g.parentJoint])}
        self.adjacent = pinocchio_adjacent(self.model, set(links))
        obstacle_names = set()
        for item in obstacles:
            placement = pin.SE3(item.pose.matrix())
            geometry.addGeometryObject(pin.GeometryObject(item.name, 0, 0, placement, coal_shape(item.shape.model_dump())))
            links.append(item.name)
            obstacle_names.add(item.name)
        # A held object rides on the TCP's frame (twohands' TCP may add an offset to its link).
        exempt = set()
        pin.framesForwardKinematics(self.model, self.data, self.q(np.concatenate([arm.home for arm in robot.arms.values()])))
        for arm_name, (shape, object_in_tcp) in (held or {}).items():
            arm = robot.arms[arm_name]
            frame_id = self.model.getFrameId(arm.tcp_link)
            frame = self.model.frames[frame_id]
            offset = self.data.oMf[frame_id].inverse() * pin.SE3(arm.fk(arm.home))
            name = f"object held by {arm_name}"
            placement = frame.placement * offset * pin.SE3(np.asarray(object_in_tcp, dtype=float))
            geometry.addGeometryObject(pin.GeometryObject(name, frame.parentJoint, frame_id, placement, coal_shape(shape)))
            links.append(name)
            self.moving.add(name)
            exempt |= {tuple(sorted((name, link))) for link in arm.gripper_links}
        held_names = {name for name in links if name.startswith("object held by ")}
        self.names = links
        report = {body.name: body for body in checker.sphere_report()}
        missing = set(links) - set(report) - obstacle_names - held_names
        assert not missing, f"coal geometry on links twohands has no collision body for: {missing}"
        self.twohands_moving = {name for name, body in report.items() if body.moving}
        self.allowed = {pair: reason for pair, reason in checker.allowed_pairs().items()}
        user = {tuple(sorted(pair)) for pair in srdf_pairs}

        # Pairs that can move relative to each other: a moving link with any other link, a moving
        # link with an obstacle (obstacle-obstacle and obstacle-static pairs cannot change).
        candidates = [
            (i, j)
            for i in range(len(links))
            for j in range(i + 1, len(links))
            if links[i] != links[j] and (links[i] in self.moving or links[j] in self.moving) and tuple(sorted((links[i], links[j]))) not in exempt
        ]
        self.candidates = candidates
        self.geometry_all, self.data_all = self._with_pairs(geometry, candidates)
        self.always_rates = self._collision_rates([(i, j) for i, j in candidates if not {links[i], links[j]} & (obstacle_names | held_names)])
        always = {pair for pair, rate in self.always_rates.items() if rate >= ALWAYS_FRACTION}
        disabled = self.adjacent | user | {pair for pair in always if self.allowed.get(pair) == "always"}
        checked = [(i, j) for i, j in candidates if tuple(sorted((links[i], links[j]))) not in disabled]
        kept = [(i, j) for i, j in candidates if {links[i], links[j]} & (obstacle_names | held_names) or tuple(sorted((links[i], links[j]))) not in self.allowed]
        never = [(i, j) for i, j in candidates if self.allowed.get(tuple(sorted((links[i], links[j])))) == "never"]
        self.obstacle_pairs = [(i, j) for i, j in checked if links[i] in obstacle_names or links[j] in obstacle_names]
        self.checked_names = [(links[i], links[j]) for i, j in checked]
        self.never_names = [(links[i], links[j]) for i, j in never]
        self.geometry, self.geometry_data = self._with_pairs(geometry, checked)
        self.kept, self.kept_data = self._with_pairs(geometry, kept)
        self.never, self.never_data = self._with_pairs(geometry, never)
        self.obstacles, self.obstacles_data = self._with_pairs(geometry, self.obstacle_pairs)


    def _collision_rates(self, pairs: list[tuple[int, int]]) -> dict[tuple[str, str], float]:
        """Per link pair, the share of ``ALWAYS_SAMPLES`` uniform configurations where coal finds it in collision."""
        if not pairs:
            return {}
        model, data = self._with_pairs(self.geometry_all, pairs)
        names = [tuple(sorted((self.names[i], self.names[j]))) for i, j in pairs]
        hits: Counter = Counter()
        left, right = self.robot.arms["left"], self.robot.arms["right"]
        for dual_q in np.hstack([left.random_configurations(ALWAYS_SAMPLES, seed=101), right.random_configurations(ALWAYS_SAMPLES, seed=102)]):
            pin.computeCollisions(self.model, self.data, model, data, self.q(dual_q), False)
            hits.update({names[k] for k, r in enumerate(data.collisionResults) if r.isCollision()})
        return {pair: hits[pair] / ALWAYS_SAMPLES for pair in set(names)}

    @staticmethod
    def _with_pairs(geometry: pin.GeometryModel, pairs: list) -> tuple[pin.GeometryModel, pin.GeometryData]:
        model = geometry.copy()
        model.removeAllCollisionPairs()
        for i, j in pairs:
            model.addCollisionPair(pin.CollisionPair(i, j))
        return model, fresh_guesses(pin.GeometryData(model))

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
        """Smallest distance over the pairs twohands checks (its ACM's, and moving links with obstacles)."""
        pin.computeDistances(self.model, self.data, self.kept, self.kept_data, self.q(dual_q))
        return min(r.min_distance for r in self.kept_data.distanceResults)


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
    never_contacts: int  # configurations where coal finds a pair twohands disabled as 'never' in contact
    fp_pairs: list  # most frequent pairs fast flags in coal-free configurations
    never_pairs: list  # most frequent 'never' pairs coal finds in contact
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
            f"coal contacts in ACM 'never' pairs: {self.never_contacts} {self.never_pairs}; "
            f"top pairs collisions(q, 'fast') reports in fast FPs: {self.fp_pairs}"
        )


def run_oracle(
    robot: twohands.Robot, obstacles: list[Obstacle], case: str, seed: int, srdf=None, srdf_pairs=(), samples: int = SAMPLES, **model_settings
) -> tuple[OracleResult, CoalOracle, CollisionChecker, np.ndarray]:
    checker = CollisionChecker(robot, srdf=srdf, **model_settings)
    checker.set_obstacles(obstacles)
    oracle = CoalOracle(robot, checker, obstacles, srdf_pairs)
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
    for i in np.flatnonzero(never_hit):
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
        never_contacts=int(never_hit.sum()),
        fp_pairs=fp_pairs.most_common(4),
        never_pairs=never_pairs.most_common(4),
        obstacle_hits=obstacle_hits,
    )
    print("\n" + result.summary())
    return result, oracle, checker, q


SCENES = {"default": lambda: list(twohands.Scene.default().obstacles), "shelf": default_robot_shelf_scene, "baxter": baxter_scene, "pr2": pr2_scene}
#: In place of a list of SRDF pairs: the SRDF of the robot's own config (the shipped Baxter's and PR2's).
CONFIG_SRDF = "config"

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
    # The registry's robots with their configs' SRDFs (MoveIt's disabled pairs), mimic-joint grippers
    # and meshes (PR2's links are meshes throughout); dual_lwa4d is the default robot above.
    "shipped:baxter/baxter": ("shipped:baxter", "baxter", CONFIG_SRDF, None),
    "shipped:pr2/pr2": ("shipped:pr2", "pr2", CONFIG_SRDF, None),
}
#: Cases on fewer samples or a coarser sphere model than the defaults (samples, model settings), for
#: the suite's time: the shipped Baxter shares its geometry with the cases above; PR2's mesh links
#: take the sphere cover ~40 s at 2 cm and minutes at the default 6 mm (measured on 2 busy cores).
CASE_RUNS = {"shipped:baxter/baxter": (4_000, {}), "shipped:pr2/pr2": (1_500, {"max_error": 0.02, "gripper_max_error": 0.02})}


def config_srdf_pairs(robot: twohands.Robot) -> list[tuple[str, str]]:
    """The disabled pairs of the robot config's SRDF, among the robot's links."""
    links = set(robot.link_names)
    return [pair for pair in twohands._core.srdf_disabled_pairs(robot.srdf_path.read_text()) if set(pair) <= links]


@pytest.fixture(scope="module")
def results() -> dict:
    return {}


def outcome_for(request: pytest.FixtureRequest, results: dict, case: str) -> tuple[OracleResult, CoalOracle]:
    if case not in results:
        robot_fixture, scene, pairs, _ = CASES[case]
        robot = robot_from(request, robot_fixture)
        srdf = None
        if pairs == CONFIG_SRDF:
            pairs = config_srdf_pairs(robot)
        elif pairs is not None:
            srdf = request.getfixturevalue("tmp_path_factory").mktemp("srdf") / "disabled.srdf"
            srdf.write_text(srdf_text(pairs))
        samples, settings = CASE_RUNS.get(case, (SAMPLES, {}))
        results[case] = run_oracle(robot, SCENES[scene](), case, seed=11 + list(CASES).index(case), srdf=srdf, srdf_pairs=pairs or (), samples=samples, **settings)[:2]
    return results[case]


def result_for(request: pytest.FixtureRequest, results: dict, case: str) -> OracleResult:
    return outcome_for(request, results, case)[0]


@pytest.mark.parametrize("case", list(CASES))
def test_disabled_pairs_have_reasons_coal_confirms(request: pytest.FixtureRequest, results: dict, case: str) -> None:
    """The pairs twohands never checks, against what Pinocchio and coal say of them: adjacent
    links are adjacent in Pinocchio's tree, pairs of static links are static there, "always"
    colliding pairs collide in at least ALWAYS_FRACTION of coal's uniform samples, and the SRDF's
    pairs are the SRDF's. (Pairs disabled as "never": the next test.)"""
    oracle = outcome_for(request, results, case)[1]
    reasons: dict = {}
    for pair, reason in oracle.allowed.items():
        reasons.setdefault(reason, set()).add(tuple(sorted(pair)))
    assert oracle.twohands_moving == oracle.moving
    assert reasons.get("adjacent", set()) == oracle.adjacent
    links = {name for name in oracle.names if name in oracle.twohands_moving or name in {b for pair in oracle.allowed for b in pair}}
    static = {tuple(sorted((a, b))) for a in links for b in links if a < b and a not in oracle.moving and b not in oracle.moving} - oracle.adjacent
    assert reasons.get("static", set()) == static
    weak = {pair: oracle.always_rates.get(pair, 0.0) for pair in reasons.get("always", set()) if oracle.always_rates.get(pair, 0.0) < ALWAYS_FRACTION}
    assert not weak, f"pairs twohands disables as always colliding that coal finds colliding less often: {weak}"
    pairs = config_srdf_pairs(oracle.robot) if CASES[case][2] == CONFIG_SRDF else CASES[case][2] or ()
    srdf = {tuple(sorted(pair)) for pair in pairs}
    assert reasons.get("user", set()) <= srdf <= set(oracle.allowed)
    assert reasons.get("never"), "no pair disabled as 'never': the test below would prove nothing"


# The oracle's samples put grippers near obstacles, near the head and near each other, where
# uniform samples rarely go: a pair the sampled ACM disables as "never" must hold there too.
@pytest.mark.parametrize("case", list(CASES))
def test_no_coal_contact_in_a_pair_disabled_as_never(request: pytest.FixtureRequest, results: dict, case: str) -> None:
    result = result_for(request, results, case)
    assert result.never_contacts == 0, f"coal finds pairs disabled as 'never' in contact: {result.summary()}"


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


MOTION_STEP = 0.02  # rad: check_motions' default max_step
HELD_BOTTLE = ({"type": "cylinder", "radius": 0.035, "length": 0.22}, np.array([[1.0, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.09], [0, 0, 0, 1]]))


def segment_states(start: np.ndarray, end: np.ndarray, max_step: float) -> np.ndarray:
    """The states a motion check visits: start + (end - start)·k/n, k = 0..n, n steps of at most
    ``max_step`` in the joint that moves most (docs/collision.md)."""
    steps = max(1, int(np.ceil(np.abs(end - start).max() / max_step)))
    return start + (end - start) * (np.arange(steps + 1) / steps)[:, None]


@pytest.mark.parametrize("holding", [False, True], ids=["empty", "holding"])
def test_motion_checks_agree_with_coal_at_their_states(default_robot: twohands.Robot, holding: bool) -> None:
    """``check_motions`` against coal at the very states it visits: a segment coal finds in
    collision at any of them is flagged in both modes, and exact mode flags only segments with a
    state that coal finds in contact or within EXACT_TOLERANCE. With a bottle held in the left hand
    and one in the right, in the shelf scene, the segments starting near obstacles."""
    obstacles = default_robot_shelf_scene()
    checker = CollisionChecker(default_robot)
    checker.set_obstacles(obstacles)
    held = {"left": HELD_BOTTLE, "right": HELD_BOTTLE} if holding else {}
    for arm, (shape, pose) in held.items():
        checker.attach(arm, shape, pose, name=f"bottle_{arm}")
    oracle = CoalOracle(default_robot, checker, obstacles, held=held)
    # Segments from free states (most samples collide), 400 of them.
    starts, _ = sample_configurations(default_robot, obstacles, 4000, seed=31)
    starts = starts[~checker.check_batch(starts, "fast")][:400]
    assert len(starts) == 400
    rng = np.random.default_rng(32)
    ends = np.clip(starts + rng.uniform(-0.3, 0.3, starts.shape), checker.configuration(*(a.lower for a in default_robot.arms.values())), checker.configuration(*(a.upper for a in default_robot.arms.values())))
    coal_hit, near = [], []
    for start, end in zip(starts, ends):
        states = segment_states(start, end, MOTION_STEP)
        coal_hit.append(any(oracle.collides(state) for state in states))
        near.append(coal_hit[-1] or min(oracle.distance(state) for state in states) < EXACT_TOLERANCE)
    coal_hit, near = np.array(coal_hit), np.array(near)
    assert 100 < coal_hit.sum() < len(starts) - 100, coal_hit.sum()
    for mode in ("fast", "exact"):
        flags = checker.check_motions(starts, ends, MOTION_STEP, mode)
        missed = np.flatnonzero(coal_hit & ~flags)
        assert not missed.size, f"{mode}: segments coal finds in collision at a checked state that twohands calls free: {missed[:10]}"
        if mode == "exact":
            extra = np.flatnonzero(flags & ~near)
            assert not extra.size, f"exact mode flags segments coal finds free by >= {EXACT_TOLERANCE} m at every state: {extra[:10]}"
