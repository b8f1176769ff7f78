"""The interactive viewer (viser): a plan, or a scene before planning, in the browser.

It reads the plan file, the robot and the scene, and asks the reachability map, the handover
ranking and the grasp sets for what the toggles draw; nothing of the planner's internals, so a
plan made elsewhere or edited by hand views as well. Options and toggles: docs/viewer.md.
"""

from __future__ import annotations

import socket
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Optional, Union

import numpy as np
from numpy.typing import NDArray

from .._core import TwohandsError
from ..collision import CollisionChecker
from ..plan import Plan
from ..poses import matrix_to_quaternion
from ..reach import ReachabilityMap, ReachSettings
from ..robot import Robot
from ..scene import Scene, SceneError
from . import overlays
from .geometry import TriangleMesh, link_meshes, shape_mesh
from .timeline import PlanTimeline

DEFAULT_HOST = "127.0.0.1"
#: Tried first when no port is given; when it is taken, the next free one of PORT_RANGE after it.
DEFAULT_PORT = 8080
PORT_RANGE = 20
#: Frames a second of the player.
PLAYER_RATE = 30.0
SPEEDS = ("0.25", "0.5", "1", "2", "4")
#: The initial view: from the front, above the supports, the robot and the scene left of the GUI panel.
CAMERA_POSITION = (2.9, -0.2, 1.9)
CAMERA_LOOK_AT = (0.2, 0.45, 0.6)
#: Vertical field of view [rad].
CAMERA_FOV = float(np.radians(50.0))

TORSO_COLOUR = (205, 205, 210)
ARM_COLOURS = {"left": (70, 110, 190), "right": (190, 80, 70)}
GRIPPER_COLOUR = (60, 60, 66)
OBSTACLE_COLOUR = (176, 142, 104)
OBJECT_COLOUR = (40, 160, 90)
CHOSEN_COLOUR = (230, 30, 200)
LINE_COLOUR = (250, 170, 20)


@dataclass(frozen=True)
class ViewerSettings:
    host: str = DEFAULT_HOST
    #: None: DEFAULT_PORT, or the next free port after it.
    port: Optional[int] = None
    #: Light by an environment map (image-based lighting) besides the lights. A browser without a
    #: GPU (software WebGL) spends many seconds preparing it, so that it may be turned off.
    environment_map: bool = True


@dataclass(frozen=True)
class ViewedTask:
    """What the viewer shows: the robot and the scene, and the plan (None before planning)."""

    robot: Robot
    scene: Scene
    plan: Optional[Plan]

    @classmethod
    def from_plan(cls, plan: Plan, robot: Optional[Robot] = None) -> "ViewedTask":
        scene = Scene.from_dict(plan.scene, origin="plan.scene")
        robot = robot or scene.load_robot()
        if robot.name != plan.robot.name:
            raise SceneError(f"robot.name: the plan is for robot '{plan.robot.name}', its scene loads '{robot.name}'")
        return cls(robot, scene, plan)

    @classmethod
    def from_scene(cls, scene: Scene, robot: Optional[Robot] = None) -> "ViewedTask":
        return cls(robot or scene.load_robot(), scene, None)

    @classmethod
    def load(cls, path: Union[str, Path]) -> "ViewedTask":
        """A plan file (``.json``) or a scene file (``.yaml``, ``.yml``)."""
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"{path}: no such file")
        if path.suffix == ".json":
            return cls.from_plan(Plan.load(path))
        if path.suffix in (".yaml", ".yml"):
            return cls.from_scene(Scene.from_yaml(path))
        raise SceneError(f"{path}: expected a plan (.json) or a scene (.yaml), got a '{path.suffix}' file")


def free_port(host: str, port: Optional[int]) -> int:
    """``port`` when given (an error when it is taken), else the first free one from DEFAULT_PORT."""

    def free(candidate: int) -> bool:
        with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
            try:
                probe.bind((host, candidate))
            except OSError:
                return False
            return True

    if port is not None:
        if not 0 < port < 65536:
            raise TwohandsError(f"port: must be in 1..65535, got {port}")
        if not free(port):
            raise TwohandsError(f"port: {port} is in use on {host}; give another, or leave it out to take a free one")
        return port
    for candidate in range(DEFAULT_PORT, DEFAULT_PORT + PORT_RANGE):
        if free(candidate):
            return candidate
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.bind((host, 0))
        return int(probe.getsockname()[1])


