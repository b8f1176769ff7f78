"""Collision checking throughput: twohands (single calls, batches, motion segments) against coal via Pinocchio.

Run: uv run --extra dev python benches/bench_collision.py [--batch N] [--coal N]
Everything runs in one process on the same configurations, so the ratios hold on a noisy machine.
coal checks the same pairs as twohands (the ACM's kept pairs and moving link-obstacle pairs), built
by the oracle of tests/test_collision_oracle.py; its verdicts are compared too.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

import twohands
from twohands.collision import CollisionChecker

from timing import best_of

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
from conftest import BAXTER_CONFIG, example_robot_data_dir  # noqa: E402
from test_collision_oracle import BAXTER_SRDF_PAIRS, CoalOracle, baxter_scene, srdf_text  # noqa: E402
from test_continuous_motion import segments as thin_segments  # noqa: E402
from test_continuous_motion import thin_scene  # noqa: E402


def random_dual(robot: twohands.Robot, count: int, seed: int) -> np.ndarray:
    return np.hstack([robot.arms["left"].random_configurations(count, seed=seed), robot.arms["right"].random_configurations(count, seed=seed + 1)])


def short_segments(checker: CollisionChecker, free: np.ndarray, count: int, length: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Segments from free configurations to free configurations ``length`` rad away (largest joint step)."""
    rng = np.random.default_rng(seed)
    lower = np.concatenate([checker.robot.arms[a].lower for a in ("left", "right")])
    upper = np.concatenate([checker.robot.arms[a].upper for a in ("left", "right")])
    starts = free[rng.integers(0, len(free), 4 * count)]
    direction = rng.uniform(-1, 1, starts.shape)
    direction /= np.abs(direction).max(axis=1, keepdims=True)
    ends = np.clip(starts + length * direction, lower, upper)
    keep = ~checker.check_batch(ends, "exact")
    return starts[keep][:count], ends[keep][:count]


