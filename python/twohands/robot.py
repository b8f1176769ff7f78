"""Robots and arms: the kinematics of a fixed dual-arm robot."""

from __future__ import annotations

import os
import warnings
from importlib import resources
from pathlib import Path, PurePosixPath
from typing import Any, Mapping, Sequence

import numpy as np
import yaml
from numpy.typing import ArrayLike, NDArray

from . import _arrays, _core

DEFAULT_ROBOT = "dual_lwa4d"

#: The settings of both IK solvers, the core's own type (defaults and fields: docs/ik.md).
IkSettings = _core.IkSettings
IK_SETTINGS_FIELDS = ("position_tolerance", "orientation_tolerance", "max_iterations", "max_restarts", "redundancy_steps", "random_seed", "damping_floor")


def ik_settings(settings: IkSettings | None = None, **overrides: Any) -> IkSettings | None:
    """``settings`` with the fields given in ``overrides`` replaced (None keeps a field); None stands
    for the defaults, which the core fills in."""
    changed = {field: value for field, value in overrides.items() if value is not None}
    if not changed:
        return settings
    unknown = sorted(set(changed) - set(IK_SETTINGS_FIELDS))
    if unknown:
        raise TypeError(f"unknown IK settings {unknown}; IkSettings has {list(IK_SETTINGS_FIELDS)}")
    kept = {} if settings is None else {field: getattr(settings, field) for field in IK_SETTINGS_FIELDS}
    return IkSettings(**{**kept, **changed})


#: IK seeds this far outside a joint limit (rad or m) are clamped without a warning (rounding).
SEED_SLACK = 1e-9


def shipped_robots() -> list[str]:
    """Names of the robots shipped with the package (the registry: ``robots/<name>/robot.yaml``)."""
    folder = Path(str(resources.files("twohands") / "robots"))
    return sorted(p.name for p in folder.iterdir() if (p / "robot.yaml").is_file())


def shipped_robot_dir(name: str = DEFAULT_ROBOT) -> Path:
    """Folder of a robot shipped with the package (robot.yaml, and the URDF unless a pip package has it)."""
    folder = Path(str(resources.files("twohands") / "robots" / name))
    if not (folder / "robot.yaml").is_file():
        raise ValueError(f"robot: no shipped robot named {name!r} (shipped: {', '.join(shipped_robots())})")
    return folder


def installed_file(package: str, path: str, field: str, origin: str) -> Path:
    """The file of pip package ``package`` whose installed path ends with ``path`` (the config's
    ``{package: ..., path: ...}`` form; ``field`` and ``origin`` name it in errors)."""
    from importlib import metadata

    try:
        distribution = metadata.distribution(package)
    except metadata.PackageNotFoundError:
        raise _core.RobotConfigError(
            f"invalid robot config {origin}: {field}.package: the pip package {package!r} is not installed; "
            f"install it (pip install {package}; the shipped robots need it: pip install 'twohands[robots]')"
        ) from None
    wanted = PurePosixPath(path).parts
    for file in distribution.files or ():
        if file.parts[-len(wanted) :] == wanted:
            found = Path(str(distribution.locate_file(file)))
            if found.is_file():
                return found
    raise _core.RobotConfigError(f"invalid robot config {origin}: {field}.path: {path!r} is not a file of {package} {distribution.version}")


def config_file(source: object, field: str, config_dir: Path, origin: str) -> Path:
    """A file the config names: a path (relative to the config's folder) or ``{package, path}``."""
    if isinstance(source, str):
        return config_dir / source
    if isinstance(source, Mapping) and set(source) == {"package", "path"} and all(isinstance(v, str) for v in source.values()):
        return installed_file(source["package"], source["path"], field, origin)
    raise _core.RobotConfigError(f"invalid robot config {origin}: {field}: expected a path or {{package: NAME, path: PATH}}, got {source!r}")