def wxyz(pose: NDArray[np.float64]) -> tuple[float, float, float, float]:
    x, y, z, w = matrix_to_quaternion(pose[:3, :3])
    return (w, x, y, z)


class Viewer:
    """A running viewer. ``url`` is where it serves; ``stop()`` shuts it down. The GUI's handles
    are attributes (``time``, ``toggles``, ``map_layer``), so a test drives it as a user would."""

    def __init__(self, task: ViewedTask, settings: ViewerSettings = ViewerSettings(), reach_map: Optional[ReachabilityMap] = None) -> None:
        import viser

        self.task = task
        self.timeline = PlanTimeline(task.plan, task.robot) if task.plan is not None else None
        self._reach_map = reach_map
        self._map_lock = threading.Lock()
        self._checker: Optional[CollisionChecker] = None
        self._handover_view: Optional[overlays.HandoverView] = None
        self.host = settings.host
        self.server = viser.ViserServer(host=settings.host, port=free_port(settings.host, settings.port), label="twohands", verbose=False)
        self.port = self.server.get_port()
        self.server.scene.set_up_direction("+z")
        if not settings.environment_map:
            self.server.scene.configure_environment_map(None)
            # What the environment map gave: light from every side, brighter from above.
            self.server.scene.add_light_hemisphere("/sky", sky_color=(255, 255, 255), ground_color=(120, 120, 130), intensity=2.0)
        self.server.initial_camera.position = CAMERA_POSITION
        self.server.initial_camera.look_at = CAMERA_LOOK_AT
        self.server.initial_camera.fov = CAMERA_FOV
        self._stopped = threading.Event()
        self._drawn: dict[str, Any] = {}
        self._add_world()
        self._add_panels()
        self._add_toggles()
        self._add_player()
        self.show_time(self.timeline.start_time if self.timeline else 0.0)
        self._player = threading.Thread(target=self._play, name="twohands-viewer-player", daemon=True)
        self._player.start()

    @property
    def url(self) -> str:
        return f"http://{self.host}:{self.port}/"

    def stop(self) -> None:
        self._stopped.set()
        self._player.join(timeout=2.0)
        self.server.stop()

    def wait(self) -> None:
        """Blocks until Ctrl-C, then stops."""
        try:
            while not self._stopped.wait(0.5):
                pass
        except KeyboardInterrupt:
            pass
        finally:
            self.stop()

    # ---- the world ------------------------------------------------------------------------
    def _add_world(self) -> None:
        scene, robot = self.server.scene, self.task.robot
        scene.add_grid("/ground", width=4.0, height=4.0, cell_size=0.25, position=(0.0, 0.0, 0.0))
        self._robot_root = scene.add_frame("/robot", show_axes=False)
        colours = self._link_colours(robot)
        self._links = {
            link: scene.add_mesh_simple(f"/robot/{link}", vertices, triangles, color=colours.get(link, TORSO_COLOUR), flat_shading=False)
            for link, (vertices, triangles) in link_meshes(robot).items()
        }
        self._obstacles = scene.add_frame("/obstacles", show_axes=False)
        for obstacle in self.task.scene.obstacles:
            vertices, triangles = self._scene_shape(obstacle.shape)
            pose = obstacle.pose.matrix()
            scene.add_mesh_simple(f"/obstacles/{obstacle.name}", vertices, triangles, color=OBSTACLE_COLOUR, position=pose[:3, 3], wxyz=wxyz(pose))
        vertices, triangles = self._scene_shape(self.task.scene.object.shape)
        self._object = scene.add_mesh_simple("/object", vertices, triangles, color=OBJECT_COLOUR)
        goal = overlays.object_places(self.task.scene, self.task.plan)["goal"]
        self._goal = scene.add_mesh_simple("/goal", vertices, triangles, color=OBJECT_COLOUR, opacity=0.3, position=goal[:3, 3], wxyz=wxyz(goal))

    def _scene_shape(self, shape: Any) -> TriangleMesh:
        fields = shape.model_dump()
        return shape_mesh(fields.pop("type"), fields, self.task.scene.base_dir)

    @staticmethod
    def _link_colours(robot: Robot) -> dict[str, tuple[int, int, int]]:
        colours = {}
        for name, arm in robot.arms.items():
            colours.update({link: ARM_COLOURS[name] for link in arm.link_names[1:]})
            colours.update({link: GRIPPER_COLOUR for link in arm.gripper_links})
        return colours

    def show_time(self, t: float) -> None:
        """Puts the robot and the object where the plan has them at ``t``."""
        q = self.timeline.configuration(t) if self.timeline else self.task.robot.full_configuration()
        poses = self.task.robot.link_poses(q)
        object_pose = self.timeline.object_pose(t) if self.timeline else self.task.scene.start.matrix()
        with self.server.atomic():
            for link, handle in self._links.items():
                handle.position, handle.wxyz = poses[link][:3, 3], wxyz(poses[link])
            self._object.position, self._object.wxyz = object_pose[:3, 3], wxyz(object_pose)
        if self.timeline is not None and self.segment is not None:
            text = "**Motion:** " + (" · ".join(self.timeline.segments(t)) or "—")
            if self.segment.content != text:
                self.segment.content = text

    # ---- panels ---------------------------------------------------------------------------
    def _add_panels(self) -> None:
        gui, plan = self.server.gui, self.task.plan
        with gui.add_folder("Plan"):
            if plan is None:
                gui.add_markdown(f"**Scene** `{self.task.scene.name}`, before planning: the robot at home, the object at its start, its goal a ghost.")
            else:
                gui.add_markdown(plan_summary(plan))
        if plan is not None:
            with gui.add_folder("Timings", expand_by_default=False):
                gui.add_markdown(timings_table(plan))
            with gui.add_folder("Rejected options", expand_by_default=False):
                gui.add_markdown(report_text(plan))

    # ---- toggles --------------------------------------------------------------------------
    def _add_toggles(self) -> None:
        gui = self.server.gui
        self.toggles: dict[str, Any] = {}
        with gui.add_folder("Show"):
            for name, node in (("robot", self._robot_root), ("obstacles", self._obstacles), ("object", self._object), ("goal", self._goal)):
                self.toggles[name] = self._toggle(name, True, lambda visible, node=node: setattr(node, "visible", visible))
            self.map_layer = gui.add_dropdown("reachability map", ("off", *overlays.MAP_LAYERS), initial_value="off")
            self.map_layer.on_update(lambda _: self._show_map(self.map_layer.value))
            self.map_legend = gui.add_markdown("", visible=False)
            self.toggles["handover"] = self._toggle("handover candidates", False, lambda visible: self._show("handover", visible, self._draw_handover))
            self.toggles["vicinity"] = self._toggle("start–goal vicinity", False, lambda visible: self._show("vicinity", visible, self._draw_vicinity))
            for arm in ("left", "right"):
                self.toggles[f"grasps {arm}"] = self._toggle(
                    f"grasps: {arm} arm", False, lambda visible, arm=arm: self._show(f"grasps {arm}", visible, lambda: self._draw_grasps(arm))
                )

    def _toggle(self, label: str, initial: bool, apply: Callable[[bool], None]) -> Any:
        handle = self.server.gui.add_checkbox(label, initial_value=initial)
        handle.on_update(lambda _: apply(handle.value))
        return handle

    def _show(self, name: str, visible: bool, draw: Callable[[], Any]) -> None:
        """Shows or hides an overlay, drawing it the first time it is shown."""
        if visible and name not in self._drawn:
            self._drawn[name] = draw()
        if name in self._drawn:
            self._drawn[name].visible = visible

    def reach_map(self) -> ReachabilityMap:
        """The map the planner used (the scene's seed, default settings), from the cache; built on first use."""
        with self._map_lock:
            if self._reach_map is None:
                print("viewer: loading the reachability map (built and cached on first use: minutes)")
                seed = self.task.scene.planner.seed
                self._reach_map = ReachabilityMap.for_robot(self.task.robot, ReachSettings(seed=seed), progress=False)
            return self._reach_map

    def checker(self) -> CollisionChecker:
        """The scene's collision checker, made on first use (the feasible grasps)."""
        if self._checker is None:
            self._checker = CollisionChecker(self.task.robot, self.task.scene)
        return self._checker

    def handover_view(self) -> overlays.HandoverView:
        """The handover candidates of the task and the chosen pose, ranked once."""
        if self._handover_view is None:
            self._handover_view = overlays.handover_view(self.reach_map(), self.task.scene, self.task.plan)
        return self._handover_view

    def _show_map(self, layer: str) -> None:
        for name in overlays.MAP_LAYERS:
            if f"map {name}" in self._drawn:
                self._drawn[f"map {name}"].visible = False
        self.map_legend.visible = layer != "off"
        if layer != "off":
            self._show(f"map {layer}", True, lambda: self._draw_map(layer))  # type: ignore[arg-type]

    def _draw_map(self, layer: overlays.MapLayer) -> Any:
        reach_map = self.reach_map()
        top = max(float(reach_map.manipulability(arm).max()) for arm in ("left", "right"))
        centres, values = overlays.reach_voxels(reach_map, layer)
        self.map_legend.content = (
            f"{len(values):,} voxels of {reach_map.resolution * 100:g} cm; colour: average manipulability, "
            f"dark blue 0 → yellow {top:.3f}"
        )
        colours = overlays.ramp_colours(values, top)
        return self.server.scene.add_point_cloud(f"/map/{layer}", centres, colours, point_size=0.6 * reach_map.resolution, point_shape="square")

    def _draw_handover(self) -> Any:
        scene = self.server.scene
        view = self.handover_view()
        root = scene.add_frame("/handover", show_axes=False)
        candidates = view.selection.candidates
        if candidates:
            scores = np.array([c.score for c in candidates])
            positions = np.array([c.position for c in candidates])
            scene.add_point_cloud("/handover/candidates", positions, overlays.ramp_colours(scores), point_size=0.02, point_shape="circle")
            scene.add_label("/handover/best", "#1", position=positions[0] + (0.0, 0.0, 0.03))
        if view.chosen is not None:
            scene.add_icosphere("/handover/chosen", radius=0.025, color=CHOSEN_COLOUR, position=view.chosen[:3, 3])
            scene.add_frame("/handover/chosen_frame", axes_length=0.1, axes_radius=0.005, position=view.chosen[:3, 3], wxyz=wxyz(view.chosen))
            scene.add_label("/handover/chosen_label", "handover", position=view.chosen[:3, 3] + (0.0, 0.0, 0.06))
        return root

    def _draw_vicinity(self) -> Any:
        scene = self.server.scene
        places = overlays.object_places(self.task.scene, self.task.plan)
        start, goal = places["start"][:3, 3], places["goal"][:3, 3]
        root = scene.add_frame("/vicinity", show_axes=False)
        scene.add_line_segments("/vicinity/line", np.array([[start, goal]]), LINE_COLOUR, thickness=0.008)
        radius = self.handover_view().selection.vicinity
        pose = overlays.segment_frame(start, goal)
        vertices, triangles = shape_mesh("capsule", {"radius": radius, "length": float(np.linalg.norm(goal - start))})
        scene.add_mesh_simple("/vicinity/tube", vertices, triangles, color=LINE_COLOUR, opacity=0.15, position=pose[:3, 3], wxyz=wxyz(pose))
        return root

    def _draw_grasps(self, arm: str) -> Any:
        scene = self.server.scene
        root = scene.add_frame(f"/grasps/{arm}", show_axes=False)
        light = tuple(int(0.5 * c + 0.5 * 255) for c in ARM_COLOURS[arm])
        for place, pose in overlays.object_places(self.task.scene, self.task.plan).items():
            sampled = overlays.sampled_grasps(self.task.robot, self.task.scene, arm, pose)
            if len(sampled.widths):
                scene.add_line_segments(f"/grasps/{arm}/sampled_{place}", overlays.grasp_glyphs(sampled.tcp_poses, sampled.widths), light, thickness=0.002)
            if place in ("start", "goal"):
                feasible = overlays.feasible_grasps(self.checker(), self.task.scene, arm, pose)
                if len(feasible.widths):
                    glyphs = overlays.grasp_glyphs(feasible.tcp_poses, feasible.widths)
                    scene.add_line_segments(f"/grasps/{arm}/feasible_{place}", glyphs, ARM_COLOURS[arm], thickness=0.003)
        if self.task.plan is not None:
            accepted = overlays.accepted_grasps(self.task.scene, self.task.plan, arm)
            if len(accepted.widths):
                scene.add_line_segments(f"/grasps/{arm}/accepted", overlays.grasp_glyphs(accepted.tcp_poses, accepted.widths), ARM_COLOURS[arm], thickness=0.006)
                for i, pose in enumerate(accepted.tcp_poses):
                    scene.add_frame(f"/grasps/{arm}/accepted_{i}", axes_length=0.06, axes_radius=0.003, position=pose[:3, 3], wxyz=wxyz(pose))
        return root

    # ---- the player -----------------------------------------------------------------------
    def _add_player(self) -> None:
        gui = self.server.gui
        timeline = self.timeline
        with gui.add_folder("Timeline"):
            if timeline is None or timeline.duration <= 0:
                gui.add_markdown("No trajectory: " + ("the task is infeasible." if self.task.plan else "plan the scene to see one."))
                self.time = self.segment = None
                return
            self.time = gui.add_slider("time [s]", min=timeline.start_time, max=timeline.end_time, step=0.01, initial_value=timeline.start_time)
            self.time.on_update(lambda _: self.show_time(self.time.value))
            self.playing = gui.add_checkbox("play", initial_value=False)
            self.speed = gui.add_dropdown("speed", SPEEDS, initial_value="1")
            self.segment = gui.add_markdown("")

    def _play(self) -> None:
        period = 1.0 / PLAYER_RATE
        last = time.perf_counter()
        while not self._stopped.wait(period):
            now = time.perf_counter()
            step, last = now - last, now
            if self.time is None or not self.playing.value:
                continue
            assert self.timeline is not None
            t = self.time.value + step * float(self.speed.value)
            # Loops: past the end, it starts over.
            self.time.value = self.timeline.start_time if t > self.timeline.end_time else t


