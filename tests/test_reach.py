"""The reachability map: checked against an independent binning of the same samples by Pinocchio."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import twohands
from twohands import _core
from twohands.reach import ARMS, FORMAT_VERSION, ReachabilityMap, ReachSettings, StaleMapError, convergence


def test_map_equals_independent_binning_with_pinocchio(default_robot: twohands.Robot) -> None:
    """Re-bin the builder's own samples with Pinocchio kinematics and numpy: same counts, same means."""
    settings = ReachSettings(resolution=0.05, samples=3 * _core.CHUNK_SAMPLES, seed=42, self_collision=False)
    builder = _core.ReachBuilder(default_robot._core, settings.resolution, settings.samples, settings.seed)
    chunks = {arm: [builder.chunk_configurations(i, c) for c in range(builder.total_chunks)] for i, arm in enumerate(ARMS)}
    reach_map = ReachabilityMap(builder.finish(), {})
    model = pin.buildModelFromUrdf(str(default_robot.urdf_path))
    data = model.createData()
    for arm_name in ARMS:
        arm = default_robot.arms[arm_name]
        configurations = np.vstack(chunks[arm_name])
        assert configurations.shape == (settings.samples, 7)
        assert (configurations >= arm.lower).all() and (configurations <= arm.upper).all()
        frame = model.getFrameId(arm.tcp_link)
        q_index = [model.joints[model.getJointId(n)].idx_q for n in arm.joint_names]
        counts = np.zeros(reach_map.dims, dtype=np.int64)
        sums = np.zeros(reach_map.dims)
        q = pin.neutral(model)
        for arm_q in configurations:
            q[q_index] = arm_q
            jacobian = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)[:, q_index]
            position = data.oMf[frame].translation
            cell = tuple(np.floor((position - reach_map.origin) / reach_map.resolution).astype(int))
            counts[cell] += 1
            sums[cell] += np.sqrt(max(np.linalg.det(jacobian @ jacobian.T), 0.0))
        np.testing.assert_array_equal(reach_map.counts(arm_name), counts)
        means = np.divide(sums, counts, out=np.zeros_like(sums), where=counts > 0)
        np.testing.assert_allclose(reach_map.manipulability(arm_name), means, atol=1e-9, rtol=0)
        # Every sampled TCP lies in a reachable voxel.
        positions = arm.fk_batch(configurations)[:, :3, 3]
        assert reach_map.reachable(arm_name, positions).all()


def test_beyond_reach_is_zero(default_map: ReachabilityMap, default_robot: twohands.Robot) -> None:
    for arm_name in ARMS:
        arm = default_robot.arms[arm_name]
        shoulder = arm.link_poses(np.zeros(7))[f"{arm_name}_arm_2_link"][:3, 3]
        max_reach = 0.328 + 0.323 + 0.0824 + 0.11  # J2 → TCP, stretched out
        rng = np.random.default_rng(0)
        directions = rng.normal(size=(2000, 3))
        directions /= np.linalg.norm(directions, axis=1, keepdims=True)
        # One voxel diagonal beyond the maximal reach: no sample can land there.
        beyond = shoulder + directions * (max_reach + np.sqrt(3) * default_map.resolution)
        counts, values, masks = default_map.query(arm_name, beyond)
        assert (counts == 0).all() and (values == 0).all() and (masks == 0).all()
    far = np.array([[3.0, 0.0, 1.0], [0.0, 0.0, -5.0]])
    assert not default_map.reachable("left", far).any()


