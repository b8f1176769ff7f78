"""Every shipped real robot (Baxter, PR2) plans the tasks of tests/robot_tasks.py end to end, and
every plan it returns passes the Pinocchio + coal oracle (tests/plan_oracle.py): collisions at
dense states with the URDF's meshes, the finger joints as planned (mimic joints following the
URDF's rule), limits, and the object's pose through every hold. The default robot's own suite is
tests/test_plan_suite.py."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import pytest
from robot_tasks import robot_scene, robot_tasks

import twohands
from twohands.plan import Plan
from twohands.planner import plan_task
from twohands.scene import Scene

from conftest import SHIPPED_ROBOTS
from plan_oracle import inspect_plan

#: The registry's robots other than the default, whose suite is test_plan_suite.py.
REAL_ROBOTS = [name for name in SHIPPED_ROBOTS if name != twohands.robot.DEFAULT_ROBOT]
#: What the issue asks of each robot: at least this many of its 12 tasks planned (and each plan
#: passing the oracle).
REQUIRED_PLANS = 10
#: The maps of these tests: a quarter of the default samples, which builds PR2's in about 20 s
#: instead of 80 on a fresh cache (CI), with the same reachable region at the task poses.
REACH_SETTINGS = twohands.ReachSettings(samples=1_000_000)


@dataclass
class Planned:
    scene: Scene
    plan: Plan
    seconds: float


@pytest.fixture(scope="session")
def robot_plans(shipped_robots: dict[str, twohands.Robot]) -> dict[str, dict[str, Planned]]:
    """Each real robot's tasks, planned once per session (maps of REACH_SETTINGS, cached)."""
    plans: dict[str, dict[str, Planned]] = {}
    for name in REAL_ROBOTS:
        robot = shipped_robots[name]
        reach_map = twohands.ReachabilityMap.for_robot(robot, REACH_SETTINGS, progress=False)
        plans[name] = {}
        for task, data in robot_tasks(name):
            scene = robot_scene(name, data)
            begin = time.perf_counter()
            plan = plan_task(scene, robot=robot, reach_map=reach_map)
            plans[name][task] = Planned(scene, plan, time.perf_counter() - begin)
    return plans


def test_every_robot_has_twelve_varied_tasks() -> None:
    for name in REAL_ROBOTS:
        tasks = robot_tasks(name)
        assert len(tasks) == 12
        poses = {(tuple(scene["start"]["position"]), tuple(scene["goal"]["position"]), tuple(scene["start"]["orientation"])) for _, scene in tasks}
        assert len(poses) == 12, f"{name}: two tasks are the same"
        for task, scene in tasks:
            for end in ("start", "goal"):
                assert _support_under(scene, scene[end]["position"]), f"{name} {task}: the box's {end} {scene[end]['position']} stands on no table"


def _support_under(scene: dict, position: list[float]) -> bool:
    """Whether a box obstacle's top face lies under ``position`` (the box's centre), at the box's
    bottom: the object stands on it, not over its edge or in the air."""
    height = scene["object"]["shape"]["size"][2]
    for obstacle in scene["obstacles"]:
        size, centre = obstacle["shape"]["size"], obstacle["pose"]["position"]
        inside = all(abs(position[k] - centre[k]) <= size[k] / 2 for k in (0, 1))
        if inside and abs(position[2] - height / 2 - (centre[2] + size[2] / 2)) < 1e-6:
            return True
    return False


@pytest.mark.parametrize("name", REAL_ROBOTS)
def test_every_plan_a_robot_returns_passes_the_oracle(robot_plans: dict, shipped_robots: dict[str, twohands.Robot], name: str) -> None:
    checked = 0
    for task, planned in robot_plans[name].items():
        if planned.plan.trajectory is None:
            assert planned.plan.strategy == "infeasible" and planned.plan.reason, f"{name} {task}: no trajectory and no reason"
            continue
        check = inspect_plan(planned.plan, planned.scene, shipped_robots[name])
        assert not check.violations, f"{name} {task} ({planned.plan.strategy}): " + "\n".join(check.violations)
        checked += 1
    assert checked > 0, f"{name}: no task planned"


@pytest.mark.parametrize("name", REAL_ROBOTS)
def test_a_robot_plans_at_least_ten_of_its_tasks(robot_plans: dict, name: str) -> None:
    planned = {task: p for task, p in robot_plans[name].items() if p.plan.trajectory is not None}
    failed = {task: p.plan.reason for task, p in robot_plans[name].items() if task not in planned}
    summary = ", ".join(f"{task} {p.plan.strategy} {p.seconds:.1f} s" for task, p in robot_plans[name].items())
    print(f"\n{name}: {len(planned)} of 12 planned: {summary}")
    assert len(planned) >= REQUIRED_PLANS, f"{name}: {len(planned)} of 12 planned; failed: {failed}"


@pytest.mark.parametrize("name", REAL_ROBOTS)
def test_both_strategies_plan_on_every_robot(robot_plans: dict, name: str) -> None:
    """Each robot hands over in both directions and moves with one arm, at least once each."""
    strategies = {p.plan.strategy for p in robot_plans[name].values()}
    assert {"single_left", "single_right"} <= strategies, f"{name}: {strategies}"
    assert strategies & {"handover_left_to_right", "handover_right_to_left"}, f"{name}: {strategies}"


def _first_handover(robot_plans: dict, name: str) -> Planned:
    return next(p for p in robot_plans[name].values() if p.plan.strategy.startswith("handover"))


