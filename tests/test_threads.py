"""Results do not depend on the thread count (docs/architecture.md, "Threads").

The reachability map's builder, the collision checker's ``ik_batch`` and a plan (on that map) run on rayon's global
pool, whose size is fixed when a process first uses it (``RAYON_NUM_THREADS``). So each count runs
in a child process: 1, 2 and 5 threads and the default (all cores), and the results must be equal
bit for bit. (``Arm.ik_batch`` and the batches that take ``threads`` are compared in-process, in
test_ik.py, test_kinematics_oracle.py and test_collision.py.)
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

CHILD = """
import os
import sys
import numpy as np
import twohands
from twohands.reach import ReachabilityMap, ReachSettings

robot = twohands.Robot.default()
out = {}
# The default map's filter (self-collisions left out) runs the collision checker in every task.
reach_map = ReachabilityMap.build(robot, ReachSettings(resolution=0.05, samples=20_000, seed=4), progress=False)
for arm in ("left", "right"):
    out[f"counts_{arm}"] = reach_map.counts(arm)
    out[f"manipulability_{arm}"] = reach_map.manipulability(arm)
    out[f"directions_{arm}"] = reach_map.directions(arm)
    out[f"rejected_{arm}"] = np.array(reach_map.rejected_samples(arm))
checker = twohands.CollisionChecker(robot, twohands.Scene.default())
left = robot.arms["left"]
targets = left.fk_batch(left.random_configurations(120, seed=21))
for solver in ("analytic", "numeric"):
    solutions, success = checker.ik_batch("left", targets, solver=solver)
    out[f"ik_{solver}"], out[f"ik_{solver}_success"] = solutions, success
# A plan with that map (the planner itself is sequential; the map and the checker are not).
plan = twohands.plan_task(twohands.Scene.default(), robot=robot, checker=checker, reach_map=reach_map)
out["plan_strategy"] = np.array(plan.strategy)
out["plan_positions"] = plan.trajectory.positions() if plan.trajectory is not None else np.zeros((0, 0))
# The process's threads (Linux), to show that the pool had the size asked for.
out["process_threads"] = np.array(len(os.listdir("/proc/self/task")) if os.path.isdir("/proc/self/task") else -1)
np.savez(sys.argv[1], **out)
"""

COUNTS = ["1", "2", "5", None]  # None: the default, all cores


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict:
    directory = tmp_path_factory.mktemp("threads")
    found = {}
    for count in COUNTS:
        env = dict(os.environ)
        env.pop("RAYON_NUM_THREADS", None)
        if count is not None:
            env["RAYON_NUM_THREADS"] = count
        path = directory / f"run-{count or 'default'}.npz"
        result = subprocess.run([sys.executable, "-c", CHILD, str(path)], env=env, capture_output=True, text=True, timeout=300, check=False)
        assert result.returncode == 0, result.stderr
        with np.load(path) as stored:
            found[count] = {key: stored[key] for key in stored.files}
    return found


def assert_same(runs: dict, prefix: str) -> None:
    reference = runs["1"]
    keys = [key for key in reference if key.startswith(prefix)]
    assert keys, prefix
    for count, run in runs.items():
        for key in keys:
            np.testing.assert_array_equal(run[key], reference[key], err_msg=f"{key}: RAYON_NUM_THREADS={count} differs from 1 thread")


def test_reach_map_does_not_depend_on_the_thread_count(runs: dict) -> None:
    assert runs["1"]["counts_left"].sum() > 0 and runs["1"]["rejected_left"] > 0  # the filter took part
    for prefix in ("counts", "manipulability", "directions", "rejected"):
        assert_same(runs, prefix)


def test_collision_free_ik_batch_does_not_depend_on_the_thread_count(runs: dict) -> None:
    for solver in ("analytic", "numeric"):
        assert 20 < runs["1"][f"ik_{solver}_success"].sum() < 120
    assert_same(runs, "ik_")


def test_plan_does_not_depend_on_the_thread_count(runs: dict) -> None:
    assert str(runs["1"]["plan_strategy"]) != "infeasible"
    assert_same(runs, "plan_")


def test_children_ran_with_their_thread_counts(runs: dict) -> None:
    """RAYON_NUM_THREADS set the pool's size in the children, else the tests above would compare
    one thread count with itself: 5 workers are 4 threads more than 1."""
    threads = {count: int(run["process_threads"]) for count, run in runs.items()}
    if threads["1"] < 0:
        pytest.skip("no /proc/self/task to count threads")
    assert threads["5"] - threads["1"] == 4, threads
