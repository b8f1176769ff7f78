"""Collision checking: both arms against each other, the torso, the world and held objects.

The Rust core tests conservative sphere models of the moving links against exact primitives
(``mode="fast"``), and can confirm each hit on the true geometry (``mode="exact"``).
Sphere models and the allowed-collision matrix are cached per robot hash. See docs/collision.md.
"""

from __future__ import annotations

import hashlib
import os
import warnings
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING, Iterable, Literal, Optional

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _arrays, _core
from .cache import cache_dir
from .robot import Arm, Robot

if TYPE_CHECKING:
    from .scene import Obstacle, Scene

Mode = Literal["fast", "exact"]
ARM_INDEX = {"left": 0, "right": 1}
CACHE_VERSION = _core.COLLISION_CACHE_VERSION  # the core bumps it when the cached model changes


@lru_cache(maxsize=64)
def load_mesh(path: str) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Vertices and triangles of a mesh file (STL, OBJ, PLY, DAE, ...), in the file's units."""
    import trimesh

    try:
        mesh = trimesh.load(path, force="mesh")
    except Exception as error:  # trimesh raises many kinds for unreadable files
        raise _core.TwohandsError(f"mesh {path}: cannot be read ({type(error).__name__}: {error})") from None
    if len(mesh.faces) == 0:
        raise _core.TwohandsError(f"mesh {path}: has no triangles")
    return np.ascontiguousarray(mesh.vertices, dtype=np.float64), np.ascontiguousarray(mesh.faces, dtype=np.int64)


def _srdf_pairs(path: Path, robot: Robot) -> list[tuple[str, str]]:
    """The SRDF's disabled pairs. Pairs naming links the robot lacks are kept out, with a warning
    (an SRDF is often written for a variant of the robot), as MoveIt does."""
    try:
        pairs = _core.srdf_disabled_pairs(path.read_text())
    except _core.TwohandsError as error:
        raise _core.TwohandsError(f"{path}: {error}") from None
    links = set(robot.link_names)
    unknown = sorted({name for pair in pairs for name in pair if name not in links})
    if unknown:
        warnings.warn(f"{path}: disable_collisions names links that robot '{robot.name}' lacks, ignored: {', '.join(unknown)}", stacklevel=3)
    return [pair for pair in pairs if pair[0] in links and pair[1] in links]


def _shape_arguments(shape: dict, base_dir: Optional[str]) -> tuple[str, list[float], Optional[tuple]]:
    kind = shape["type"]
    if kind == "box":
        return kind, [float(v) for v in shape["size"]], None
    if kind in ("cylinder", "capsule"):
        return kind, [float(shape["radius"]), float(shape["length"])], None
    if kind == "sphere":
        return kind, [float(shape["radius"])], None
    if kind == "mesh":
        path = Path(shape["path"])
        if not path.is_absolute() and base_dir is not None:
            path = Path(base_dir) / path
        # The core scales it, and reverses the triangles' winding where the scale mirrors it.
        return kind, [float(v) for v in shape.get("scale", (1.0, 1.0, 1.0))], load_mesh(str(path))
    raise ValueError(f"shape.type: unknown shape type {kind!r}")


