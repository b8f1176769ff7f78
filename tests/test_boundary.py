"""A Rust panic never reaches Python as anything but a ``RuntimeError``.

pyo3 alone raises a panic as its ``PanicException``, a ``BaseException`` that ``except Exception``
lets through. Every entry point of ``twohands._core`` runs its body through the bindings' one
boundary (``#[boundary]``, crates/twohands-py-boundary), which raises a ``RuntimeError`` instead.
No entry point panics on purpose, so these tests make one panic with
``_core._testing.inject_panic``, the test-only hook of docs/architecture.md: ``"entry"`` panics
at the start of the next entry point called, with the GIL held; ``"without_gil"`` at the start of
the next section that runs without the GIL.
"""

from __future__ import annotations

import inspect
import threading

import numpy as np
import pytest

import twohands
from twohands import _core

inject_panic = _core._testing.inject_panic
INTERNAL = "internal error in twohands-core"


@pytest.fixture(autouse=True)
def disarmed():
    yield
    disarm()


def disarm() -> None:
    try:
        inject_panic(None)
    except RuntimeError:  # a panic still armed at "entry" fires on this very call, and is spent
        pass


@pytest.fixture(scope="module")
def instances(default_robot: twohands.Robot) -> dict:
    checker = twohands.CollisionChecker(default_robot)
    arm_ik = _core.ArmIk.from_robot(default_robot._core, "left")
    reach_map = twohands.ReachabilityMap.build(default_robot, twohands.reach.ReachSettings(0.1, 2_000, 0, self_collision=False), progress=False)._core
    return {
        "Robot": default_robot._core,
        "Arm": default_robot._core.arm("left"),
        "CollisionChecker": checker,
        "ArmIk": arm_ik,
        "IkSettings": _core.IkSettings(),
        "HandoverSettings": _core.HandoverSettings(),
        "CollisionFreeSettings": _core.CollisionFreeSettings(),
        "PlannerSettings": _core.PlannerSettings(),
        "ReachBuilder": _core.ReachBuilder(default_robot._core, 0.1, 10, 0),
        "ReachMap": reach_map,
        "Trajectory": _core.time_parameterize(np.zeros((2, 1)), np.ones(1), np.ones(1)),
    }


