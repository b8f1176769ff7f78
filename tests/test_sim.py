"""Plans executed in MuJoCo: the default plan delivers the bottle, and other plans either arrive or
say truthfully why not."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

import twohands
from twohands.plan import Plan
from twohands.sim import SimSettings, build_sim_model, run, simulate
from twohands.sim.model import GRIPPER, OBJECT, OBSTACLE
from twohands.sim.outcome import pose_errors
from twohands.sim.run import body_pose

from sim_plans import planned

# Not importorskip: importing mujoco at collection would fix its GL backend before the render tests detect one.
pytestmark = pytest.mark.skipif(importlib.util.find_spec("mujoco") is None, reason="needs the sim extra (mujoco)")
#: The plans whose report is checked for its truth run at a coarser step (a quicker test; at 4 ms the
#: default plan's bottle is placed 1 cm off, docs/simulation.md): the report must be true at any step.
COARSE = SimSettings(timestep=0.004)

#: Plan-suite tasks of every strategy and several shapes (tests/test_plan_suite.py builds them).
SUITE = ["bottle_right_to_left", "bottle_single_left", "bottle_single_right", "capsule_single_left", "can_single_right_to_cart"]


@pytest.fixture(scope="module")
def default_result(default_plan: Plan):
    return simulate(default_plan)


def test_the_default_plan_delivers_the_bottle_upright(default_plan: Plan, default_result) -> None:
    result = default_result
    assert result.arrived, result.reason
    assert result.position_error < 0.02 and result.angle_error_deg < 10.0, result.reason
    assert result.upright and result.upright_error_deg < 10.0
    # Carried by friction: the bottle is off its start while held, and never far from its place in the hand.
    assert result.max_slip < SimSettings().verdict.slip_tolerance
    assert not result.events, result.events
    assert not result.unexpected_contacts, result.unexpected_contacts
    assert result.max_tracking_error < 0.05 and result.real_time_factor > 0


def test_the_model_has_a_free_object_servos_on_every_joint_and_no_weld(default_plan: Plan) -> None:
    sim = build_sim_model(default_plan)
    model = sim.model
    assert model.neq == 0, "the object must be carried by contact, not welded"
    assert model.nu == len(default_plan.trajectory.joint_names)
    assert model.jnt_type[model.body_jntadr[sim.object_body]] == 0  # mjJNT_FREE
    assert model.body_mass[sim.object_body] == pytest.approx(SimSettings().object.mass)
    assert "<mujoco" in sim.xml and "bottle" in sim.xml
    kinds = set(sim.geom_kind.tolist())
    assert {OBJECT, OBSTACLE, GRIPPER} <= kinds


def test_an_open_hand_does_not_carry_the_bottle_and_the_report_says_so(default_plan: Plan) -> None:
    """Fingers that never close: the bottle stays behind, and the verdict says it did not arrive and why."""
    trajectory = default_plan.trajectory
    positions = np.asarray(trajectory.position)
    settings = COARSE.model_copy(update={"actuators": COARSE.actuators.model_copy(update={"squeeze": 0.0})})
    sim = build_sim_model(default_plan, settings)
    for columns in sim.finger_columns.values():
        positions[:, columns] = positions[0, columns]
    sabotaged = default_plan.model_copy(update={"trajectory": trajectory.model_copy(update={"position": positions.tolist()})})
    result = run(sabotaged, sim, settings)
    assert not result.arrived
    assert "did not arrive" in result.reason and "position error" in result.reason
    assert any(event.kind in ("dropped", "slipped") for event in result.events), result.events
    # The truth of it: the bottle is far from the goal, near where it started (or fallen beside it).
    assert result.position_error > 0.2
    start = np.asarray(default_plan.task.start.position)
    assert np.linalg.norm(result.final_pose[:2, 3] - start[:2]) < 0.3


@pytest.mark.parametrize("name", SUITE)
def test_suite_plans_arrive_or_say_truthfully_why_not(default_robot: twohands.Robot, default_map: twohands.ReachabilityMap, name: str) -> None:
    import mujoco

    plan = planned(name, default_robot, default_map)
    assert plan.trajectory is not None, f"{name}: {plan.reason}"
    sim = build_sim_model(plan, COARSE)
    result = run(plan, sim, COARSE, frame_rate=1.0)
    print(f"\n{name}: {result.reason}; slip {result.max_slip * 100:.1f} cm, tracking {result.max_tracking_error:.4f} rad, contacts {result.unexpected_contacts}")
    # The pose it reports is the simulation's last state, and its errors are those of that pose.
    data = mujoco.MjData(sim.model)
    data.qpos[:] = result.recording.qpos[-1]
    mujoco.mj_kinematics(sim.model, data)
    np.testing.assert_allclose(body_pose(data, sim.object_body), result.final_pose, atol=1e-9)
    errors = pose_errors(result.final_pose, plan.task.goal.matrix(), sim.object_shape)
    assert errors == pytest.approx((result.position_error, result.angle_error_deg, result.upright_error_deg))
    verdict = SimSettings().verdict
    within = result.position_error <= verdict.position_tolerance and result.angle_error_deg <= verdict.angle_tolerance_deg and result.upright
    assert result.arrived == within, result.reason
    if not result.arrived:
        assert "did not arrive" in result.reason
        if result.position_error > verdict.position_tolerance:
            assert f"{result.position_error * 100:.1f} cm" in result.reason
    for event in result.events:
        # An event names a time within the run.
        assert plan.trajectory.time[0] <= event.t <= plan.trajectory.time[-1] + SimSettings().settle_time
    for contact in result.unexpected_contacts:
        assert contact.steps >= 1 and contact.t_first <= contact.t_last


def _turn(axis: int, degrees: float) -> np.ndarray:
    c, s = np.cos(np.radians(degrees)), np.sin(np.radians(degrees))
    i, j = [k for k in range(3) if k != axis]
    pose = np.eye(4)
    pose[i, i], pose[i, j], pose[j, i], pose[j, j] = c, -s, s, c
    return pose


@pytest.mark.parametrize(
    ("shape", "pose", "angle", "axis"),
    [
        ({"type": "cylinder"}, _turn(2, 70.0), 0.0, 0.0),  # a turn about its own axis is no error
        ({"type": "cylinder"}, _turn(0, 30.0), 30.0, 30.0),
        ({"type": "sphere"}, _turn(0, 50.0), 0.0, 0.0),
        ({"type": "box"}, _turn(2, 180.0), 0.0, 0.0),  # a box's half turn gives the same pose
        ({"type": "box"}, _turn(2, 30.0), 30.0, 0.0),
        ({"type": "mesh"}, _turn(2, 180.0), 180.0, 0.0),
    ],
)
def test_pose_errors_count_only_what_the_shape_tells_apart(shape: dict, pose: np.ndarray, angle: float, axis: float) -> None:
    goal = np.eye(4)
    goal[:3, 3] = (0.1, 0.2, 0.3)
    pose = pose.copy()
    pose[:3, 3] = (0.1, 0.2, 0.33)
    position, angle_error, axis_error = pose_errors(pose, goal, shape)
    assert position == pytest.approx(0.03)
    assert angle_error == pytest.approx(angle, abs=1e-6) and axis_error == pytest.approx(axis, abs=1e-6)


def test_the_urdf_import_finds_relative_meshes_and_converts_formats_mujoco_cannot_read(tmp_path) -> None:
    """Mesh paths relative to the URDF resolve as the core resolves them; a PLY goes through trimesh."""
    import mujoco
    import trimesh

    from twohands.sim.model import mujoco_urdf

    from mesh_robots import box_mesh, mesh_geometry, two_arm_urdf, write_mesh, write_robot

    (tmp_path / "meshes").mkdir()
    write_mesh(tmp_path / "meshes" / "upper.stl", *box_mesh((0.3, 0.05, 0.05)))
    trimesh.Trimesh(*box_mesh((0.2, 0.3, 0.5))).export(tmp_path / "meshes" / "torso.ply")
    upper = mesh_geometry(Path("meshes/upper.stl"))
    robot = write_robot(tmp_path, two_arm_urdf(mesh_geometry(Path("meshes/torso.ply")), upper, upper))
    model = mujoco.MjSpec.from_string(mujoco_urdf(robot)).compile()
    assert model.nmesh == 2, model.nmesh
    extents = sorted(np.ptp(model.mesh_vert[model.mesh_vertadr[m] : model.mesh_vertadr[m] + model.mesh_vertnum[m]], axis=0).max() for m in range(model.nmesh))
    assert extents == pytest.approx([0.3, 0.5])
