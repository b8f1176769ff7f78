"""The ``twohands`` command line."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Optional

import numpy as np
import typer
from rich.console import Console
from rich.table import Table

from .robot import Arm, Robot

app = typer.Typer(help="Bimanual handover planning for fixed dual-arm robots.", no_args_is_help=True, add_completion=False)
reach_app = typer.Typer(help="The reachability map R: build it, or draw it.", no_args_is_help=True)
app.add_typer(reach_app, name="reach")
console = Console()

ConfigOption = typer.Option(None, "--config", "-c", help="Robot config (YAML); default: the shipped dual LWA 4D robot.")
UrdfOption = typer.Option(None, "--urdf", help="URDF file; default: the config's 'urdf' key.")


def load_robot(config: Optional[Path], urdf: Optional[Path]) -> Robot:
    if config is None:
        if urdf is not None:
            raise typer.BadParameter("--urdf needs --config, which names the two arms", param_hint="--urdf")
        return Robot.default()
    if urdf is None:
        return Robot.from_config(config)
    return Robot.from_urdf(urdf, config)


def arm_reach(arm: Arm, samples: int = 20000, seed: int = 0) -> float:
    """Largest TCP distance from the arm's base over random configurations."""
    poses = arm.fk_batch(arm.random_configurations(samples, seed))
    return float(np.linalg.norm(poses[:, :3, 3] - arm.base_pose[:3, 3], axis=1).max())


def robot_tables(robot: Robot) -> list[Table]:
    summary = Table(title=f"Robot {robot.name}  ({robot.urdf_path})", show_lines=False)
    for column in ("arm", "base link", "TCP link", "DOF", "reach [m]", "home TCP [m]", "home manipulability"):
        summary.add_column(column)
    for arm in robot.arms.values():
        tcp = arm.fk(arm.home)[:3, 3]
        summary.add_row(
            arm.name,
            arm.base_link,
            arm.tcp_link,
            str(arm.dof),
            f"{arm_reach(arm):.3f}",
            "(" + ", ".join(f"{v:+.3f}" for v in tcp) + ")",
            f"{arm.manipulability(arm.home):.4f}",
        )
    tables = [summary]
    for arm in robot.arms.values():
        joints = Table(title=f"{arm.name} arm joints")
        for column in ("joint", "lower", "upper", "velocity", "effort", "acceleration", "home"):
            joints.add_column(column, justify="right" if column != "joint" else "left")
        acceleration = arm.acceleration_limits if arm.acceleration_limits is not None else [None] * arm.dof
        for i, name in enumerate(arm.joint_names):
            joints.add_row(
                name,
                f"{arm.lower[i]:+.3f}",
                f"{arm.upper[i]:+.3f}",
                f"{arm.velocity_limits[i]:.3f}",
                f"{arm.effort_limits[i]:.1f}",
                "-" if acceleration[i] is None else f"{acceleration[i]:.2f}",
                f"{arm.home[i]:+.3f}",
            )
        tables.append(joints)
    return tables


@app.command()
def robot(config: Optional[Path] = ConfigOption, urdf: Optional[Path] = UrdfOption) -> None:
    """Print a summary of the loaded robot: arms, joints, limits and reach."""
    loaded = load_robot(config, urdf)
    for table in robot_tables(loaded):
        console.print(table)
    console.print(f"robot hash {loaded.hash[:16]}…  ({len(loaded.link_names)} links, {len(loaded.joint_names)} movable joints)")


ResolutionOption = typer.Option(None, "--resolution", "-r", help="Voxel edge in metres (default 0.03).")
SamplesOption = typer.Option(None, "--samples", "-n", help="Random configurations per arm (default 4,000,000).")
SeedOption = typer.Option(None, "--seed", help="Seed of the sampling (default 0).")
SceneOption = typer.Option(None, "--scene", "-s", help="Scene file (YAML); default: the shipped Fig. 1 scene.")