def test_left_and_right_maps_mirror(default_map: ReachabilityMap) -> None:
    left, right = default_map.counts("left"), default_map.counts("right")
    mirrored = right[:, ::-1, :]  # the grid is aligned, so y → −y reverses the y index
    y = default_map.voxel_centres()[1]
    np.testing.assert_allclose(y, -y[::-1], atol=1e-12)
    # Sampling noise lives at the boundary, where voxels hold a sample or two; away from it the
    # mirrored voxel of every well-sampled voxel is reachable too.
    for these, those in ((left, mirrored), (mirrored, left)):
        well = these >= 10
        assert (those[well] > 0).mean() > 0.995
    reach_left, reach_right = left > 0, mirrored > 0
    disagreement = (reach_left != reach_right).sum() / (reach_left | reach_right).sum()
    assert disagreement < 0.10, disagreement
    well_sampled = (left >= 50) & (mirrored >= 50)
    m_left = default_map.manipulability("left")[well_sampled]
    m_right = default_map.manipulability("right")[:, ::-1, :][well_sampled]
    assert np.corrcoef(m_left, m_right)[0, 1] > 0.95
    assert np.abs(m_left - m_right).mean() < 0.1 * m_left.mean()


def test_voxel_lookup_round_trips(default_map: ReachabilityMap) -> None:
    rng = np.random.default_rng(3)
    cells = np.stack([rng.integers(0, n, 500) for n in default_map.dims], axis=1)
    centres = default_map.origin + (cells + 0.5) * default_map.resolution
    counts, values, _ = default_map.query("left", centres)
    np.testing.assert_array_equal(counts, default_map.counts("left")[tuple(cells.T)])
    np.testing.assert_array_equal(values, default_map.manipulability("left")[tuple(cells.T)])
    # Points just inside a voxel's faces still fall in that voxel.
    inside = default_map.origin + (cells + 0.999) * default_map.resolution
    np.testing.assert_array_equal(default_map.query("left", inside)[0], counts)


def test_same_seed_same_map(default_robot: twohands.Robot) -> None:
    """Same seed, same map; another seed, another. (Thread counts: test_threads.py.)"""
    settings = ReachSettings(resolution=0.05, samples=50_000, seed=9)
    a = ReachabilityMap.build(default_robot, settings, progress=False)
    b = ReachabilityMap.build(default_robot, settings, progress=False)
    c = ReachabilityMap.build(default_robot, ReachSettings(0.05, 50_000, 10), progress=False)
    for arm in ARMS:
        np.testing.assert_array_equal(a.counts(arm), b.counts(arm))
        np.testing.assert_array_equal(a.manipulability(arm), b.manipulability(arm))
        np.testing.assert_array_equal(a.directions(arm), b.directions(arm))
        assert not np.array_equal(a.counts(arm), c.counts(arm))


def test_progress_is_reported(default_robot: twohands.Robot) -> None:
    seen: list[tuple[str, int, int]] = []
    ReachabilityMap.build(default_robot, ReachSettings(0.05, 40_000, 0), progress=lambda arm, done, total: seen.append((arm, done, total)))
    assert {arm for arm, _, _ in seen} == set(ARMS)
    assert all(done == total for arm, done, total in seen if (arm, done) == max((a, d) for a, d, _ in seen if a == arm))


def test_progress_bar_builds_the_same_filtered_map(default_robot: twohands.Robot) -> None:
    settings = ReachSettings(0.06, 3 * _core.CHUNK_SAMPLES, 5)
    shown = ReachabilityMap.build(default_robot, settings, progress=True)
    quiet = ReachabilityMap.build(default_robot, settings, progress=False)
    for arm in ARMS:
        assert shown.rejected_samples(arm) == quiet.rejected_samples(arm) > 0
        np.testing.assert_array_equal(shown.counts(arm), quiet.counts(arm))


def test_save_load_identical(tmp_path: Path, default_robot: twohands.Robot) -> None:
    settings = ReachSettings(resolution=0.05, samples=40_000, seed=1)
    built = ReachabilityMap.build(default_robot, settings, progress=False)
    path = built.save(tmp_path / "map.npz")
    loaded = ReachabilityMap.load(path, robot=default_robot, settings=settings)
    for arm in ARMS:
        np.testing.assert_array_equal(built.counts(arm), loaded.counts(arm))
        np.testing.assert_array_equal(built.manipulability(arm), loaded.manipulability(arm))
        np.testing.assert_array_equal(built.directions(arm), loaded.directions(arm))
    assert loaded.metadata["robot_hash"] == default_robot.hash
    assert loaded.metadata["format_version"] == FORMAT_VERSION
    assert loaded.metadata["samples_per_arm"] == 40_000 and loaded.metadata["seed"] == 1
    with np.load(path, allow_pickle=False) as stored:  # no pickle needed to read it
        assert json.loads(str(stored["metadata"]))["arm_names"] == ["left", "right"]