def one_arm_segments(checker: CollisionChecker, free: np.ndarray, count: int, length: float, seed: int, run: int = 10) -> tuple[np.ndarray, np.ndarray]:
    """Segments that move one arm only, in runs of ``run`` that hold the other arm at one free
    configuration (the arm that moves alternates from run to run), as the paper's transit and
    transfer paths do."""
    rng = np.random.default_rng(seed)
    split = len(checker.robot.arms["left"].lower)
    lower = np.concatenate([checker.robot.arms[a].lower for a in ("left", "right")])
    upper = np.concatenate([checker.robot.arms[a].upper for a in ("left", "right")])
    starts, ends = [], []
    for index in range(4 * count // run):
        moving = slice(0, split) if index % 2 == 0 else slice(split, len(lower))
        held = free[rng.integers(0, len(free))]
        start = np.repeat(held[None, :], 8 * run, axis=0)
        start[:, moving] = free[rng.integers(0, len(free), len(start)), moving]
        direction = np.zeros_like(start)
        direction[:, moving] = rng.uniform(-1, 1, (len(start), moving.stop - moving.start))
        direction /= np.abs(direction).max(axis=1, keepdims=True)
        end = np.clip(start + length * direction, lower, upper)
        keep = ~checker.check_batch(start, "exact") & ~checker.check_batch(end, "exact")
        starts.append(start[keep][:run])
        ends.append(end[keep][:run])
        if sum(len(s) for s in starts) >= count:
            break
    return np.concatenate(starts)[:count], np.concatenate(ends)[:count]


def bench_robot(label: str, robot: twohands.Robot, obstacles: list, args, srdf=None) -> list[str]:
    lines = [f"\n## {label}"]
    checker = CollisionChecker(robot, srdf=srdf)
    checker.set_obstacles(obstacles)
    oracle = CoalOracle(robot, checker, obstacles)
    q = random_dual(robot, args.batch, seed=1)
    exact = checker.check_batch(q, "exact")
    free, colliding = q[~exact], q[exact]
    lines.append(f"{len(oracle.checked_names)} pairs checked by both, {checker.sphere_count} spheres; uniform samples: {exact.mean():.1%} in collision (exact)")

    # Single calls from Python, on free and on colliding configurations. The rows are split into
    # vectors beforehand, for both sides: iterating a 2-D array makes a view per row (~0.1 µs),
    # which is not part of a call.
    n = args.single
    single = {}
    for mode in ("fast", "exact"):
        for kind, rows in (("free", list(free[:n])), ("colliding", list(colliding[:n]))):
            seconds = best_of(3, lambda: [checker.in_collision(x, mode) for x in rows])
            single[(mode, kind)] = seconds / len(rows) * 1e6
    # The same configurations through coal, one computeCollisions call each.
    m = args.coal
    coal = {}
    for kind, rows in (("free", free[:m]), ("colliding", colliding[:m])):
        vectors = list(rows)
        seconds = best_of(3, lambda: [oracle.collides(x) for x in vectors])
        coal[kind] = seconds / len(rows) * 1e6
        verdict = np.array([oracle.collides(x) for x in rows])
        agree = (verdict == checker.check_batch(rows, "exact")).mean()
        lines.append(f"coal vs twohands exact on the {len(rows)} {kind} configurations: {agree:.2%} agree")
    lines.append("\n| single check from Python | free µs/call | colliding µs/call | coal / twohands (free, colliding) |")
    lines.append("|---|---:|---:|---:|")
    for mode in ("fast", "exact"):
        f, c = single[(mode, "free")], single[(mode, "colliding")]
        lines.append(f"| twohands `in_collision`, {mode} | {f:.2f} | {c:.2f} | {coal['free'] / f:.1f}×, {coal['colliding'] / c:.1f}× |")
    lines.append(f"| coal `pin.computeCollisions` (stop at first) | {coal['free']:.2f} | {coal['colliding']:.2f} | 1.0× |")

    # Batches: uniform samples (mixed verdicts) and free ones.
    lines.append("\n| batch `check_batch` | uniform configs/s | free configs/s | free: ns/config | vs coal (free) |")
    lines.append("|---|---:|---:|---:|---:|")
    for mode in ("fast", "exact"):
        for threads in (1, 0):
            t_all = best_of(args.repeats, lambda: checker.check_batch(q, mode, threads=threads))
            t_free = best_of(args.repeats, lambda: checker.check_batch(free, mode, threads=threads))
            per = t_free / len(free) * 1e9
            name = "1 thread" if threads == 1 else f"all threads ({os.cpu_count()})"
            lines.append(f"| {mode}, {name} | {len(q) / t_all:,.0f} | {len(free) / t_free:,.0f} | {per:.0f} | {coal['free'] * 1e3 / per:.0f}× |")
    lines.append(f"| coal from a Python loop | {1e6 / ((coal['free'] + coal['colliding']) / 2):,.0f} (mean of free/colliding) | {1e6 / coal['free']:,.0f} | {coal['free'] * 1e3:.0f} | 1× |")

    # Motion segments at a 0.01 rad step between free configurations, of each length; the free and
    # the colliding ones are also timed apart (one thread, fast mode), as their costs differ.
    for length in args.segment_lengths:
        starts, ends = short_segments(checker, free, args.segments, length, seed=2)
        lines.append(f"\n| motions ({len(starts)} segments of {length} rad, step 0.01 rad) | states checked | ns/state | µs/segment | segments flagged |")
        lines.append("|---|---:|---:|---:|---:|")
        for mode in ("fast", "exact"):
            for threads in (1, 0):
                flags, states = checker.check_motions_counted(starts, ends, 0.01, mode, threads)
                seconds = best_of(args.repeats, lambda: checker.check_motions_counted(starts, ends, 0.01, mode, threads))
                name = "1 thread" if threads == 1 else "all threads"
                lines.append(f"| {mode}, {name} | {states:,} | {seconds / states * 1e9:.0f} | {seconds / len(starts) * 1e6:.2f} | {flags.mean():.1%} |")
        # Continuous checks (every configuration between the states too), beside discrete ones.
        for mode in ("fast", "exact"):
            discrete = best_of(args.repeats, lambda: checker.check_motions(starts, ends, 0.01, mode, 1))
            flags = checker.check_motions(starts, ends, 0.01, mode, 1, continuous=True)
            continuous = best_of(args.repeats, lambda: checker.check_motions(starts, ends, 0.01, mode, 1, continuous=True))
            per_segment = continuous / len(starts) * 1e6
            lines.append(f"| {mode}, 1 thread, continuous (depth tolerance 10 µm) | | | {per_segment:.2f} ({continuous / discrete:.1f}× discrete) | {flags.mean():.1%} |")
        flags, _ = checker.check_motions_counted(starts, ends, 0.01, "fast", 1)
        for label, keep in (("free segments", ~flags), ("colliding segments", flags)):
            if keep.any():
                part_starts, part_ends = starts[keep], ends[keep]
                _, states = checker.check_motions_counted(part_starts, part_ends, 0.01, "fast", 1)
                seconds = best_of(args.repeats, lambda: checker.check_motions_counted(part_starts, part_ends, 0.01, "fast", 1))
                lines.append(f"| fast, 1 thread, {keep.sum()} {label} | {states:,} | {seconds / states * 1e9:.0f} | {seconds / keep.sum() * 1e6:.2f} | |")
        # One arm moving, the other held still over runs of 10 segments.
        one_starts, one_ends = one_arm_segments(checker, free, args.segments, length, seed=3)
        for mode in ("fast", "exact"):
            flags, states = checker.check_motions_counted(one_starts, one_ends, 0.01, mode, 1)
            seconds = best_of(args.repeats, lambda: checker.check_motions_counted(one_starts, one_ends, 0.01, mode, 1))
            lines.append(f"| {mode}, 1 thread, {len(one_starts)} segments moving one arm (runs of 10 holding the other) | {states:,} | {seconds / states * 1e9:.0f} | {seconds / len(one_starts) * 1e6:.2f} | {flags.mean():.1%} |")
    # coal on the interpolated states of the shortest segments (all of them, in order: no early
    # exit), for scale: its cost per state does not depend on the segment.
    starts, ends = short_segments(checker, free, args.segments, min(args.segment_lengths), seed=2)
    sample = min(len(starts), max(1, args.coal // 10))
    states = [a + t * (b - a) for a, b in zip(starts[:sample], ends[:sample]) for t in np.linspace(0, 1, int(np.ceil(np.abs(b - a).max() / 0.01)) + 1)]
    seconds = best_of(3, lambda: [oracle.collides(x) for x in states])
    lines.append(f"| coal, every state of {sample} segments of {min(args.segment_lengths)} rad | {len(states):,} | {seconds / len(states) * 1e9:.0f} | | |")
    return lines


def bench_thin_plates(robot: twohands.Robot, args) -> list[str]:
    """Discrete against continuous checks near contact: the short segments of
    tests/test_continuous_motion.py, near and through 5 mm plates and thin rods."""
    obstacles = thin_scene()
    checker = CollisionChecker(robot)
    checker.set_obstacles(obstacles)
    starts, ends = thin_segments(robot, checker, obstacles, args.segments, seed=5)
    lines = [f"\n| thin plates and rods ({len(starts)} segments of 0.02-0.12 rad, 1 thread) | median µs/segment | mean µs/segment | segments flagged |", "|---|---:|---:|---:|"]
    for mode in ("fast", "exact"):
        for continuous in (False, True):
            flags = checker.check_motions(starts, ends, 0.02, mode, 1, continuous=continuous)
            times = []
            for a, b in zip(starts, ends):
                begin = time.perf_counter()
                checker.check_motion(a, b, 0.02, mode, continuous=continuous)
                times.append(time.perf_counter() - begin)
            name = "continuous (10 µm)" if continuous else "discrete, step 0.02 rad"
            lines.append(f"| {mode}, {name} | {np.median(times) * 1e6:.2f} | {np.mean(times) * 1e6:.2f} | {flags.mean():.1%} |")
    return lines


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--batch", type=int, default=200_000)
    parser.add_argument("--single", type=int, default=5_000)
    parser.add_argument("--coal", type=int, default=5_000)
    parser.add_argument("--segments", type=int, default=2_000)
    parser.add_argument("--segment-lengths", type=float, nargs="+", default=[0.2, 1.0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--no-baxter", action="store_true")
    parser.add_argument("--no-default", action="store_true", help="skip the default robot (Baxter only)")
    parser.add_argument("--quick", action="store_true", help="tiny sizes, one repeat: checks that the bench runs (CI), measures nothing")
    args = parser.parse_args()
    if args.quick:
        args.batch, args.single, args.coal, args.segments, args.repeats = 2_000, 100, 100, 40, 1
    os.environ.setdefault("TWOHANDS_CACHE_DIR", str(Path("/tmp") / f"twohands-bench-cache-{os.getpid()}"))

    lines = [f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, pin {pin.__version__}"]
    robot = twohands.Robot.default()
    if not args.no_default:
        lines += bench_robot("Default robot, default scene (table + cart)", robot, list(twohands.Scene.default().obstacles), args)
        lines += bench_thin_plates(robot, args)
    if not args.no_baxter:
        baxter = twohands.Robot.from_urdf(example_robot_data_dir() / "baxter_description" / "urdf" / "baxter.urdf", BAXTER_CONFIG)
        srdf = Path(os.environ["TWOHANDS_CACHE_DIR"]) / "baxter-bench.srdf"
        srdf.parent.mkdir(parents=True, exist_ok=True)
        srdf.write_text(srdf_text(BAXTER_SRDF_PAIRS))
        lines += bench_robot("Baxter (SRDF pairs of the oracle test disabled), table + post + shelf + bar", baxter, baxter_scene(), args, srdf=srdf)
    print("\n".join(lines))


if __name__ == "__main__":
    main()