@pytest.mark.parametrize("name", REAL_ROBOTS)
def test_the_viewer_carries_the_object_from_the_start_to_the_goal(robot_plans: dict, shipped_robots: dict[str, twohands.Robot], name: str) -> None:
    """The viewer's timeline places the object through each hold in the hold's tcp_link frame (PR2's
    is a tip link with a tcp_offset): at the start when the first hold begins, at the goal when the
    last one ends."""
    from twohands.viz.timeline import PlanTimeline

    plan = _first_handover(robot_plans, name).plan
    timeline = PlanTimeline(plan, shipped_robots[name])
    first, last = min(plan.holds, key=lambda h: h.t_start), max(plan.holds, key=lambda h: h.t_end)
    start, goal = plan.task.start.matrix(), plan.task.goal.matrix()
    np.testing.assert_allclose(timeline._held_pose(first, first.t_start)[:3, 3], start[:3, 3], atol=1e-3)
    np.testing.assert_allclose(timeline._held_pose(last, last.t_end)[:3, 3], goal[:3, 3], atol=1e-3)
    # During the exchange both hands hold it where the other does.
    t = max(first.t_start, last.t_start) + 1e-6
    np.testing.assert_allclose(timeline._held_pose(first, t), timeline._held_pose(last, t), atol=2e-3)


@pytest.mark.parametrize("name", REAL_ROBOTS)
def test_the_simulation_model_drives_the_mimic_fingers(robot_plans: dict, shipped_robots: dict[str, twohands.Robot], name: str) -> None:
    """The MuJoCo model builds from the robot's URDF, with each mimic finger joint tied to the
    actuated one by the URDF's rule (an equality constraint), and only the actuated ones servoed."""
    pytest.importorskip("mujoco")
    from xml.etree import ElementTree

    import mujoco

    from twohands.sim import build_sim_model

    robot = shipped_robots[name]
    sim = build_sim_model(_first_handover(robot_plans, name).plan, robot=robot)
    model = sim.model
    mimics = {
        joint.get("name"): (joint.find("mimic").get("joint"), float(joint.find("mimic").get("multiplier", 1)), float(joint.find("mimic").get("offset", 0)))
        for joint in ElementTree.parse(robot.urdf_path).getroot().findall("joint")
        if joint.find("mimic") is not None
    }
    fingers = {name for arm in robot.arms.values() for name in arm.finger_joints}
    tied = {
        mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, model.eq_obj1id[i]): (mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, model.eq_obj2id[i]), model.eq_data[i][:2])
        for i in range(model.neq)
        if model.eq_type[i] == mujoco.mjtEq.mjEQ_JOINT
    }
    following = [joint for joint, (leader, _, _) in mimics.items() if leader in fingers]
    assert following, f"{name}: its fingers have mimic joints"
    for joint in following:
        leader, multiplier, offset = mimics[joint]
        assert joint in tied and tied[joint][0] == leader, f"{name}: {joint} is not tied to {leader}"
        np.testing.assert_allclose(tied[joint][1], [offset, multiplier], atol=1e-12)
    servoed = {model.actuator(i).name.removesuffix("_servo") for i in range(model.nu)}
    assert fingers <= servoed and not servoed & set(following)


@pytest.mark.parametrize("name", REAL_ROBOTS)
def test_the_simulation_model_places_every_link_where_the_planner_does(robot_plans: dict, shipped_robots: dict[str, twohands.Robot], name: str) -> None:
    """At the plan's first state, every link of the MuJoCo model stands where the planner's
    kinematics put it: joints outside the plan (PR2's torso lift and head) are fixed at the robot
    config's values, not left at zero, and mimic joints follow their rule."""
    pytest.importorskip("mujoco")
    import mujoco

    from twohands.sim import build_sim_model
    from twohands.sim.model import set_joints

    robot = shipped_robots[name]
    plan = _first_handover(robot_plans, name).plan
    sim = build_sim_model(plan, robot=robot)
    data = mujoco.MjData(sim.model)
    set_joints(sim, data, plan.trajectory.at(plan.trajectory.time[0]))
    mujoco.mj_kinematics(sim.model, data)
    mujoco.mj_forward(sim.model, data)
    q = robot.full_configuration()
    names = list(robot.joint_names)
    q[[names.index(joint) for joint in plan.trajectory.joint_names]] = plan.trajectory.at(plan.trajectory.time[0])
    checked = 0
    for link, pose in robot.link_poses(q).items():
        body = mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_BODY, link)
        if body < 0:
            continue
        np.testing.assert_allclose(data.xpos[body], pose[:3, 3], atol=1e-5, err_msg=f"{name}: link {link}")
        np.testing.assert_allclose(data.xmat[body].reshape(3, 3), pose[:3, :3], atol=1e-5, err_msg=f"{name}: link {link}")
        checked += 1
    assert checked > 20, f"{name}: {checked} links compared"


#: The tasks of each robot executed in MuJoCo per test run (a few seconds each): a handover each
#: way and a one-arm move on each table. All 12 of each robot arrive (docs/benchmarks.md).
SIMULATED_TASKS = ("handover_0", "handover_back_0", "table_0", "side_table_0")


@pytest.mark.parametrize("name", REAL_ROBOTS)
def test_plans_deliver_the_object_in_the_simulation(robot_plans: dict, shipped_robots: dict[str, twohands.Robot], name: str) -> None:
    """A real robot's plans, executed in MuJoCo (servos, the fingers squeezing, the box a free
    body), bring the box to the goal: Baxter's pads closed to the box's width and the arms keeping
    clear of the box and the holding fingers, PR2's torso at its config height and its revolute
    jaws opening."""
    pytest.importorskip("mujoco")
    from twohands.sim import simulate

    for task in SIMULATED_TASKS:
        plan = robot_plans[name][task].plan
        assert plan.feasible, f"{name} {task}: {plan.reason}"
        result = simulate(plan, robot=shipped_robots[name])
        assert result.arrived, f"{name} {task}: {result.reason}; contacts {result.unexpected_contacts[:3]}"
