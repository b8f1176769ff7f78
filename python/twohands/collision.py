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
from .robot import Arm, IkSettings, Robot

if TYPE_CHECKING:
    from .scene import Obstacle, Scene

Mode = Literal["fast", "exact"]
#: Sphere-model accuracy where neither the call nor the robot config's ``collision`` sets one (m).
DEFAULT_MAX_ERROR = 0.006
DEFAULT_GRIPPER_MAX_ERROR = 0.005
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


class CollisionChecker(_core.CollisionChecker):
    """Checks dual-arm configurations ``q`` = (left arm joints, then right arm joints).

    A subclass of the core's checker: the checks (``in_collision``, ``check_motion``,
    ``check_motions``, ``check_batch``, ``collisions``, ``min_distance``, ...) are the core's own
    methods, which take any array-like ``q`` (converted, or refused naming the field) and use
    :attr:`mode` where a call names none; this class adds what needs Python (mesh files, the
    cache, scene models, IK seeds). ``srdf`` (default: the robot config's ``srdf``, if any): an
    SRDF whose disabled collision pairs join the ACM."""

    def __new__(
        cls,
        robot: Robot,
        scene: Optional["Scene"] = None,
        mode: Mode = "fast",
        max_error: Optional[float] = None,
        gripper_max_error: Optional[float] = None,
        acm_samples: int = 20_000,
        acm_seed: int = 0,
        srdf: Optional[str | os.PathLike[str]] = None,
        use_cache: bool = True,
    ) -> "CollisionChecker":
        if mode not in ("fast", "exact"):
            raise ValueError(f"mode: expected 'fast' or 'exact', got {mode!r}")
        # Unset: the robot config's `collision` defaults, else the package's.
        config_error, config_gripper_error = robot._core.collision_defaults
        max_error = max_error if max_error is not None else config_error if config_error is not None else DEFAULT_MAX_ERROR
        if gripper_max_error is None:
            gripper_max_error = config_gripper_error if config_gripper_error is not None else DEFAULT_GRIPPER_MAX_ERROR
        for name, value in (("max_error", max_error), ("gripper_max_error", gripper_max_error)):
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"{name}: must be a positive distance in metres, got {value}")
        if acm_samples < 1:
            raise ValueError(f"acm_samples: must be at least 1, got {acm_samples}")
        meshes = {}
        for link in robot.link_names:
            for geometry in robot.link_geometry(link, "collision"):
                if geometry.type == "mesh":
                    meshes[geometry.path] = load_mesh(str(geometry.path))
        srdf = robot.srdf_path if srdf is None else srdf
        disabled = [] if srdf is None else _srdf_pairs(Path(srdf), robot)
        # The robot hash covers the URDF, the config and the mesh files; the SRDF joins the key by content.
        srdf_key = "" if srdf is None else "-srdf" + hashlib.sha256(Path(srdf).read_bytes()).hexdigest()[:16]
        cache_path = cache_dir() / "collision" / f"collision-v{CACHE_VERSION}-{robot.hash[:16]}-e{max_error:g}-g{gripper_max_error:g}-n{acm_samples}-s{acm_seed}{srdf_key}.json"
        cached = cache_path.read_text() if use_cache and cache_path.exists() else None
        checker = super().__new__(cls, robot._core, max_error, gripper_max_error, acm_samples, acm_seed, meshes, cached, disabled)
        if use_cache and checker.cache_json != cached:
            cache_path.parent.mkdir(parents=True, exist_ok=True)
            temporary = cache_path.with_name(cache_path.name + f".tmp{os.getpid()}")
            temporary.write_text(checker.cache_json)
            os.replace(temporary, cache_path)
        return checker

    def __init__(self, robot: Robot, scene: Optional["Scene"] = None, mode: Mode = "fast", *model_settings: object, **named_model_settings: object) -> None:
        # The model was built by __new__ (the core's constructor), from the settings after `mode`.
        self.robot = robot
        self.mode = mode
        if scene is not None:
            self.set_obstacles(scene.obstacles, base_dir=scene.base_dir)

    # ---- the world ------------------------------------------------------------------------
    def set_obstacles(self, obstacles: Iterable["Obstacle"], base_dir: Optional[str] = None) -> None:
        """Replaces the obstacles (scene ``Obstacle`` models)."""
        specs = []
        for obstacle in obstacles:
            kind, params, mesh = _shape_arguments(obstacle.shape.model_dump(), base_dir)
            specs.append((obstacle.name, kind, params, obstacle.pose.matrix().ravel().tolist(), mesh))
        self._set_obstacles(specs)

    def attach(self, arm: str, shape: dict, object_in_tcp: ArrayLike, name: str = "object", max_error: float = 0.005, base_dir: Optional[str] = None) -> None:
        """Holds an object in ``arm``'s gripper at ``object_in_tcp`` (its pose in the TCP frame).

        It may touch that gripper and collides with everything else, the other arm included.
        ``shape`` is a scene shape dict, e.g. ``{"type": "cylinder", "radius": 0.035, "length": 0.28}``.
        """
        kind, params, mesh = _shape_arguments(shape, base_dir)
        self._attach(arm, name, kind, params, _arrays.transform(object_in_tcp, "object_in_tcp").ravel().tolist(), max_error, mesh)

    # ---- configurations -------------------------------------------------------------------
    def configuration(self, left: ArrayLike, right: ArrayLike) -> NDArray[np.float64]:
        """The dual configuration (left joints, then right joints)."""
        return np.concatenate([self.robot.arms["left"]._q(left), self.robot.arms["right"]._q(right)])

    def arm_configurations(self, q: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The left and the right arm's joints of a dual configuration (the inverse of :meth:`configuration`)."""
        q = _arrays.vector(q, "q", self.dof)
        split = self.robot.arms["left"].dof
        return q[:split], q[split:]

    # ---- collision-free IK ----------------------------------------------------------------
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
        *,
        settings: Optional[IkSettings] = None,
    ) -> list[_core.IkSolution]:
        """Collision-free IK of ``arm`` for ``target`` (4x4 TCP pose), with the other arm at ``other_q``
        (default: home) and the held objects: up to ``max_solutions`` distinct solutions, best first
        (each with ``q``, ``manipulability`` and ``seed_distance``). ``settings``: the solver's
        :class:`IkSettings` (as :meth:`Arm.ik` takes them; ``random_seed`` seeds its restarts).
        Raises :class:`twohands.IkError` when there is none."""
        own = self._arm(arm)
        seed_q = None if seed is None else own._ik_seed(seed, "seed")
        search = _core.CollisionFreeSettings(ranking=ranking, max_solutions=max_solutions, mode=mode)
        return self._ik(own._ik_core(), arm, _arrays.transform(target, "target"), other_q, seed_q, solver, settings, search)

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
        *,
        settings: Optional[IkSettings] = None,
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """The best collision-free solution per target (N, 4, 4): (solutions (N, dof), success (N,)).
        ``settings`` as in :meth:`ik`."""
        own = self._arm(arm)
        poses = np.ascontiguousarray(np.asarray(targets, dtype=np.float64))
        if poses.ndim != 3 or poses.shape[1:] != (4, 4):
            raise ValueError(f"targets: expected shape (N, 4, 4), got {poses.shape}")
        seed_rows = np.tile(own.home, (len(poses), 1)) if seeds is None else own._ik_seed(seeds, "seeds", batch=True)
        search = _core.CollisionFreeSettings(ranking=ranking, max_solutions=max_solutions, mode=mode)
        return self._ik_batch(own._ik_core(), arm, poses.reshape(len(poses), 16), other_q, seed_rows, solver, settings, search)

    def _arm(self, arm: str) -> Arm:
        if arm not in ("left", "right"):
            raise ValueError(f"arm: expected 'left' or 'right', got {arm!r}")
        return self.robot.arms[arm]