def srdf_group_states(path: Path) -> dict[str, dict[str, float]]:
    """The SRDF's named states (``<group_state>``): joint values by state name."""
    import xml.etree.ElementTree as ElementTree

    try:
        root = ElementTree.parse(path).getroot()
    except ElementTree.ParseError as error:
        raise _core.TwohandsError(f"srdf {path}: not valid XML: {error}") from None
    # Some SRDFs (example-robot-data's Baxter) write joints as "<robot name>/<joint>".
    prefix = f"{root.get('name', '')}/"
    states: dict[str, dict[str, float]] = {}
    for state in root.iter("group_state"):
        values = states.setdefault(state.get("name", ""), {})
        for joint in state.iter("joint"):
            name = joint.get("name", "")
            values[name.removeprefix(prefix)] = float(joint.get("value", "nan"))
    return states


def _home_from_state(data: dict, srdf: Path | None, origin: str, arm_joints: Mapping[str, Sequence[str]]) -> dict:
    """The config with each arm's ``home_state`` replaced by that SRDF state's values of the arm's joints."""
    states = None
    resolved = {**data, "arms": {name: dict(arm) for name, arm in data["arms"].items()}}
    for name, arm in resolved["arms"].items():
        state = arm.pop("home_state", None)
        if state is None:
            continue
        field = f"arms.{name}.home_state"
        if srdf is None:
            raise _core.RobotConfigError(f"invalid robot config {origin}: {field}: names an SRDF state, but the config has no 'srdf'")
        if "home" in arm:
            raise _core.RobotConfigError(f"invalid robot config {origin}: {field}: give either 'home' or 'home_state', not both")
        states = srdf_group_states(srdf) if states is None else states
        if state not in states:
            raise _core.RobotConfigError(f"invalid robot config {origin}: {field}: {srdf} has no group_state {state!r} (it has {sorted(states)})")
        missing = [joint for joint in arm_joints[name] if joint not in states[state]]
        if missing:
            raise _core.RobotConfigError(f"invalid robot config {origin}: {field}: state {state!r} gives no value for joints {missing}")
        arm["home"] = [states[state][joint] for joint in arm_joints[name]]
    return resolved


