"""Closed meshes are solids in every mode: a body entirely inside a mesh link or a mesh obstacle
collides with it, as it would with the same shape given as a primitive. Open meshes stay surfaces
(docs/collision.md)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import twohands
from twohands.scene import Obstacle

from mesh_robots import box_mesh, mesh_geometry, two_arm_urdf, write_mesh, write_robot

PALM = (0.6, 0.6, 0.06)
HAND = (0.06, 0.06, 0.06)
HAND_AT = 0.25  # m beyond the wrist joint: the hand's box is clear of the upper arm


def hand(geometry: str) -> str:
    return f'<origin xyz="{HAND_AT} 0 0"/><geometry>{geometry}</geometry>'


def obstacle(name: str, shape: dict, matrix: np.ndarray) -> Obstacle:
    w = np.sqrt(max(1e-12, 1 + np.trace(matrix[:3, :3]))) / 2
    r = matrix[:3, :3]
    quaternion = [(r[2, 1] - r[1, 2]) / (4 * w), (r[0, 2] - r[2, 0]) / (4 * w), (r[1, 0] - r[0, 1]) / (4 * w), w]
    return Obstacle.model_validate({"name": name, "shape": shape, "pose": {"position": matrix[:3, 3].tolist(), "orientation": quaternion}})


@pytest.fixture(scope="module")
def meshes(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("solid")
    vertices, faces = box_mesh((0.1, 0.1, 0.1))
    return {
        "palm": write_mesh(folder / "palm.stl", *box_mesh(PALM)),
        "cube": write_mesh(folder / "cube.stl", vertices, faces),
        "torso": write_mesh(folder / "torso.stl", *box_mesh((0.3, 0.6, 0.5))),
        "folder": folder,
    }


@pytest.fixture(scope="module")
def robot(meshes) -> twohands.Robot:
    """The left hand is the 0.6 x 0.6 x 0.06 m palm as an STL box, the right a 6 cm box."""
    urdf = two_arm_urdf('<box size="0.3 0.6 0.5"/>', '<box size="0.3 0.04 0.04"/>', '<box size="0.3 0.04 0.04"/>', hand(mesh_geometry(meshes["palm"])), hand(f'<box size="{HAND[0]} {HAND[1]} {HAND[2]}"/>'))
    return write_robot(meshes["folder"], urdf, "solid_hands")


@pytest.fixture(scope="module")
def checker(robot: twohands.Robot):
    """One checker for the tests of `robot`, which set their own obstacles and held objects.
    Covering the 0.6 m palm at the default 5 mm takes minutes; 3 cm keeps the spheres conservative
    (what these tests need) and fast to fit."""
    checker = twohands.CollisionChecker(robot, acm_samples=2000, use_cache=False, max_error=0.03, gripper_max_error=0.03)
    yield checker
    checker.detach("right")


def free_configuration(checker, seed: int) -> np.ndarray:
    robot = checker.robot
    q = np.hstack([robot.arms[side].random_configurations(500, seed=seed + k) for k, side in enumerate(("left", "right"))])
    free = q[~checker.check_batch(q, "fast")]
    assert len(free) > 0
    return free[0]


def link_pose(robot: twohands.Robot, q: np.ndarray, link: str) -> np.ndarray:
    split = robot.arms["left"].dof
    return robot.link_poses(robot.full_configuration(q[:split], q[split:]))[link]


@pytest.mark.parametrize("mode", ["fast", "exact"])
def test_ball_inside_a_mesh_link(robot: twohands.Robot, checker, mode: str) -> None:
    """A 2 cm ball inside the palm (an STL box): a contact in both modes, at distance 0."""
    checker.detach("right")
    checker.set_obstacles([])
    q = free_configuration(checker, 1)
    palm = link_pose(robot, q, "left_link3") @ np.array([[1, 0, 0, HAND_AT + 0.1], [0, 1, 0, -0.15], [0, 0, 1, 0.005], [0, 0, 0, 1.0]])
    checker.set_obstacles([obstacle("ball", {"type": "sphere", "radius": 0.01}, palm)])
    assert checker.in_collision(q, mode)
    assert checker.check_batch(q[None], mode)[0]
    assert ("left_link3", "ball") in checker.collisions(q, mode)
    assert checker.min_distance(q)[0] == 0.0


@pytest.mark.parametrize("mode", ["fast", "exact"])
def test_link_and_held_object_inside_a_mesh_obstacle(robot: twohands.Robot, checker, meshes, mode: str) -> None:
    """The right hand (a 6 cm box) inside a 10 cm STL cube; then, the hand elsewhere, a 2 cm ball
    held 30 cm beyond the TCP inside the cube."""
    checker.detach("right")
    checker.set_obstacles([])
    q = free_configuration(checker, 2)
    around_hand = link_pose(robot, q, "right_link3") @ np.array([[1, 0, 0, HAND_AT], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])
    cube = {"type": "mesh", "path": str(meshes["cube"])}
    checker.set_obstacles([obstacle("cube", cube, around_hand)])
    assert checker.in_collision(q, mode)
    assert ("right_link3", "cube") in checker.collisions(q, mode)
    assert checker.check_motion(q, q + 1e-3, 0.02, mode)

    offset = np.eye(4)
    offset[0, 3] = 0.3
    beyond = robot.arms["right"].fk(q[robot.arms["left"].dof :]) @ offset
    checker.set_obstacles([obstacle("cube", cube, beyond)])
    assert not checker.in_collision(q, mode)
    checker.attach("right", {"type": "sphere", "radius": 0.01}, offset, name="ball")
    assert checker.in_collision(q, mode)
    assert checker.min_distance(q)[0] == 0.0


def test_open_mesh_is_a_surface(robot: twohands.Robot, checker, meshes) -> None:
    """The cube without one face: a ball inside it is free (exact mode), as documented."""
    vertices, faces = box_mesh((0.1, 0.1, 0.1))
    normals = np.cross(vertices[faces[:, 1]] - vertices[faces[:, 0]], vertices[faces[:, 2]] - vertices[faces[:, 0]])
    top = normals[:, 2] > 0.5 * np.linalg.norm(normals, axis=1)
    open_path = meshes["folder"] / "open_cube.stl"
    open_path.write_bytes(__import__("trimesh").Trimesh(vertices, faces[~top], process=False).export(file_type="stl"))
    checker.detach("right")
    checker.set_obstacles([])
    q = free_configuration(checker, 3)
    offset = np.eye(4)
    offset[0, 3] = 0.3
    beyond = robot.arms["right"].fk(q[robot.arms["left"].dof :]) @ offset
    checker.attach("right", {"type": "sphere", "radius": 0.01}, offset, name="ball")
    checker.set_obstacles([obstacle("cube", {"type": "mesh", "path": str(open_path)}, beyond)])
    assert not checker.in_collision(q, "exact")
    checker.set_obstacles([obstacle("cube", {"type": "mesh", "path": str(meshes["cube"])}, beyond)])
    assert checker.in_collision(q, "exact")


def test_mesh_boxes_agree_with_primitive_boxes(meshes) -> None:
    """The torso, the palm and an obstacle as STL boxes, against the same boxes as primitives,
    with small balls about where the palm sweeps: the same verdicts, in both modes, on every
    configuration not within 1e-4 m of contact."""
    folder = meshes["folder"]
    thick = write_mesh(folder / "thick_palm.stl", *box_mesh((0.3, 0.3, 0.15)))
    as_mesh = two_arm_urdf(mesh_geometry(meshes["torso"]), '<box size="0.3 0.04 0.04"/>', '<box size="0.3 0.04 0.04"/>', hand(mesh_geometry(thick)), hand(mesh_geometry(meshes["cube"])))
    as_box = two_arm_urdf('<box size="0.3 0.6 0.5"/>', '<box size="0.3 0.04 0.04"/>', '<box size="0.3 0.04 0.04"/>', hand('<box size="0.3 0.3 0.15"/>'), hand('<box size="0.1 0.1 0.1"/>'))
    # Coarse covers (3 cm): the verdicts compared are exact ones and fast mode's conservatism; the
    # default budgets take minutes to cover the mesh boxes.
    a = twohands.CollisionChecker(write_robot(folder, as_mesh, "as_mesh"), acm_samples=2000, use_cache=False, max_error=0.03, gripper_max_error=0.03)
    b = twohands.CollisionChecker(write_robot(folder, as_box, "as_box"), acm_samples=2000, use_cache=False, max_error=0.03, gripper_max_error=0.03)
    rng = np.random.default_rng(0)
    balls = [obstacle(f"ball{k}", {"type": "sphere", "radius": 0.02}, np.block([[np.eye(3), rng.uniform([0.2, -0.5, 0.3], [0.7, 0.5, 1.0])[:, None]], [np.zeros((1, 3)), np.ones((1, 1))]])) for k in range(12)]
    pose = np.eye(4)
    pose[:3, 3] = (0.5, 0.0, 0.7)
    a.set_obstacles(balls + [obstacle("block", {"type": "mesh", "path": str(meshes["torso"])}, pose)])
    b.set_obstacles(balls + [obstacle("block", {"type": "box", "size": [0.3, 0.6, 0.5]}, pose)])
    robot = a.robot
    q = np.hstack([robot.arms[side].random_configurations(3000, seed=31 + k) for k, side in enumerate(("left", "right"))])
    exact = b.check_batch(q, "exact")
    near = np.array([b.min_distance(row)[0] < 1e-4 for row in q])
    assert exact.sum() > 300
    for mode in ("fast", "exact"):
        flags = a.check_batch(q, mode)
        assert not np.any(exact & ~flags), f"{mode}: mesh boxes missed {np.sum(exact & ~flags)} contacts of primitive boxes"
        if mode == "exact":
            assert not np.any(flags & ~exact & ~near)