def test_corrupt_truncated_and_stale_files_are_detected(tmp_path: Path, default_robot: twohands.Robot, baxter: twohands.Robot) -> None:
    settings = ReachSettings(resolution=0.05, samples=20_000, seed=2)
    path = ReachabilityMap.build(default_robot, settings, progress=False).save(tmp_path / "map.npz")
    raw = path.read_bytes()
    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(raw[: len(raw) // 2])
    with pytest.raises(ValueError, match="corrupt or truncated"):
        ReachabilityMap.load(truncated)
    garbage = tmp_path / "garbage.npz"
    garbage.write_bytes(b"not a zip at all" * 100)
    with pytest.raises(ValueError, match="corrupt or truncated"):
        ReachabilityMap.load(garbage)
    with pytest.raises(StaleMapError, match="robot hash"):
        ReachabilityMap.load(path, robot=baxter)
    with pytest.raises(StaleMapError, match="seed"):
        ReachabilityMap.load(path, robot=default_robot, settings=ReachSettings(0.05, 20_000, 3))
    # A file of an older format version.
    with np.load(path, allow_pickle=False) as stored:
        arrays = {key: stored[key] for key in stored.files}
    metadata = json.loads(str(arrays["metadata"]))
    metadata["format_version"] = FORMAT_VERSION - 1
    arrays["metadata"] = np.array(json.dumps(metadata))
    old = tmp_path / "old.npz"
    np.savez(old, **arrays)
    with pytest.raises(StaleMapError, match="format version"):
        ReachabilityMap.load(old)
    # Tampered arrays: a wrong length.
    arrays["metadata"] = np.array(json.dumps({**metadata, "format_version": FORMAT_VERSION}))
    arrays["left_counts"] = arrays["left_counts"][:-1]
    tampered = tmp_path / "tampered.npz"
    np.savez(tampered, **arrays)
    with pytest.raises(ValueError, match="left_counts"):
        ReachabilityMap.load(tampered)


def test_cache_rebuilds_unusable_files_and_says_why(default_robot: twohands.Robot) -> None:
    settings = ReachSettings(resolution=0.06, samples=20_000, seed=5)
    messages: list[str] = []
    first = ReachabilityMap.for_robot(default_robot, settings, progress=False, log=messages.append)
    path = ReachabilityMap.cache_path(default_robot, settings)
    assert path.exists() and messages == []
    again = ReachabilityMap.for_robot(default_robot, settings, progress=False, log=messages.append)
    assert messages == [] and again.build_seconds == first.build_seconds  # loaded, not rebuilt
    path.write_bytes(path.read_bytes()[:100])
    rebuilt = ReachabilityMap.for_robot(default_robot, settings, progress=False, log=messages.append)
    assert len(messages) == 1 and "rebuilding" in messages[0] and "corrupt" in messages[0]
    np.testing.assert_array_equal(rebuilt.counts("left"), first.counts("left"))
    assert ReachabilityMap.load(path).counts("left").sum() == first.counts("left").sum()


def test_capability_map_records_the_samples_approach_directions(default_robot: twohands.Robot) -> None:
    """Each voxel's direction bits are explained by its samples' approach axes, and vice versa."""
    settings = ReachSettings(resolution=0.08, samples=2 * _core.CHUNK_SAMPLES, seed=4)
    builder = _core.ReachBuilder(default_robot._core, settings.resolution, settings.samples, settings.seed)
    configurations = np.vstack([builder.chunk_configurations(0, c) for c in range(builder.total_chunks)])
    reach_map = ReachabilityMap(builder.finish(), {})
    bins = reach_map.direction_bins()
    assert bins.shape == (_core.DIRECTION_BINS, 3)
    np.testing.assert_allclose(np.linalg.norm(bins, axis=1), 1.0, atol=1e-12)
    poses = default_robot.arms["left"].fk_batch(configurations)
    cells = np.floor((poses[:, :3, 3] - reach_map.origin) / reach_map.resolution).astype(int)
    masks = reach_map.directions("left")
    explained: dict[tuple, int] = {}
    for cell, approach in zip(map(tuple, cells), poses[:, :3, 2]):
        dots = bins @ approach
        # The recorded bin is the nearest one up to the cube-map quantisation of the lookup.
        close = np.flatnonzero(dots >= dots.max() - 0.08)
        recorded = int(masks[cell])
        assert any((recorded >> int(i)) & 1 for i in close)
        explained[cell] = explained.get(cell, 0) | int(sum(1 << int(i) for i in close))
    for cell, mask in explained.items():
        assert int(masks[cell]) & ~mask == 0  # no bit without a sample behind it
    assert int(np.count_nonzero(masks)) == len(explained)


def test_convergence_is_small(default_robot: twohands.Robot) -> None:
    change = convergence(default_robot, ReachSettings(resolution=0.05, samples=400_000, seed=0, self_collision=False))
    assert set(change) == set(ARMS)
    assert all(0 <= v < 0.05 for v in change.values()), change


def test_bad_settings_and_queries(default_map: ReachabilityMap) -> None:
    with pytest.raises(ValueError, match="resolution"):
        ReachSettings(resolution=-0.1)
    with pytest.raises(ValueError, match="samples"):
        ReachSettings(samples=0)
    with pytest.raises(ValueError, match=r"points: expected shape \(N, 3\)"):
        default_map.query("left", np.zeros((4, 2)))
    with pytest.raises(ValueError, match="unknown arm 'middle'"):
        default_map.counts("middle")


def test_self_colliding_samples_are_left_out(default_robot: twohands.Robot) -> None:
    """With the filter (the batch kernel, settled exactly), the map bins exactly the samples that the
    per-sample exact check finds clear of the arm itself and the torso."""
    from twohands.collision import CollisionChecker

    checker = CollisionChecker(default_robot)
    builder = _core.ReachBuilder(default_robot._core, 0.06, 2 * _core.CHUNK_SAMPLES, 8, checker)
    configurations = {arm: np.vstack([builder.chunk_configurations(i, c) for c in range(builder.total_chunks)]) for i, arm in enumerate(ARMS)}
    reach_map = ReachabilityMap(builder.finish(), {})
    assert "self-collision" in reach_map.sample_filter
    for arm_name in ARMS:
        arm = default_robot.arms[arm_name]
        colliding = np.array([checker.arm_self_collision(arm_name, q) for q in configurations[arm_name]])
        assert 0.05 < colliding.mean() < 0.9
        assert reach_map.rejected_samples(arm_name) == colliding.sum()
        kept = arm.fk_batch(configurations[arm_name][~colliding])[:, :3, 3]
        cells = np.floor((kept - reach_map.origin) / reach_map.resolution).astype(int)
        counts = np.zeros(reach_map.dims, dtype=np.int64)
        np.add.at(counts, tuple(cells.T), 1)
        np.testing.assert_array_equal(reach_map.counts(arm_name), counts)
        # The same samples, not just as many per voxel: their mean manipulability agrees too.
        sums = np.zeros(reach_map.dims)
        np.add.at(sums, tuple(cells.T), arm.manipulability_batch(configurations[arm_name][~colliding]))
        means = np.divide(sums, counts, out=np.zeros_like(sums), where=counts > 0)
        np.testing.assert_allclose(reach_map.manipulability(arm_name), means, atol=1e-9, rtol=0)