class CollisionChecker:
    """Checks dual-arm configurations ``q`` = (left arm joints, then right arm joints)."""

    def __init__(
        self,
        robot: Robot,
        scene: Optional["Scene"] = None,
        mode: Mode = "fast",
        max_error: float = 0.006,
        gripper_max_error: float = 0.005,
        acm_samples: int = 20_000,
        acm_seed: int = 0,
        srdf: Optional[str | os.PathLike[str]] = None,
        use_cache: bool = True,
    ) -> None:
        if mode not in ("fast", "exact"):
            raise ValueError(f"mode: expected 'fast' or 'exact', got {mode!r}")
        for name, value in (("max_error", max_error), ("gripper_max_error", gripper_max_error)):
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"{name}: must be a positive distance in metres, got {value}")
        if acm_samples < 1:
            raise ValueError(f"acm_samples: must be at least 1, got {acm_samples}")
        self.robot = robot
        meshes = {}
        for link in robot.link_names:
            for geometry in robot.link_geometry(link, "collision"):
                if geometry["type"] == "mesh":
                    meshes[geometry["path"]] = load_mesh(str(geometry["path"]))
        disabled = [] if srdf is None else _srdf_pairs(Path(srdf), robot)
        # The robot hash covers the URDF, the config and the mesh files; the SRDF joins the key by content.
        srdf_key = "" if srdf is None else "-srdf" + hashlib.sha256(Path(srdf).read_bytes()).hexdigest()[:16]
        cache_path = cache_dir() / "collision" / f"collision-v{CACHE_VERSION}-{robot.hash[:16]}-e{max_error:g}-g{gripper_max_error:g}-n{acm_samples}-s{acm_seed}{srdf_key}.json"
        cached = cache_path.read_text() if use_cache and cache_path.exists() else None
        self._core = _core.CollisionChecker(robot._core, max_error, gripper_max_error, acm_samples, acm_seed, meshes, cached, disabled)
        if use_cache and self._core.cache_json != cached:
            cache_path.parent.mkdir(parents=True, exist_ok=True)
            temporary = cache_path.with_name(cache_path.name + f".tmp{os.getpid()}")
            temporary.write_text(self._core.cache_json)
            os.replace(temporary, cache_path)
        self.mode = mode
        # Single checks (a configuration, a segment, a few segments) are the calls whose Python
        # frame would cost a tenth of their time or more: an instance binds the core's methods
        # directly (they take the same arguments), unless a subclass overrides them.
        if type(self).in_collision is CollisionChecker.in_collision:
            self.in_collision = self._core.in_collision  # type: ignore[method-assign]
        if type(self).check_motion is CollisionChecker.check_motion:
            self.check_motion = self._core.check_motion  # type: ignore[method-assign]
        if type(self).check_motions is CollisionChecker.check_motions:
            self.check_motions = self._core.check_motions  # type: ignore[method-assign]
        if type(self).check_motions_counted is CollisionChecker.check_motions_counted:
            self.check_motions_counted = self._core.check_motions_counted  # type: ignore[method-assign]
        self.dof: int = self._core.dof
        self._split = robot.arms["left"].dof
        self._obstacle_specs: list = []
        if scene is not None:
            self.set_obstacles(scene.obstacles, base_dir=scene.base_dir)

    # ---- the world ------------------------------------------------------------------------
    def set_obstacles(self, obstacles: Iterable["Obstacle"], base_dir: Optional[str] = None) -> None:
        """Replaces the obstacles (scene ``Obstacle`` models)."""
        specs = []
        for obstacle in obstacles:
            kind, params, mesh = _shape_arguments(obstacle.shape.model_dump(), base_dir)
            specs.append((obstacle.name, kind, params, obstacle.pose.matrix().ravel().tolist(), mesh))
        self._core.set_obstacles(specs)

    @property
    def obstacle_names(self) -> list[str]:
        return self._core.obstacle_names()

    def attach(self, arm: str, shape: dict, object_in_tcp: ArrayLike, name: str = "object", max_error: float = 0.005, base_dir: Optional[str] = None) -> None:
        """Holds an object in ``arm``'s gripper at ``object_in_tcp`` (its pose in the TCP frame).

        It may touch that gripper and collides with everything else, the other arm included.
        ``shape`` is a scene shape dict, e.g. ``{"type": "cylinder", "radius": 0.035, "length": 0.28}``.
        """
        kind, params, mesh = _shape_arguments(shape, base_dir)
        self._core.attach(self._arm(arm), name, kind, params, _arrays.transform(object_in_tcp, "object_in_tcp").ravel().tolist(), max_error, mesh)

    def detach(self, arm: str) -> None:
        self._core.detach(self._arm(arm))

    @staticmethod
    def _arm(arm: str) -> int:
        if arm not in ARM_INDEX:
            raise ValueError(f"arm: expected 'left' or 'right', got {arm!r}")
        return ARM_INDEX[arm]

    # ---- queries --------------------------------------------------------------------------
    def configuration(self, left: ArrayLike, right: ArrayLike) -> NDArray[np.float64]:
        """The dual configuration (left joints, then right joints)."""
        return np.concatenate([self.robot.arms["left"]._q(left), self.robot.arms["right"]._q(right)])

    def _mode(self, mode: Optional[str]) -> str:
        return self.mode if mode is None else mode

    @property
    def mode(self) -> Mode:
        """The mode of calls that name none: ``"fast"`` or ``"exact"``."""
        return self._core.mode  # type: ignore[no-any-return]

    @mode.setter
    def mode(self, mode: Mode) -> None:
        if mode not in ("fast", "exact"):
            raise ValueError(f"mode: expected 'fast' or 'exact', got {mode!r}")
        self._core.mode = mode

    def in_collision(self, q: ArrayLike, mode: Optional[Mode] = None) -> bool:
        """Whether configuration ``q`` collides. The core checks a float64 vector's shape and
        values, and converts anything else (lists, other dtypes) with a clear error."""
        return self._core.in_collision(q, mode)

    def arm_self_collision(self, arm: str, q_arm: ArrayLike, mode: Mode = "exact") -> bool:
        """Whether ``arm`` at ``q_arm`` hits itself or the torso (the other arm and the world ignored):
        the samples the reachability map leaves out."""
        return self._core.arm_self_collision(self._arm(arm), self.robot.arms[arm]._q(q_arm), mode)

    def collisions(self, q: ArrayLike, mode: Optional[Mode] = None) -> list[tuple[str, str]]:
        """Every colliding pair at ``q``, by link, obstacle or object name."""
        return self._core.collisions(_arrays.vector(q, "q", self.dof), self._mode(mode))

    def check_batch(self, configurations: ArrayLike, mode: Optional[Mode] = None, threads: int = 0) -> NDArray[np.bool_]:
        """In-collision flags (N,) for configurations (N, dof)."""
        return self._core.check_batch(_arrays.rows(configurations, "configurations", self.dof), self._mode(mode), threads)

    def check_motion(
        self, start: ArrayLike, end: ArrayLike, max_step: float = 0.02, mode: Optional[Mode] = None, continuous: bool = False, depth_tolerance: float = 1e-5
    ) -> bool:
        """Whether the segment from ``start`` to ``end`` collides at any state interpolated every
        ``max_step`` (largest joint step): one segment, in a few microseconds, for planners that
        check their motions one at a time. Runs of segments that hold one arm still check that arm
        once (the checker remembers it from call to call).

        With ``continuous=True``, every configuration between the states too: the segment is free
        only if no contact deeper than ``depth_tolerance`` metres lies anywhere on it (about 3.5×
        the cost of a discrete check; docs/collision.md)."""
        return self._core.check_motion(start, end, max_step, mode, continuous, depth_tolerance)

    def check_motions(
        self,
        starts: ArrayLike,
        ends: ArrayLike,
        max_step: float = 0.02,
        mode: Optional[Mode] = None,
        threads: int = 0,
        continuous: bool = False,
        depth_tolerance: float = 1e-5,
    ) -> NDArray[np.bool_]:
        """Per segment, whether any state interpolated every ``max_step`` (largest joint step)
        collides; with ``continuous=True``, any configuration on it (see :meth:`check_motion`)."""
        return self._core.check_motions(starts, ends, max_step, mode, threads, continuous, depth_tolerance)

    def check_motions_counted(
        self,
        starts: ArrayLike,
        ends: ArrayLike,
        max_step: float = 0.02,
        mode: Optional[Mode] = None,
        threads: int = 0,
        continuous: bool = False,
        depth_tolerance: float = 1e-5,
    ) -> tuple[NDArray[np.bool_], int]:
        """As :meth:`check_motions`, also returning the number of interpolated states checked
        (in continuous checks, of the fine states, no farther apart than ``depth_tolerance``)."""
        return self._core.check_motions_counted(starts, ends, max_step, mode, threads, continuous, depth_tolerance)

    def min_distance(self, q: ArrayLike) -> tuple[float, Optional[tuple[str, str]]]:
        """The smallest exact distance (m) between any checked pair at ``q``, with the pair (0 in contact)."""
        return self._core.min_distance(_arrays.vector(q, "q", self.dof))

    # ---- collision-free IK ----------------------------------------------------------------
    def _ik_arguments(self, arm: str, other_q: Optional[ArrayLike]) -> tuple[int, Arm, NDArray[np.float64]]:
        """The arm's index, the arm, and the other arm's joints (default: home)."""
        index = self._arm(arm)
        other = self.robot.arms["right" if arm == "left" else "left"]
        return index, self.robot.arms[arm], other.home if other_q is None else other._q(other_q, "other_q")

    def ik(
        self,
        arm: str,
        target: ArrayLike,
        other_q: Optional[ArrayLike] = None,
        seed: Optional[ArrayLike] = None,
        solver: str = "auto",
        ranking: Literal["manipulability", "seed_distance"] = "manipulability",
        max_solutions: int = 8,
        mode: Mode = "exact",
    ) -> list[tuple[NDArray[np.float64], float, float]]:
        """Collision-free IK of ``arm`` for ``target`` (4x4 TCP pose), with the other arm at ``other_q``
        (default: home) and the held objects: up to ``max_solutions`` distinct solutions, best first,
        as (q, manipulability, distance to seed). Raises :class:`twohands.IkError` when there is none."""
        index, own, other = self._ik_arguments(arm, other_q)
        seed_q = own.home if seed is None else own._ik_seed(seed, "seed")
        if max_solutions < 1:
            raise ValueError(f"max_solutions: must be at least 1, got {max_solutions}")
        return self._core.ik(own._ik_core(), index, _arrays.transform(target, "target"), other, seed_q, solver, ranking, max_solutions, mode)

    def ik_batch(
        self,
        arm: str,
        targets: ArrayLike,
        other_q: Optional[ArrayLike] = None,
        seeds: Optional[ArrayLike] = None,
        solver: str = "auto",
        ranking: Literal["manipulability", "seed_distance"] = "manipulability",
        max_solutions: int = 4,
        mode: Mode = "exact",
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """The best collision-free solution per target (N, 4, 4): (solutions (N, dof), success (N,))."""
        index, own, other = self._ik_arguments(arm, other_q)
        poses = np.ascontiguousarray(np.asarray(targets, dtype=np.float64))
        if poses.ndim != 3 or poses.shape[1:] != (4, 4):
            raise ValueError(f"targets: expected shape (N, 4, 4), got {poses.shape}")
        seed_rows = np.tile(own.home, (len(poses), 1)) if seeds is None else own._ik_seed(seeds, "seeds", batch=True)
        return self._core.ik_batch(own._ik_core(), index, poses.reshape(len(poses), 16), other, seed_rows, solver, ranking, max_solutions, mode)

    # ---- the model ------------------------------------------------------------------------
    def sphere_report(self) -> list[dict]:
        """Per collision body: name, moving, gripper, sphere count and measured over-approximation (m)."""
        return self._core.bodies()

    @property
    def sphere_count(self) -> int:
        return self._core.sphere_count

    def allowed_pairs(self) -> dict[tuple[str, str], str]:
        """Pairs never checked, with why: adjacent, always, never, static or user."""
        return self._core.allowed_pairs()

    def world_spheres(self, q: ArrayLike) -> tuple[list[str], NDArray[np.float64], NDArray[np.float64]]:
        """The sphere model placed at ``q``: body names, centres (S, 3), radii (S,)."""
        return self._core.world_spheres(_arrays.vector(q, "q", self.dof))