def arguments(instances: dict) -> tuple[dict, dict]:
    """Values of the right types for every required parameter, by name, and where a name's type
    differs between entry points, by "Owner.entry.parameter". The values need only pass pyo3's
    conversion: with a panic armed at the entry, the body never runs."""
    f64_1, f64_2 = np.zeros(1), np.zeros((1, 1))
    by_name = {
        "q": f64_1, "q_arm": f64_1, "other_q": f64_1, "start": f64_1, "end": f64_1, "seed": f64_1,
        "configurations": f64_2, "starts": f64_2, "ends": f64_2, "seeds": f64_2, "targets": f64_2,
        "target": np.eye(4), "points": np.zeros((1, 3)), "goal": np.eye(4),
        "arm": 0, "chunks": 0, "chunk": 0, "threads": 1, "angle": 0.1, "axis": [1.0, 0.0, 0.0], "width": 0.03,
        "obstacles": [], "name": "x", "kind": "sphere", "params": [1.0], "object_in_tcp": [0.0] * 16,
        "mode_name": "fast", "link": "x", "text": "", "site": None,
        "arm_ik": instances["ArmIk"], "robot": instances["Robot"], "map": instances["ReachMap"], "other": instances["ReachMap"],
        "start_usable": 0, "goal_usable": 0, "settings": _core.HandoverSettings(),
        "ik_settings": None, "solver": "auto",
        "waypoints": f64_2, "velocity_limits": f64_1, "acceleration_limits": f64_1, "times": f64_1, "dt": 0.1, "s": f64_1,
        # Constructors and static methods.
        "max_error": 0.005, "gripper_max_error": 0.005, "acm_samples": 1, "acm_seed": 0, "meshes": {},
        "resolution": 0.1, "samples_per_arm": 1, "urdf_path": "x", "config_yaml": "", "config_origin": "",
        "origin": [0.0, 0.0, 0.0], "dims": [1, 1, 1], "arm_names": ["a", "b"], "filter": "",
        "counts": [np.zeros(1, np.uint32)] * 2, "manipulability": [np.zeros(1)] * 2,
        "directions": [np.zeros(1, np.uint64)] * 2, "rejected": [0, 0],
    }
    by_entry = {
        "ReachBuilder.__init__.seed": 0,
        "CollisionChecker._ik.settings": _core.CollisionFreeSettings(),
        "CollisionChecker._ik_batch.settings": _core.CollisionFreeSettings(),
        **{f"CollisionChecker.{m}.arm": "left" for m in ("_attach", "detach", "arm_self_collision", "_ik", "_ik_batch")},
        "ReachMap.from_arrays.seed": 0,
        "ArmIk.from_robot.arm": "left",
        "Robot.arm.name": "left",
        "evaluate_task.start": np.eye(4),
        "handover_candidates.start": np.eye(4),
        "plan_task.start": [0.0] * 16,
        "plan_task.goal": [0.0] * 16,
        "plan_task.settings": _core.PlannerSettings(),
        "plan_task.checker": instances["CollisionChecker"],
        "plan_task.left_ik": instances["ArmIk"],
        "plan_task.right_ik": instances["ArmIk"],
        "plan_task.reach_map": instances["ReachMap"],
        "plan_task.object_name": "object",
        "plan_task.object_shape": ("sphere", [0.05], None),
        "plan_task.usable": (0, 0),
        "grasp_set.arm": "left",
        "grasp_set.object_shape": ("sphere", [0.05], None),
        "resting_grasps.checker": instances["CollisionChecker"],
        "resting_grasps.object_name": "object",
        "resting_grasps.object_shape": ("sphere", [0.03], None),
        "resting_grasps.pose": np.eye(4).ravel().tolist(),
        "resting_grasps.arm": "left",
        "resting_grasps.settings": _core.PlannerSettings(),
        **{f"ReachMap.{m}.arm": "left" for m in ("rejected_samples", "counts", "manipulability", "directions", "reachable_voxels", "reachability_change", "query")},
    }
    return by_name, by_entry


def required(signature: str) -> list[str]:
    """The required parameters of a pyo3 ``__text_signature__``."""
    parameters = [p.strip() for p in signature.strip("()").split(",") if p.strip()]
    return [p for p in parameters if "=" not in p and not p.startswith(("$", "*"))]


def entry_points(instances: dict) -> list[tuple[str, object, list[str]]]:
    """Every callable of ``_core`` and its classes: (name, callable, required parameters)."""
    found = []
    for name, value in vars(_core).items():
        if callable(value) and not isinstance(value, type):
            found.append((name, value, required(value.__text_signature__)))
    found.append(("_testing.inject_panic", inject_panic, ["site"]))
    for owner, instance in instances.items():
        # The core's class itself, where the package subclasses it (CollisionChecker).
        cls = next(c for c in type(instance).__mro__ if c.__module__ == "twohands._core")
        if cls.__text_signature__:  # a class with a constructor
            found.append((f"{owner}.__init__", cls, required(cls.__text_signature__)))
        for member, descriptor in vars(cls).items():
            if member.startswith("__"):
                continue
            if isinstance(descriptor, staticmethod):
                target = getattr(cls, member)
                found.append((f"{owner}.{member}", target, required(target.__text_signature__)))
            elif inspect.ismethoddescriptor(descriptor):
                found.append((f"{owner}.{member}", getattr(instance, member), required(descriptor.__text_signature__)))
            elif inspect.isgetsetdescriptor(descriptor):
                found.append((f"{owner}.{member} (getter)", lambda i=instance, m=member: getattr(i, m), []))
    found.append(("CollisionChecker.mode (setter)", lambda: setattr(instances["CollisionChecker"], "mode", "fast"), []))
    return found


