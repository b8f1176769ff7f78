"""The reachability map R (paper section II-A) with a capability map of approach directions.

Built in the Rust core; stored as one ``.npz`` per map (no pickle) with versioned metadata,
cached under the user cache directory and keyed by the robot hash. See docs/reachability.md.
"""

from __future__ import annotations

import json
import os
import time
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _arrays, _core
from .cache import cache_dir
from .collision import CollisionChecker
from .robot import Robot

# 2: samples where an arm hits itself or the torso are left out (self_collision).
FORMAT_VERSION = 2
DEFAULT_RESOLUTION = 0.03
# Per arm. With self-collisions left out, 4 M changes 3.3% of reachable voxels from N/2 to N.
DEFAULT_SAMPLES = 4_000_000
DEFAULT_SEED = 0
ARMS = ("left", "right")


class StaleMapError(ValueError):
    """A stored map that does not belong to this robot, these settings or this format."""


@dataclass(frozen=True)
class ReachSettings:
    resolution: float = DEFAULT_RESOLUTION
    samples: int = DEFAULT_SAMPLES
    seed: int = DEFAULT_SEED
    #: Leave out samples where the arm collides with itself or the torso (exact geometry).
    self_collision: bool = True

    def __post_init__(self) -> None:
        if not (np.isfinite(self.resolution) and self.resolution > 0):
            raise ValueError(f"resolution: must be a positive number of metres, got {self.resolution}")
        if self.samples < 1:
            raise ValueError(f"samples: must be at least 1, got {self.samples}")
        if self.seed < 0:
            raise ValueError(f"seed: must be non-negative, got {self.seed}")


ProgressCallback = Callable[[str, int, int], None]