def reach_settings(resolution: Optional[float], samples: Optional[int], seed: Optional[int]):
    from .reach import ReachSettings

    defaults = ReachSettings()
    try:
        return ReachSettings(
            defaults.resolution if resolution is None else resolution,
            defaults.samples if samples is None else samples,
            defaults.seed if seed is None else seed,
        )
    except ValueError as error:
        raise typer.BadParameter(str(error)) from None


def load_map(robot: Robot, settings):
    from .reach import ReachabilityMap

    return ReachabilityMap.for_robot(robot, settings, progress=True, log=lambda message: console.print(f"[yellow]{message}[/]"))


def load_scene(scene: Optional[Path]):
    from .scene import Scene

    return Scene.default() if scene is None else Scene.from_yaml(scene)


@reach_app.command("build")
def reach_build(
    samples: Optional[int] = SamplesOption,
    resolution: Optional[float] = ResolutionOption,
    seed: Optional[int] = SeedOption,
    config: Optional[Path] = ConfigOption,
    urdf: Optional[Path] = UrdfOption,
    check_convergence: bool = typer.Option(True, help="Also build with half the samples and report the change."),
) -> None:
    """Build the reachability map (and cache it), then summarise it."""
    from .reach import ReachabilityMap, ReachSettings

    robot = load_robot(config, urdf)
    settings = reach_settings(resolution, samples, seed)
    reach_map = ReachabilityMap.build(robot, settings, progress=True)
    path = reach_map.save(ReachabilityMap.cache_path(robot, settings))
    table = Table(title=f"Reachability map of {robot.name}")
    table.add_column("")
    table.add_column("value", justify="right")
    table.add_row("grid", f"{reach_map.dims[0]} x {reach_map.dims[1]} x {reach_map.dims[2]} voxels of {reach_map.resolution} m")
    table.add_row("samples per arm", f"{settings.samples:,} (seed {settings.seed})")
    for arm in ("left", "right"):
        table.add_row(f"voxels reachable by {arm}", f"{reach_map.reachable_voxels(arm):,}")
        table.add_row(f"samples left out ({arm}, filter: {reach_map.sample_filter})", f"{reach_map.rejected_samples(arm):,}")
    table.add_row("voxels reachable by both", f"{reach_map.both_reachable_voxels():,}")
    seconds = reach_map.build_seconds or 0.0
    table.add_row("build time", f"{seconds:.2f} s ({2 * settings.samples / max(seconds, 1e-9) / 1e6:.2f} M samples/s)")
    if check_convergence:
        half = ReachabilityMap.build(robot, ReachSettings(settings.resolution, max(1, settings.samples // 2), settings.seed, settings.self_collision), progress=False)
        for arm in ("left", "right"):
            table.add_row(f"convergence ({arm}): voxels changed from N/2 to N", f"{100 * reach_map.reachability_change(half, arm):.2f} %")
    table.add_row("cached at", str(path))
    console.print(table)


@reach_app.command("show")
def reach_show(
    out: Path = typer.Option(..., "--out", "-o", help="Folder for the PNG files."),
    samples: Optional[int] = SamplesOption,
    resolution: Optional[float] = ResolutionOption,
    seed: Optional[int] = SeedOption,
    scene: Optional[Path] = SceneOption,
) -> None:
    """Write PNG slices and projections of the map, with the robot and the scene drawn in."""
    from .reach_plots import write_reach_plots

    loaded_scene = load_scene(scene)
    robot = loaded_scene.load_robot()
    reach_map = load_map(robot, reach_settings(resolution, samples, seed))
    for path in write_reach_plots(reach_map, robot, out, loaded_scene):
        console.print(f"wrote {path}")


def print_evaluation(evaluation, top: int) -> None:
    colour = "red" if evaluation.strategy == "infeasible" else "green"
    console.print(f"strategy: [bold {colour}]{evaluation.strategy}[/]")
    console.print(f"reason: {evaluation.reason}")
    if evaluation.handover_candidates:
        widened = f", widened from {evaluation.requested_vicinity:.3f} m" if evaluation.vicinity_widened else ""
        table = Table(title=f"handover candidates (criterion {evaluation.criterion}, within {evaluation.vicinity:.3f} m of the segment{widened}; {evaluation.candidates_in_vicinity} voxels)")
        for column in ("#", "position [m]", "quaternion (x, y, z, w)", "t", "dist [m]", "m left", "m right", "score"):
            table.add_column(column, justify="right")
        for i, c in enumerate(evaluation.handover_candidates[:top]):
            table.add_row(
                str(i + 1),
                "(" + ", ".join(f"{v:+.3f}" for v in c.position) + ")",
                "(" + ", ".join(f"{v:+.3f}" for v in c.orientation) + ")",
                f"{c.t:.3f}",
                f"{c.distance_to_segment:.3f}",
                f"{c.manipulability['left']:.4f}",
                f"{c.manipulability['right']:.4f}",
                f"{c.score:.4f}",
            )
        console.print(table)


@app.command()
def collision(
    config: Optional[Path] = ConfigOption,
    urdf: Optional[Path] = UrdfOption,
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="Also write spheres.png, the sphere model at home."),
    srdf: Optional[Path] = typer.Option(None, help="SRDF whose disable_collisions pairs are added to the ACM."),
) -> None:
    """Build (or load) the collision model and report its spheres, errors and allowed-collision matrix."""
    from collections import Counter

    from .collision import CollisionChecker

    robot = load_robot(config, urdf)
    start = time.perf_counter()
    checker = CollisionChecker(robot, srdf=srdf)
    table = Table(title=f"Collision model of {robot.name} ({checker.sphere_count} spheres, ready in {time.perf_counter() - start:.2f} s)")
    for column in ("link", "moves", "gripper", "spheres", "over-approximation [mm]"):
        table.add_column(column, justify="left" if column == "link" else "right")
    for body in checker.sphere_report():
        table.add_row(body["name"], "yes" if body["moving"] else "static", "yes" if body["gripper"] else "", str(body["spheres"]), f"{1000 * body['max_error']:.1f}" if body["moving"] else "exact")
    console.print(table)
    reasons = Counter(checker.allowed_pairs().values())
    console.print("pairs never checked: " + ", ".join(f"{count} {reason}" for reason, count in sorted(reasons.items())))
    home = checker.configuration(robot.arms["left"].home, robot.arms["right"].home)
    hits = checker.collisions(home, "exact")
    distance, pair = checker.min_distance(home)
    console.print(f"home configuration: {'collides: ' + str(hits) if hits else 'collision-free'}; closest pair {pair} at {1000 * distance:.1f} mm")
    if out is not None:
        from .collision_plots import write_sphere_model_plot

        console.print(f"wrote {write_sphere_model_plot(checker, home, out / 'spheres.png')}")


@app.command()
def task(
    start: Optional[str] = typer.Option(None, help="Start pose x,y,z[,qx,qy,qz,qw]; default: the scene's."),
    goal: Optional[str] = typer.Option(None, help="Goal pose x,y,z[,qx,qy,qz,qw]; default: the scene's."),
    scene: Optional[Path] = SceneOption,
    criterion: str = typer.Option("average", help="Handover ranking: average (the paper's), max_min, product or midpoint."),
    vicinity: float = typer.Option(3.0, help="Candidates within this many voxels of the start–goal segment (widened when none)."),
    top: int = typer.Option(5, help="Handover candidates to show."),
    as_json: bool = typer.Option(False, "--json", help="Print the evaluation as JSON."),
    samples: Optional[int] = SamplesOption,
    resolution: Optional[float] = ResolutionOption,
    seed: Optional[int] = SeedOption,
) -> None:
    """Decide one arm, a handover or infeasible for a start and goal pose, and rank handover poses."""
    from .poses import parse_pose
    from .task import evaluate_task

    loaded_scene = load_scene(scene)
    robot = loaded_scene.load_robot()
    try:
        start_pose = loaded_scene.start.matrix() if start is None else parse_pose(start, "--start")
        goal_pose = loaded_scene.goal.matrix() if goal is None else parse_pose(goal, "--goal")
    except ValueError as error:
        raise typer.BadParameter(str(error)) from None
    reach_map = load_map(robot, reach_settings(resolution, samples, seed))
    evaluation = evaluate_task(reach_map, start_pose, goal_pose, criterion=criterion, vicinity_voxels=vicinity, max_candidates=max(top, 1))  # type: ignore[arg-type]
    if as_json:
        print(json.dumps(evaluation.to_dict(), indent=2))
    else:
        print_evaluation(evaluation, top)


@app.command()
def demo(seed: int = typer.Option(0, help="Seed of every random process.")) -> None:
    """Run the pipeline on the embedded default robot and scene, as far as it is built."""
    from .reach import ReachSettings
    from .task import evaluate_task

    loaded_scene = load_scene(None)
    robot = loaded_scene.load_robot()
    for table in robot_tables(robot):
        console.print(table)
    console.rule("reachability map")
    settings = ReachSettings(seed=seed)
    start = time.perf_counter()
    reach_map = load_map(robot, settings)
    console.print(
        f"{reach_map.dims[0]}x{reach_map.dims[1]}x{reach_map.dims[2]} voxels of {reach_map.resolution} m, {reach_map.samples_per_arm:,} samples per arm "
        f"(ready in {time.perf_counter() - start:.2f} s); reachable voxels: left {reach_map.reachable_voxels('left'):,}, "
        f"right {reach_map.reachable_voxels('right'):,}, both {reach_map.both_reachable_voxels():,}"
    )
    console.rule(f"task: {loaded_scene.object.name} from the table to the cart (the paper's Fig. 1)")
    evaluation = evaluate_task(reach_map, loaded_scene.start.matrix(), loaded_scene.goal.matrix())
    print_evaluation(evaluation, top=5)
    if evaluation.handover_pose is not None:
        console.rule("collision-free IK at the start, handover and goal (horizontal side grasps)")
        show_side_grasps(robot, loaded_scene, evaluation)
    console.rule("pipeline")
    console.print(
        "[yellow]Built so far: robot model, kinematics, reachability map, task evaluation, handover pose selection, "
        "collision checking, analytic and numeric IK, collision-free IK.[/] "
        "Not yet built: grasp sampling (Algorithms 1 and 2), IK-BiRRT paths, time parameterisation, simulation."
    )


def side_grasp(position, yaw: float) -> np.ndarray:
    """A TCP pose at ``position`` approaching horizontally at heading ``yaw``, fingers closing horizontally."""
    approach = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    closing = np.array([-np.sin(yaw), np.cos(yaw), 0.0])
    pose = np.eye(4)
    pose[:3, :3] = np.column_stack([np.cross(closing, approach), closing, approach])
    pose[:3, 3] = position
    return pose


def show_side_grasps(robot: Robot, scene, evaluation) -> None:
    """Collision-free IK for side grasps of the object at the start (first arm), the handover
    (both arms) and the goal (second arm): the grasp stage's inputs, before grasp sampling exists."""
    from ._core import IkError
    from .collision import CollisionChecker

    checker = CollisionChecker(robot, scene)
    first, second = ("left", "right") if evaluation.strategy == "handover_left_to_right" else ("right", "left")
    table = Table()
    for column in ("pose", "arm", "side grasps with a collision-free IK (of 16 headings)", "best manipulability"):
        table.add_column(column)
    for label, position, arm in (
        ("start", scene.start.position, first),
        ("handover", evaluation.handover_candidates[0].position, first),
        ("handover", evaluation.handover_candidates[0].position, second),
        ("goal", scene.goal.position, second),
    ):
        found = []
        for yaw in np.linspace(-np.pi, np.pi, 16, endpoint=False):
            try:
                found.append(checker.ik(arm, side_grasp(position, yaw), max_solutions=1)[0][1])
            except IkError:
                pass
        table.add_row(label, arm, str(len(found)), f"{max(found):.4f}" if found else "-")
    console.print(table)


def main() -> None:
    from ._core import TwohandsError

    try:
        app()
    except (TwohandsError, FileNotFoundError, ValueError) as error:
        console.print(f"[red]error:[/] {error}")
        raise SystemExit(2) from None


if __name__ == "__main__":
    main()