def test_every_entry_point_raises_a_panic_as_runtime_error(instances: dict) -> None:
    by_name, by_entry = arguments(instances)
    entries = entry_points(instances)
    assert len(entries) > 70, [name for name, _, _ in entries]
    unmapped, unknown = [], []
    for name, function, parameters in entries:
        missing = [p for p in parameters if f"{name}.{p}" not in by_entry and p not in by_name]
        if missing:
            unknown.append((name, missing))
            continue
        values = [by_entry.get(f"{name}.{p}", by_name.get(p)) for p in parameters]
        inject_panic("entry")
        try:
            function(*values)
        except RuntimeError as error:
            if "panic injected by a test at an entry point" not in str(error) or INTERNAL not in str(error):
                unmapped.append((name, repr(error)))
        except BaseException as error:  # noqa: BLE001 - pyo3's PanicException is a BaseException
            unmapped.append((name, repr(error)))
        else:
            unmapped.append((name, "returned: the panic never fired, so its body runs outside the boundary"))
        disarm()
    assert not unknown, f"entry points with parameters this test has no value for (add them to arguments()): {unknown}"
    assert not unmapped, f"entry points where a panic does not come out as a RuntimeError: {unmapped}"


def test_a_panic_with_the_gil_held_is_a_runtime_error(default_robot: twohands.Robot) -> None:
    checker = twohands.CollisionChecker(default_robot, twohands.Scene.default())
    q = checker.configuration(default_robot.arms["left"].home, default_robot.arms["right"].home)
    obstacles = checker.obstacle_names
    assert obstacles
    inject_panic("entry")
    with pytest.raises(RuntimeError, match="internal error in twohands-core .*panic injected by a test at an entry point"):
        checker.in_collision(q)
    # Spent: the checker and its reused workspace work as before.
    assert not checker.in_collision(q)
    inject_panic("entry")
    with pytest.raises(RuntimeError, match="at an entry point"):
        checker.set_obstacles([])
    assert checker.obstacle_names == obstacles  # the panic came first: the scene is unchanged


@pytest.mark.parametrize("call", ["check_batch", "check_motions", "fk_batch", "ik_batch", "reach"])
def test_a_panic_without_the_gil_is_a_runtime_error(default_robot: twohands.Robot, call: str) -> None:
    """Batches release the GIL; a panic there is caught before the GIL is taken back, and the
    objects stay usable (from this thread and from another)."""
    checker = twohands.CollisionChecker(default_robot)
    left = default_robot.arms["left"]
    q = np.repeat(checker.configuration(left.home, default_robot.arms["right"].home)[None], 20, axis=0)
    calls = {
        "check_batch": lambda: checker.check_batch(q, threads=2),
        "check_motions": lambda: checker.check_motions(q, q, threads=2),
        "fk_batch": lambda: left.fk_batch(q[:, :7], threads=2),
        "ik_batch": lambda: left.ik_batch(left.fk_batch(q[:, :7]), threads=2),
        "reach": lambda: twohands.ReachabilityMap.build(default_robot, twohands.reach.ReachSettings(0.1, 2_000, 0, self_collision=False), progress=False),
    }
    inject_panic("without_gil")
    with pytest.raises(RuntimeError, match="internal error in twohands-core .*panic injected by a test without the GIL"):
        calls[call]()
    first = calls[call]()
    result = []
    worker = threading.Thread(target=lambda: result.append(calls[call]()))
    worker.start()
    worker.join(timeout=60)
    assert result, "a second thread's call did not return"
    if call != "reach":
        np.testing.assert_array_equal(np.asarray(result[0][0] if isinstance(first, tuple) else result[0]), np.asarray(first[0] if isinstance(first, tuple) else first))


def test_inject_panic_names_its_sites() -> None:
    with pytest.raises(ValueError, match="site: expected 'entry', 'without_gil' or None, got 'anywhere'"):
        inject_panic("anywhere")