class ReachabilityMap:
    """Per voxel and arm: sample count, mean manipulability (0 = unreachable) and approach directions."""

    def __init__(self, core_map: _core.ReachMap, metadata: dict) -> None:
        self._core = core_map
        self.metadata = metadata
        grid = core_map.grid()
        self.origin = np.array(grid.origin)
        self.resolution: float = grid.resolution
        self.dims: tuple[int, int, int] = tuple(grid.dims)  # type: ignore[assignment]
        self.build_seconds: float | None = metadata.get("build_seconds")

    # ---- building -------------------------------------------------------------------------
    @classmethod
    def build(
        cls,
        robot: Robot,
        settings: ReachSettings = ReachSettings(),
        progress: bool | ProgressCallback = True,
    ) -> "ReachabilityMap":
        """Samples ``settings.samples`` configurations per arm; shows a progress bar unless ``progress=False``."""
        start = time.perf_counter()

        def make_builder() -> _core.ReachBuilder:
            checker = None
            if settings.self_collision:
                checker = CollisionChecker(robot)
            return _core.ReachBuilder(robot._core, settings.resolution, settings.samples, settings.seed, checker)

        def run(builder: _core.ReachBuilder, report: ProgressCallback) -> None:
            total = builder.total_chunks
            step = max(1, total // 25)
            for index, arm in enumerate(ARMS):
                done = 0
                while done < total:
                    done += builder.add_chunks(index, step)
                    report(arm, done, total)

        if progress is True:
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

            with Progress(TextColumn("reachability map: {task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(), transient=True) as bar:
                # The collision model is built (or read from its cache) before the first sample.
                model = bar.add_task("collision model", total=None) if settings.self_collision else None
                builder = make_builder()
                if model is not None:
                    bar.remove_task(model)
                tasks = {arm: bar.add_task(f"{arm} arm", total=builder.total_chunks) for arm in ARMS}
                run(builder, lambda arm, done, _total: bar.update(tasks[arm], completed=done))
        else:
            builder = make_builder()
            if callable(progress):
                run(builder, progress)
        core_map = builder.finish()
        metadata = cls._metadata_for(robot, settings, core_map.filter)
        metadata["build_seconds"] = time.perf_counter() - start
        return cls(core_map, metadata)

    @staticmethod
    def _metadata_for(robot: Robot, settings: ReachSettings, sample_filter: str) -> dict:
        return {
            "format": "twohands-reach",
            "format_version": FORMAT_VERSION,
            "robot_name": robot.name,
            "robot_hash": robot.hash,
            "arm_names": list(ARMS),
            "resolution": settings.resolution,
            "samples_per_arm": settings.samples,
            "seed": settings.seed,
            "sample_filter": sample_filter,
            "self_collision": settings.self_collision,
            "direction_bins": _core.DIRECTION_BINS,
        }

    @classmethod
    def for_robot(
        cls,
        robot: Robot,
        settings: ReachSettings = ReachSettings(),
        progress: bool | ProgressCallback = True,
        log: Callable[[str], None] = print,
    ) -> "ReachabilityMap":
        """The cached map of this robot and these settings, built (and cached) when missing or unusable."""
        path = cls.cache_path(robot, settings)
        if path.exists():
            try:
                return cls.load(path, robot=robot, settings=settings)
            except (StaleMapError, ValueError, OSError, KeyError, EOFError, zipfile.BadZipFile) as error:
                log(f"rebuilding the reachability map: the cached file {path} is unusable ({error})")
        reach_map = cls.build(robot, settings, progress)
        reach_map.save(path)
        return reach_map

    @staticmethod
    def cache_path(robot: Robot, settings: ReachSettings) -> Path:
        # A filtered map depends on the collision model too: a new model format rebuilds it.
        filtered = f"c{_core.COLLISION_CACHE_VERSION}" if settings.self_collision else "a"
        name = f"reach-v{FORMAT_VERSION}-{robot.hash[:16]}-r{settings.resolution:g}-n{settings.samples}-s{settings.seed}-{filtered}.npz"
        return cache_dir() / "reach" / name

    # ---- persistence ----------------------------------------------------------------------
    def save(self, path: str | os.PathLike[str]) -> Path:
        """Writes the map atomically (a temporary file, then a rename)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays: dict[str, np.ndarray] = {"metadata": np.array(json.dumps(self.metadata, sort_keys=True))}
        for arm in ARMS:
            arrays[f"{arm}_counts"] = self._core.counts(arm)
            arrays[f"{arm}_manipulability"] = self._core.manipulability(arm)
            arrays[f"{arm}_directions"] = self._core.directions(arm)
            arrays[f"{arm}_rejected"] = np.array(self._core.rejected_samples(arm), dtype=np.uint64)
        arrays["grid"] = np.array([*self.origin, self.resolution, *self.dims], dtype=np.float64)
        temporary = path.with_name(path.name + f".tmp{os.getpid()}")
        with open(temporary, "wb") as handle:
            np.savez_compressed(handle, **arrays)
        os.replace(temporary, path)
        return path

    @classmethod
    def load(cls, path: str | os.PathLike[str], robot: Robot | None = None, settings: ReachSettings | None = None) -> "ReachabilityMap":
        """Reads a stored map. With ``robot`` (and ``settings``), a map of another robot or settings is
        rejected with :class:`StaleMapError`; a corrupt or truncated file raises ``ValueError``."""
        path = Path(path)
        try:
            with np.load(path, allow_pickle=False) as stored:
                data = {key: stored[key] for key in stored.files}
        except (zipfile.BadZipFile, EOFError, OSError, ValueError) as error:
            if isinstance(error, FileNotFoundError):
                raise
            raise ValueError(f"{path}: corrupt or truncated map file ({type(error).__name__}: {error})") from None
        try:
            metadata = json.loads(str(data["metadata"]))
        except (KeyError, json.JSONDecodeError) as error:
            raise ValueError(f"{path}: metadata missing or unreadable ({error})") from None
        if metadata.get("format") != "twohands-reach":
            raise StaleMapError(f"{path}: not a twohands reachability map")
        if metadata.get("format_version") != FORMAT_VERSION:
            raise StaleMapError(f"{path}: format version {metadata.get('format_version')}, this twohands reads {FORMAT_VERSION}")
        if robot is not None and metadata.get("robot_hash") != robot.hash:
            raise StaleMapError(f"{path}: built for robot hash {str(metadata.get('robot_hash'))[:16]}…, this robot is {robot.hash[:16]}…")
        if settings is not None:
            for key, want in (("resolution", settings.resolution), ("samples_per_arm", settings.samples), ("seed", settings.seed), ("self_collision", settings.self_collision)):
                if metadata.get(key) != want:
                    raise StaleMapError(f"{path}: {key} is {metadata.get(key)}, wanted {want}")
        grid = data["grid"]
        origin, resolution, dims = grid[:3].tolist(), float(grid[3]), [int(v) for v in grid[4:7]]
        voxels = int(np.prod(dims))
        arrays = {}
        for kind, dtype in (("counts", np.uint32), ("manipulability", np.float64), ("directions", np.uint64)):
            arrays[kind] = []
            for arm in ARMS:
                array = data[f"{arm}_{kind}"]
                if array.dtype != dtype or array.shape != (voxels,):
                    raise ValueError(f"{path}: {arm}_{kind} has dtype {array.dtype} and shape {array.shape}, expected {np.dtype(dtype)} ({voxels},)")
                arrays[kind].append(np.ascontiguousarray(array))
        manipulability = arrays["manipulability"]
        if any((~np.isfinite(m)).any() or (m < 0).any() for m in manipulability):
            raise ValueError(f"{path}: manipulability values must be finite and non-negative")
        if any(((c == 0) & (m != 0)).any() for c, m in zip(arrays["counts"], manipulability)):
            raise ValueError(f"{path}: voxels without samples have non-zero manipulability")
        core_map = _core.ReachMap.from_arrays(
            origin,
            resolution,
            dims,
            list(ARMS),
            int(metadata["samples_per_arm"]),
            int(metadata["seed"]),
            str(metadata.get("sample_filter", "none")),
            arrays["counts"],
            manipulability,
            arrays["directions"],
            [int(data[f"{arm}_rejected"]) for arm in ARMS],
        )
        return cls(core_map, metadata)

    # ---- queries --------------------------------------------------------------------------
    def counts(self, arm: str) -> NDArray[np.uint32]:
        """Samples per voxel, shape ``dims``."""
        return self._core.counts(arm).reshape(self.dims)

    def manipulability(self, arm: str) -> NDArray[np.float64]:
        """Mean manipulability per voxel, shape ``dims`` (0 = unreachable)."""
        return self._core.manipulability(arm).reshape(self.dims)

    def directions(self, arm: str) -> NDArray[np.uint64]:
        """Bit mask of reached approach-direction bins per voxel, shape ``dims``."""
        return self._core.directions(arm).reshape(self.dims)

    def query(self, arm: str, points: ArrayLike) -> tuple[NDArray[np.uint32], NDArray[np.float64], NDArray[np.uint64]]:
        """Sample count, mean manipulability and direction mask at each point (N, 3)."""
        return self._core.query(arm, _arrays.rows(np.atleast_2d(points), "points", 3))

    def reachable(self, arm: str, points: ArrayLike) -> NDArray[np.bool_]:
        return self.query(arm, points)[0] > 0

    def reachable_voxels(self, arm: str) -> int:
        return self._core.reachable_voxels(arm)

    def both_reachable_voxels(self) -> int:
        return self._core.both_reachable_voxels()

    def reachability_change(self, other: "ReachabilityMap", arm: str) -> float:
        """Fraction of voxels reachable in either map whose reachability differs."""
        return self._core.reachability_change(other._core, arm)

    def direction_bins(self) -> NDArray[np.float64]:
        """The approach-direction bins (64, 3), unit vectors."""
        return self._core.direction_bins()

    def cone_mask(self, axis: ArrayLike, angle: float) -> int:
        """Mask of the direction bins within ``angle`` radians of ``axis``."""
        return self._core.cone_mask([float(v) for v in np.asarray(axis, dtype=float)], float(angle))

    def voxel_centres(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Voxel centre coordinates along x, y and z."""
        return tuple(self.origin[a] + (np.arange(self.dims[a]) + 0.5) * self.resolution for a in range(3))  # type: ignore[return-value]

    @property
    def samples_per_arm(self) -> int:
        return self._core.samples_per_arm

    @property
    def seed(self) -> int:
        return self._core.seed

    def rejected_samples(self, arm: str) -> int:
        return self._core.rejected_samples(arm)

    @property
    def sample_filter(self) -> str:
        return self._core.filter


def convergence(robot: Robot, settings: ReachSettings, progress: bool | ProgressCallback = False) -> dict[str, float]:
    """Fraction of reachable voxels that change when the sample count doubles from N/2 to N."""
    half = ReachabilityMap.build(robot, ReachSettings(settings.resolution, max(1, settings.samples // 2), settings.seed, settings.self_collision), progress)
    full = ReachabilityMap.build(robot, settings, progress)
    return {arm: full.reachability_change(half, arm) for arm in ARMS}
