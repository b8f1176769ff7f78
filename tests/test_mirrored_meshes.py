"""URDFs whose meshes carry a negative scale (a mirrored mesh, as real dual-arm URDFs give the
right arm the left arm's meshes): they load, and keep their true shape everywhere. References: the
same mesh mirrored in the file, coal (through Pinocchio), and Pinocchio's FK."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml

import twohands
from twohands.scene import Obstacle

from conftest import example_robot_data_dir
from mesh_robots import CoalContacts, mesh_geometry, mirrored, moving_links, two_arm_urdf, wedge_mesh, write_mesh, write_robot

SAMPLES = 3000


@pytest.fixture(scope="module")
def mirrored_pair(tmp_path_factory: pytest.TempPathFactory) -> tuple[twohands.Robot, twohands.Robot, Path, Path]:
    """The same robot twice: with wedges at scale (1, -1, 1) (the torso's at (-1, 1, 1)), and with
    the mirrored wedges written out in their own files."""
    folder = tmp_path_factory.mktemp("mirrored")
    arm = wedge_mesh(0.3, 0.12, 0.06)
    torso = wedge_mesh(0.25, 0.3, 0.5)
    arm_file = write_mesh(folder / "arm.stl", *arm)
    torso_file = write_mesh(folder / "torso.stl", *torso)
    arm_mirror = write_mesh(folder / "arm_mirror.stl", *mirrored(*arm, axis=1))
    torso_mirror = write_mesh(folder / "torso_mirror.stl", *mirrored(*torso, axis=0))
    scaled = two_arm_urdf(mesh_geometry(torso_file, (-1, 1, 1)), mesh_geometry(arm_file, (1, -1, 1)), mesh_geometry(arm_file, (1, -1, 1)))
    explicit = two_arm_urdf(mesh_geometry(torso_mirror), mesh_geometry(arm_mirror), mesh_geometry(arm_mirror))
    a, b = folder / "scaled", folder / "explicit"
    a.mkdir()
    b.mkdir()
    return write_robot(a, scaled), write_robot(b, explicit), arm_file, arm_mirror


def test_zero_and_non_finite_scales_are_errors(tmp_path: Path) -> None:
    mesh = write_mesh(tmp_path / "arm.stl", *wedge_mesh(0.3, 0.12, 0.06))
    for scale, shown in (((1, 0, 1), "mesh scale y: must be nonzero and finite, got 0"), ((1, 1, float("nan")), "mesh scale z: must be nonzero and finite, got NaN")):
        urdf = two_arm_urdf('<box size="0.1 0.1 0.1"/>', mesh_geometry(mesh, scale), '<box size="0.1 0.1 0.1"/>')
        with pytest.raises(twohands.UrdfError, match="left_link2") as error:
            write_robot(tmp_path, urdf)
        assert shown in str(error.value)


def test_scene_mesh_scale_must_be_nonzero() -> None:
    with pytest.raises(ValueError, match="nonzero"):
        Obstacle.model_validate({"name": "m", "shape": {"type": "mesh", "path": "x.stl", "scale": [1, 0, 1]}, "pose": {"position": [0, 0, 0]}})


def test_mirrored_mesh_has_its_true_shape(mirrored_pair) -> None:
    """Checks, distances and sphere covers of the scaled robot equal those of the explicit one, in
    both modes, with a mesh obstacle mirrored by its scene scale as well."""
    scaled, explicit, arm_file, arm_mirror = mirrored_pair
    pose = {"position": [0.35, 0.0, 0.75]}
    in_scene = Obstacle.model_validate({"name": "wedge", "shape": {"type": "mesh", "path": str(arm_file), "scale": [1, -1, 1]}, "pose": pose})
    written = Obstacle.model_validate({"name": "wedge", "shape": {"type": "mesh", "path": str(arm_mirror)}, "pose": pose})
    a = twohands.CollisionChecker(scaled, acm_samples=2000, use_cache=False)
    b = twohands.CollisionChecker(explicit, acm_samples=2000, use_cache=False)
    a.set_obstacles([in_scene])
    b.set_obstacles([written])
    assert a.allowed_pairs() == b.allowed_pairs()
    q = np.hstack([scaled.arms[side].random_configurations(SAMPLES, seed=5 + k) for k, side in enumerate(("left", "right"))])
    for mode in ("fast", "exact"):
        flags = a.check_batch(q, mode)
        np.testing.assert_array_equal(flags, b.check_batch(q, mode))
        assert 0.1 < flags.mean() < 0.9, f"{mode}: {flags.mean():.2f} of the samples collide; the test needs both kinds"
    for row in q[:300]:
        assert a.min_distance(row)[0] == pytest.approx(b.min_distance(row)[0], abs=1e-9)
    names_a, centres_a, radii_a = a.world_spheres(q[0])
    names_b, centres_b, radii_b = b.world_spheres(q[0])
    assert names_a == names_b
    np.testing.assert_allclose(centres_a, centres_b, atol=1e-9)
    np.testing.assert_allclose(radii_a, radii_b, atol=1e-9)


def test_mirrored_meshes_miss_no_coal_contact(mirrored_pair) -> None:
    """coal reads the scaled URDF itself (assimp, with the negative scale): every configuration it
    finds in contact, both modes flag."""
    scaled = mirrored_pair[0]
    checker = twohands.CollisionChecker(scaled, acm_samples=2000, use_cache=False)
    oracle = CoalContacts(scaled, moving_links(checker))
    q = np.hstack([scaled.arms[side].random_configurations(SAMPLES, seed=11 + k) for k, side in enumerate(("left", "right"))])
    coal_hits = np.array([bool(oracle.colliding_pairs(row)) for row in q])
    assert coal_hits.sum() > 200
    for mode in ("fast", "exact"):
        flags = checker.check_batch(q, mode)
        misses = np.flatnonzero(coal_hits & ~flags)
        assert len(misses) == 0, f"{mode}: {len(misses)} coal contacts missed, e.g. {oracle.colliding_pairs(q[misses[0]])} at {q[misses[0]].tolist()}"


# ---- a real dual-arm URDF with mirrored meshes: Talos (its right arm's meshes are the left's at scale 1 -1 1)

TALOS_CONFIG = {
    "name": "talos",
    "arms": {
        side: {
            "base_link": "torso_2_link",
            "tcp_link": f"gripper_{side}_base_link",
            "gripper": {
                "links": [f"gripper_{side}_{name}_link" for name in ("base", "motor_double", "inner_double", "fingertip_1", "fingertip_2", "motor_single", "inner_single", "fingertip_3")],
                "finger_joints": [f"gripper_{side}_joint"],
            },
        }
        for side in ("left", "right")
    },
}


@pytest.fixture(scope="module")
def talos(tmp_path_factory: pytest.TempPathFactory) -> twohands.Robot:
    urdf = example_robot_data_dir() / "talos_data" / "robots" / "talos_reduced.urdf"
    assert 'scale="1 -1 1"' in urdf.read_text(), "the test needs a URDF with mirrored meshes"
    config = tmp_path_factory.mktemp("talos") / "talos.yaml"
    config.write_text(yaml.safe_dump(TALOS_CONFIG))
    return twohands.Robot.from_urdf(urdf, config, package_dirs=[example_robot_data_dir().parent.parent])


def test_talos_fk_matches_pinocchio(talos: twohands.Robot) -> None:
    model = pin.buildModelFromUrdf(str(talos.urdf_path))
    data = model.createData()
    q_index = np.array([model.joints[model.getJointId(name)].idx_q for name in talos.joint_names])
    for k, side in enumerate(("left", "right")):
        arm = talos.arms[side]
        frame = model.getFrameId(f"gripper_{side}_base_link", pin.FrameType.BODY)
        for q_arm in arm.random_configurations(200, seed=k):
            full = talos.full_configuration(q_arm if side == "left" else None, q_arm if side == "right" else None)
            q = pin.neutral(model)
            q[q_index] = full
            pin.framesForwardKinematics(model, data, q)
            np.testing.assert_allclose(arm.fk(q_arm), data.oMf[frame].homogeneous, atol=1e-12, rtol=0)


def test_talos_checks_miss_no_coal_contact(talos: twohands.Robot) -> None:
    # 3 cm covers: any budget gives conservative spheres; the default 6 mm takes minutes to cover
    # Talos' mesh links (docs/benchmarks.md).
    checker = twohands.CollisionChecker(talos, acm_samples=2000, use_cache=False, max_error=0.03, gripper_max_error=0.03)
    mirrored_links = {link for link in talos.link_names if any(np.prod(g.scale) < 0 for g in talos.link_geometry(link) if g.type == "mesh")}
    assert {"arm_right_1_link", "arm_right_4_link"} <= mirrored_links
    # The pairs twohands checks: those disabled as always colliding (the torso's parts overlap) or
    # as never colliding in the ACM's samples are left out, as in tests/test_collision_oracle.py,
    # whose 'never' test covers the sampled ACM (2,000 samples here leave a rare arm-gripper
    # contact in a 'never' pair).
    disabled = frozenset(frozenset(pair) for pair, reason in checker.allowed_pairs().items() if reason in ("always", "never"))
    oracle = CoalContacts(talos, moving_links(checker), package_dirs=[str(example_robot_data_dir().parent.parent)], skip=disabled)
    left, right = talos.arms["left"], talos.arms["right"]
    q = np.hstack([left.random_configurations(1500, seed=21), right.random_configurations(1500, seed=22)])
    hits = [oracle.colliding_pairs(row) for row in q]
    coal_hits = np.array([bool(h) for h in hits])
    assert sum(any(name.startswith("arm_right") for pair in h for name in pair) for h in hits) > 50, "too few contacts on the mirrored arm"
    for mode in ("fast", "exact"):
        flags = checker.check_batch(q, mode)
        misses = np.flatnonzero(coal_hits & ~flags)
        assert len(misses) == 0, f"{mode}: {len(misses)} coal contacts missed, e.g. {hits[misses[0]]}"