def plan_summary(plan: Plan) -> str:
    lines = [f"**Strategy:** `{plan.strategy}`", "", f"**Reason:** {plan.reason}"]
    if plan.handover is not None:
        m = plan.handover.manipulability
        lines += ["", f"**Handover** at {np.round(plan.handover.pose.position, 3).tolist()} m, manipulability left {m.left:.3f}, right {m.right:.3f}"]
    for grasp in plan.grasps:
        lines += ["", f"**Grasp** {grasp.arm} at the {grasp.at}: width {grasp.width * 100:.1f} cm, manipulability {grasp.manipulability[0]:.3f} → {grasp.manipulability[1]:.3f}"]
    if plan.trajectory is not None:
        lines += ["", f"**Trajectory:** {plan.trajectory.duration:.2f} s, {len(plan.trajectory.time)} samples"]
    return "\n".join(lines)


def timings_table(plan: Plan) -> str:
    rows = "\n".join(f"| {stage} | {seconds * 1000:.1f} |" for stage, seconds in plan.timing.stages.items())
    return f"| stage | ms |\n|---|---:|\n{rows}\n| **total** | **{plan.timing.total_s * 1000:.1f}** |"


def report_text(plan: Plan) -> str:
    if not plan.report:
        return "None."
    return "\n\n".join(f"**{stage}**: " + ", ".join(f"{reason} {count}" for reason, count in reasons.items()) for stage, reasons in plan.report.items())


def start_viewer(source: Union[Plan, Scene, ViewedTask], settings: ViewerSettings = ViewerSettings(), reach_map: Optional[ReachabilityMap] = None) -> Viewer:
    """Starts the viewer on a plan or a scene and returns at once (the server runs in threads);
    ``viewer.stop()`` ends it. ``reach_map`` saves loading the map when the caller has it."""
    if isinstance(source, Plan):
        source = ViewedTask.from_plan(source)
    elif isinstance(source, Scene):
        source = ViewedTask.from_scene(source)
    return Viewer(source, settings, reach_map)