class Arm:
    """One arm: a serial chain from its base link to its TCP.

    Joint vectors have one entry per arm joint, in ``joint_names`` order.
    """

    def __init__(self, core_arm: _core.Arm, core_robot: _core.Robot) -> None:
        self._core = core_arm
        self._robot_core = core_robot
        info = core_arm.info()
        self.name: str = core_arm.name
        self.dof: int = core_arm.dof
        self.joint_names: list[str] = info.joint_names
        self.lower: NDArray[np.float64] = info.lower
        self.upper: NDArray[np.float64] = info.upper
        self.velocity_limits: NDArray[np.float64] = info.velocity_limits
        self.effort_limits: NDArray[np.float64] = info.effort_limits
        self.acceleration_limits: NDArray[np.float64] | None = info.acceleration_limits
        self.home: NDArray[np.float64] = info.home
        self.base_link: str = info.base_link
        self.tcp_link: str = info.tcp_link
        self.base_pose: NDArray[np.float64] = info.base_pose
        self.link_names: list[str] = info.link_names
        self.gripper_links: list[str] = info.gripper_links
        self.finger_joints: list[str] = info.finger_joints
        self.model_q_indices: list[int] = info.model_q_indices
        #: The parallel-jaw gripper as the planner sees it (widths in metres); None without one.
        self.gripper: _core.GripperInfo | None = info.gripper
        for array in (self.lower, self.upper, self.home, self.base_pose):
            array.setflags(write=False)

    def __repr__(self) -> str:
        return f"Arm({self.name!r}, dof={self.dof}, {self.base_link} -> {self.tcp_link})"

    def _q(self, q: ArrayLike, field: str = "q") -> NDArray[np.float64]:
        return _arrays.vector(q, field, self.dof)

    def _batch(self, configurations: ArrayLike, field: str = "configurations") -> NDArray[np.float64]:
        return _arrays.rows(configurations, field, self.dof)

    def _ik_seed(self, seed: ArrayLike, name: str, batch: bool = False) -> NDArray[np.float64]:
        """An IK seed (dof,) or seeds (N, dof); values outside the joint limits are clamped into them,
        with a warning naming the first such value (docs/ik.md)."""
        array = self._batch(seed, name) if batch else self._q(seed, name)
        outside = (array < self.lower - SEED_SLACK) | (array > self.upper + SEED_SLACK)
        if outside.any():
            where = tuple(int(i) for i in np.argwhere(outside)[0])
            joint = where[-1]
            warnings.warn(
                f"{name}[{', '.join(map(str, where))}] = {array[where]:.6g} is outside the limits "
                f"[{self.lower[joint]:.6g}, {self.upper[joint]:.6g}] of joint '{self.joint_names[joint]}' "
                f"({int(outside.sum())} value(s) outside); clamped into the limits",
                stacklevel=3,
            )
        return np.clip(array, self.lower, self.upper)

    def finger_values(self, width: float) -> NDArray[np.float64]:
        """The finger joint values (``finger_joints`` order) that put the pads ``width`` metres
        apart, clamped to the stroke (docs/robot-config.md)."""
        return np.asarray(self._core.finger_values(float(width)))

    def fk(self, q: ArrayLike) -> NDArray[np.float64]:
        """TCP pose in the world (URDF root) frame, a 4x4 homogeneous matrix."""
        return self._core.fk(self._q(q))

    def jacobian(self, q: ArrayLike) -> NDArray[np.float64]:
        """Geometric Jacobian (6, dof): linear rows first, at the TCP origin, in world axes."""
        return self._core.jacobian(self._q(q))

    def manipulability(self, q: ArrayLike) -> float:
        """Yoshikawa manipulability sqrt(det(J Jᵀ))."""
        return self._core.manipulability(self._q(q))

    def link_poses(self, q: ArrayLike) -> dict[str, NDArray[np.float64]]:
        """World pose of every link the arm carries, base link first."""
        poses = self._core.link_poses(self._q(q))
        return dict(zip(self.link_names, poses))

    def fk_batch(self, configurations: ArrayLike, threads: int = 0) -> NDArray[np.float64]:
        """TCP poses (N, 4, 4) for configurations (N, dof). ``threads=0`` uses all cores."""
        return self._core.fk_batch(self._batch(configurations), threads)

    def jacobian_batch(self, configurations: ArrayLike, threads: int = 0) -> NDArray[np.float64]:
        """Jacobians (N, 6, dof) for configurations (N, dof)."""
        return self._core.jacobian_batch(self._batch(configurations), threads)

    def manipulability_batch(self, configurations: ArrayLike, threads: int = 0) -> NDArray[np.float64]:
        """Manipulability (N,) for configurations (N, dof)."""
        return self._core.manipulability_batch(self._batch(configurations), threads)

    def _ik_core(self) -> _core.ArmIk:
        """The arm's IK solvers, built on first use on the arm's own chain (see docs/ik.md)."""
        core = self.__dict__.get("_ik")
        if core is None:
            core = _core.ArmIk.from_robot(self._robot_core, self.name)
            self.__dict__["_ik"] = core
        return core

    @property
    def ik_solvers(self) -> tuple[str, ...]:
        """IK solvers this arm has: ``("analytic", "numeric")`` for a 7-DOF SRS arm, else ``("numeric",)``."""
        return tuple(self._ik_core().solvers)

    @property
    def analytic_ik_unavailable_reason(self) -> str | None:
        """Why the analytic solver does not apply to this arm (``None`` when it does)."""
        return self._ik_core().analytic_unavailable_reason

    def ik(
        self, target: ArrayLike, seed: ArrayLike | None = None, solver: str = "auto", *, settings: IkSettings | None = None, **overrides: Any
    ) -> NDArray[np.float64]:
        """Joint values (dof,) that put the TCP at ``target`` (4x4, world frame), within the joint limits.

        ``seed`` (default: ``home``) is where the search starts; the solution closest to it is preferred.
        ``solver``: ``"auto"`` (analytic when the arm is SRS, else numeric), ``"analytic"`` or ``"numeric"``.
        A seed outside the joint limits is clamped into them, with a warning.
        ``settings`` (:class:`IkSettings`, default: the defaults of docs/ik.md, tolerances 1e-9 m / 1e-9 rad);
        single fields may be overridden by keyword (``max_restarts=0``).
        Raises ``IkError`` when there is no solution (saying whether the target is beyond reach) and
        ``TwohandsError`` for a malformed target, seed or setting, or a solver the arm does not have.
        """
        target = _arrays.transform(target, "target")
        seed_array = None if seed is None else self._ik_seed(seed, "seed")
        q, _ = self._ik_core().solve(target, seed_array, solver, ik_settings(settings, **overrides))
        return q

    def ik_all(
        self, target: ArrayLike, arm_angle: float | None = None, samples: int = 64, seed: ArrayLike | None = None
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Analytic IK branch solutions within the joint limits (SRS arms only): all branches at the
        swivel (arm) angle ``arm_angle`` (radians), or at ``samples`` (at least 1) angles around the circle.
        Returns (solutions (k, dof), their arm angles (k,)); k may be 0."""
        seed_q = None if seed is None else self._ik_seed(seed, "seed")
        return self._ik_core().analytic_solutions(_arrays.transform(target, "target"), arm_angle, samples, seed_q)

    def ik_batch(
        self,
        targets: ArrayLike,
        seeds: ArrayLike | None = None,
        solver: str = "auto",
        *,
        threads: int = 0,
        settings: IkSettings | None = None,
        **overrides: Any,
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """IK of N targets (N, 4, 4): returns ``(solutions (N, dof), success (N,) bool)``.

        Rows of failed targets are NaN; unreachable targets raise nothing. ``seeds``: None (``home``),
        one joint vector (dof,) for all, or one per target (N, dof). ``threads=0`` uses all cores; the
        results do not depend on it (target i draws its restarts from the stream (random_seed, i)).
        ``settings`` and keyword overrides as in :meth:`ik`.
        """
        array = _arrays._as_float64(targets, "targets")
        if array.ndim != 3 or array.shape[1:] != (4, 4):
            raise _core.TwohandsError(f"targets: expected shape (N, 4, 4), got {array.shape}")
        flat = np.ascontiguousarray(array.reshape(len(array), 16))
        seed_rows = None
        if seeds is not None:
            seed_array = _arrays._as_float64(seeds, "seeds")
            seed_rows = self._ik_seed(seed_array[None, :] if seed_array.ndim == 1 else seed_array, "seeds", batch=True)
        return self._ik_core().solve_batch(flat, seed_rows, solver, threads, ik_settings(settings, **overrides))

    def random_configurations(self, count: int, seed: int) -> NDArray[np.float64]:
        """Uniform samples within the joint limits (continuous joints in [-π, π])."""
        rng = np.random.default_rng(seed)
        lower = np.where(np.isfinite(self.lower), self.lower, -np.pi)
        upper = np.where(np.isfinite(self.upper), self.upper, np.pi)
        return rng.uniform(lower, upper, size=(count, self.dof))


class Robot:
    """A fixed dual-arm robot: a URDF plus a config naming its two arms."""

    def __init__(self, core_robot: _core.Robot, config_path: Path | None = None, srdf_path: Path | None = None) -> None:
        self._core = core_robot
        self.config_path = config_path
        #: The config's SRDF (its disabled pairs join the collision model's ACM), or None.
        self.srdf_path = srdf_path
        self.arms: dict[str, Arm] = {name: Arm(core_robot.arm(name), core_robot) for name in ("left", "right")}

    @classmethod
    def default(cls) -> "Robot":
        """The shipped robot: a torso with two 7-DOF Schunk LWA 4D arms and parallel grippers."""
        return cls.shipped(DEFAULT_ROBOT)

    @classmethod
    def shipped(cls, name: str) -> "Robot":
        """A robot of the package's registry (:func:`shipped_robots`): ``dual_lwa4d``, ``baxter``, ``pr2``.
        Baxter and PR2 come from the ``example-robot-data`` pip package (``twohands[robots]``)."""
        folder = shipped_robot_dir(name)
        return cls.from_config(folder / "robot.yaml")

    @staticmethod
    def registry() -> list[str]:
        """Names of the shipped robots, for :meth:`shipped` and ``--robot``."""
        return shipped_robots()

    @classmethod
    def from_config(cls, config: str | os.PathLike[str], package_dirs: Sequence[str | os.PathLike[str]] = ()) -> "Robot":
        """Loads a robot config whose ``urdf`` key names the URDF: a path relative to the config, or
        ``{package: NAME, path: PATH}``, a file of an installed pip package (docs/robot-config.md)."""
        config_path = Path(config)
        data = yaml.safe_load(config_path.read_text())
        urdf = data.get("urdf") if isinstance(data, dict) else None
        if not urdf:
            raise _core.RobotConfigError(f"invalid robot config {config_path}: urdf: missing; give the URDF path or use Robot.from_urdf")
        return cls.from_urdf(config_file(urdf, "urdf", config_path.parent, str(config_path)), config_path, package_dirs)

    @classmethod
    def from_urdf(
        cls,
        urdf: str | os.PathLike[str],
        config: str | os.PathLike[str] | Mapping[str, Any],
        package_dirs: Sequence[str | os.PathLike[str]] = (),
    ) -> "Robot":
        """Loads a URDF with a robot config, given as a YAML file or as a dict (whose relative paths
        are taken from the current folder)."""
        if isinstance(config, Mapping):
            text, origin, config_path = yaml.safe_dump(dict(config), sort_keys=False), "<dict>", None
        else:
            config_path = Path(config)
            text, origin = config_path.read_text(), str(config_path)
        data = yaml.safe_load(text)
        srdf = None
        if isinstance(data, dict) and data.get("srdf") is not None:
            srdf = config_file(data["srdf"], "srdf", Path(".") if config_path is None else config_path.parent, origin)
            if not srdf.is_file():
                raise FileNotFoundError(f"robot config {origin}: srdf: no file {srdf}")
        dirs = [str(p) for p in package_dirs]
        arms = data.get("arms") if isinstance(data, dict) else None
        if isinstance(arms, dict) and any(isinstance(arm, dict) and "home_state" in arm for arm in arms.values()):
            # The arms' joints come from the model: load it once without the states to learn them.
            bare = {**data, "arms": {name: {k: v for k, v in arm.items() if k != "home_state"} for name, arm in arms.items()}}
            first = _core.Robot.load(str(urdf), yaml.safe_dump(bare, sort_keys=False), origin, dirs)
            joints = {name: first.arm(name).info().joint_names for name in ("left", "right") if name in arms}
            text = yaml.safe_dump(_home_from_state(data, srdf, origin, joints), sort_keys=False)
        core = _core.Robot.load(str(urdf), text, origin, dirs)
        return cls(core, config_path, srdf)

    def __repr__(self) -> str:
        return f"Robot({self.name!r}, arms={list(self.arms)}, urdf={str(self.urdf_path)!r})"

    @property
    def name(self) -> str:
        return self._core.name

    @property
    def urdf_path(self) -> Path:
        return Path(self._core.urdf_path)

    @property
    def hash(self) -> str:
        """SHA-256 of the URDF and the config: the key of every cache built for this robot."""
        return self._core.hash

    @property
    def link_names(self) -> list[str]:
        return self._core.link_names

    @property
    def joint_names(self) -> list[str]:
        """Movable joints of the whole robot, in full-configuration order."""
        return self._core.joint_names

    @property
    def fixed_configuration(self) -> NDArray[np.float64]:
        """Full configuration with every arm joint at 0 and other joints at their config values."""
        return self._core.fixed_configuration

    def full_configuration(self, left: ArrayLike | None = None, right: ArrayLike | None = None) -> NDArray[np.float64]:
        """Full configuration vector with each arm at the given joints, or at home when omitted."""
        q = self.fixed_configuration.copy()
        for name, values in (("left", left), ("right", right)):
            arm = self.arms[name]
            q[arm.model_q_indices] = arm.home if values is None else arm._q(values)
        return q

    def link_poses(self, q: ArrayLike | None = None) -> dict[str, NDArray[np.float64]]:
        """World pose of every link for a full configuration (default: both arms at home)."""
        full = self.full_configuration() if q is None else _arrays.vector(q, "q", len(self.joint_names))
        return dict(zip(self.link_names, self._core.link_poses(full)))

    def link_geometry(self, link: str, kind: str = "collision") -> list[_core.LinkGeometry]:
        """Shapes of one link (``kind`` 'collision' or 'visual'), each with its ``type``, its ``origin``
        in the link frame and the fields of that type (``size``; ``radius``, ``length``; ``path``, ``scale``)."""
        return self._core.link_geometry(link, kind)
