"""The viewer (twohands.viz): what it shows at each time, what its toggles draw, its server, and the
page in headless Chromium showing the robot."""

from __future__ import annotations

import os
import socket
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest

import twohands
from twohands.cli import app
from twohands.collision import CollisionChecker
from twohands.grasp import grasp_set
from twohands.plan import Pose
from twohands.viz import ViewedTask, Viewer, ViewerSettings, overlays, start_viewer
from twohands.viz import viewer as viewer_module
from twohands.viz.geometry import link_meshes
from twohands.viz.timeline import PlanTimeline
from twohands.viz.viewer import free_port

CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--headless=new",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
]
#: The browser's window; the GUI panel floats over the right of it.
WIDTH, HEIGHT = 800, 600
PANEL_WIDTH = 340
CAMERA_POSITION, CAMERA_LOOK_AT = np.array(viewer_module.CAMERA_POSITION), np.array(viewer_module.CAMERA_LOOK_AT)


@pytest.fixture(scope="module")
def plan(default_robot: twohands.Robot, default_map: twohands.ReachabilityMap) -> twohands.Plan:
    return twohands.plan_task(twohands.Scene.default(), robot=default_robot, reach_map=default_map)


@pytest.fixture(scope="module")
def task(plan: twohands.Plan, default_robot: twohands.Robot) -> ViewedTask:
    return ViewedTask.from_plan(plan, default_robot)


@pytest.fixture(scope="module")
def timeline(task: ViewedTask) -> PlanTimeline:
    assert task.plan is not None
    return PlanTimeline(task.plan, task.robot)


# ---- the timeline -----------------------------------------------------------------------------
def test_the_object_rests_at_the_start_rides_in_the_hand_and_ends_at_the_goal(plan: twohands.Plan, timeline: PlanTimeline) -> None:
    assert plan.strategy.startswith("handover"), "the default task is a handover (Fig. 1)"
    first, last = min(plan.holds, key=lambda h: h.t_start), max(plan.holds, key=lambda h: h.t_end)
    np.testing.assert_allclose(timeline.object_pose(timeline.start_time), plan.task.start.matrix(), atol=1e-12)
    np.testing.assert_allclose(timeline.object_pose(0.5 * first.t_start), plan.task.start.matrix(), atol=1e-12)
    # In the hand: the TCP pose composed with object_in_tcp, mid-carry.
    t = 0.5 * (first.t_start + first.t_end)
    np.testing.assert_allclose(timeline.object_pose(t), timeline.tcp_pose(first.arm, t) @ first.object_in_tcp.matrix(), atol=1e-12)
    assert np.linalg.norm(timeline.object_pose(t)[:3, 3] - plan.task.start.position) > 0.05, "the carried object moved"
    # Put down at the goal (within the plan's tolerances), and left there.
    end = timeline.object_pose(timeline.end_time)
    assert last.t_end < timeline.end_time
    np.testing.assert_allclose(end[:3, 3], plan.task.goal.position, atol=0.01)
    np.testing.assert_allclose(timeline.object_pose(0.5 * (last.t_end + timeline.end_time)), end, atol=1e-12)


def test_configurations_interpolate_the_samples_and_the_motions_are_named(plan: twohands.Plan, timeline: PlanTimeline) -> None:
    trajectory = plan.trajectory
    assert trajectory is not None
    columns = [timeline.robot.joint_names.index(name) for name in trajectory.joint_names]
    i = len(trajectory.time) // 2
    t = 0.5 * (trajectory.time[i] + trajectory.time[i + 1])
    expected = 0.5 * (np.array(trajectory.position[i]) + np.array(trajectory.position[i + 1]))
    np.testing.assert_allclose(timeline.configuration(t)[columns], expected, atol=1e-12)
    np.testing.assert_allclose(timeline.configuration(-5.0)[columns], trajectory.position[0])
    segment = plan.segments[len(plan.segments) // 2]
    assert segment.name in timeline.segments(0.5 * (segment.t_start + segment.t_end))
    assert timeline.segments(timeline.end_time + 1.0) == []


def test_a_hand_edited_plan_views_as_written(plan: twohands.Plan, default_robot: twohands.Robot) -> None:
    """The viewer reads the plan file: a hold's object_in_tcp moved by 5 cm moves the carried object so."""
    hold = plan.holds[0]
    shifted = hold.object_in_tcp.matrix()
    shifted[:3, 3] += shifted[:3, 2] * 0.05
    edited = plan.model_copy(update={"holds": [hold.model_copy(update={"object_in_tcp": Pose.from_matrix(shifted)}), *plan.holds[1:]]})
    t = 0.5 * (hold.t_start + hold.t_end)
    original, moved = PlanTimeline(plan, default_robot).object_pose(t), PlanTimeline(edited, default_robot).object_pose(t)
    assert abs(np.linalg.norm(moved[:3, 3] - original[:3, 3]) - 0.05) < 1e-9


def test_a_plan_naming_a_joint_the_robot_lacks_is_refused(plan: twohands.Plan, default_robot: twohands.Robot) -> None:
    assert plan.trajectory is not None
    names = ["no_such_joint", *plan.trajectory.joint_names[1:]]
    edited = plan.model_copy(update={"trajectory": plan.trajectory.model_copy(update={"joint_names": names})})
    with pytest.raises(twohands.SceneError, match="no_such_joint"):
        PlanTimeline(edited, default_robot)


# ---- what the toggles draw --------------------------------------------------------------------
def test_every_visual_link_has_a_mesh(default_robot: twohands.Robot) -> None:
    meshes = link_meshes(default_robot)
    with_visuals = [link for link in default_robot.link_names if default_robot.link_geometry(link, "visual")]
    assert sorted(meshes) == sorted(with_visuals) and len(meshes) > 10
    vertices, triangles = meshes["torso"] if "torso" in meshes else next(iter(meshes.values()))
    assert triangles.max() < len(vertices)


def test_map_voxels_of_both_arms_are_where_each_arm_reaches(default_map: twohands.ReachabilityMap) -> None:
    left, _ = overlays.reach_voxels(default_map, "left")
    both, values = overlays.reach_voxels(default_map, "both")
    assert 0 < len(both) < len(left)
    assert default_map.reachable("left", both).all() and default_map.reachable("right", both).all()
    _, left_m, _ = default_map.query("left", both)
    _, right_m, _ = default_map.query("right", both)
    np.testing.assert_allclose(values, 0.5 * (left_m + right_m))
    colours = overlays.ramp_colours(values)
    assert colours.shape == (len(values), 3) and colours.dtype == np.uint8 and len(np.unique(colours, axis=0)) > 10


def test_the_chosen_handover_is_the_plans_and_candidates_are_ranked(task: ViewedTask, default_map: twohands.ReachabilityMap) -> None:
    assert task.plan is not None and task.plan.handover is not None
    view = overlays.handover_view(default_map, task.scene, task.plan)
    np.testing.assert_allclose(view.chosen, task.plan.handover.pose.matrix())
    scores = [c.score for c in view.selection.candidates]
    assert scores == sorted(scores, reverse=True) and view.selection.vicinity > 0
    before = overlays.handover_view(default_map, task.scene, None)
    np.testing.assert_allclose(before.chosen, view.selection.candidates[0].pose)


def test_the_plans_grasps_are_in_the_grasp_set_and_where_the_hands_take_the_object(task: ViewedTask, timeline: PlanTimeline) -> None:
    plan = task.plan
    assert plan is not None
    for used in plan.grasps:
        candidates = grasp_set(task.robot, used.arm, task.scene.object.shape.model_dump())
        distances = np.abs(candidates.tcp_in_object - used.tcp_in_object.matrix()).max(axis=(1, 2))
        assert distances.min() < 1e-6, f"the {used.arm} grasp is one of the set of {len(candidates)}"
        accepted = overlays.accepted_grasps(task.scene, plan, used.arm)
        hold = next(h for h in plan.holds if h.arm == used.arm)
        # Where the grasp is drawn taken is where the hand is when its hold begins.
        np.testing.assert_allclose(accepted.tcp_poses[0], timeline.tcp_pose(used.arm, hold.t_start), atol=2e-3)
    glyphs = overlays.grasp_glyphs(accepted.tcp_poses, accepted.widths)
    assert glyphs.shape == (5 * len(accepted.widths), 2, 3)


def test_feasible_grasps_are_the_sampled_ones_the_arm_can_take(task: ViewedTask) -> None:
    """At the start, the grasps drawn as feasible are those of the set with a collision-free IK there."""
    start = task.scene.start.matrix()
    sampled = overlays.sampled_grasps(task.robot, task.scene, "left", start)
    feasible = overlays.feasible_grasps(CollisionChecker(task.robot, task.scene), task.scene, "left", start)
    assert 0 < len(feasible.widths) < len(sampled.widths)
    for pose in feasible.tcp_poses:
        assert np.abs(sampled.tcp_poses - pose).max(axis=(1, 2)).min() < 1e-9


def test_grasp_sets_name_what_they_lack(default_robot: twohands.Robot, baxter: twohands.Robot) -> None:
    with pytest.raises(twohands.TwohandsError, match="arms.right.gripper"):
        grasp_set(baxter, "right", {"type": "sphere", "radius": 0.03})
    with pytest.raises(twohands.TwohandsError, match="middle"):
        grasp_set(default_robot, "middle", {"type": "sphere", "radius": 0.03})
    assert len(grasp_set(default_robot, "left", {"type": "sphere", "radius": 0.5})) == 0, "wider than the jaws open"


def test_a_segment_frame_runs_along_the_segment() -> None:
    start, goal = np.array([0.5, 0.5, 0.9]), np.array([0.1, -0.7, 0.7])
    pose = overlays.segment_frame(start, goal)
    np.testing.assert_allclose(pose[:3, 2], (goal - start) / np.linalg.norm(goal - start))
    np.testing.assert_allclose(pose[:3, :3].T @ pose[:3, :3], np.eye(3), atol=1e-12)
    np.testing.assert_allclose(pose[:3, 3], 0.5 * (start + goal))


# ---- the server -------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def viewer(task: ViewedTask, default_map: twohands.ReachabilityMap):
    # Software WebGL takes many seconds over an environment map; the lights alone are what the test needs.
    running = start_viewer(task, ViewerSettings(environment_map=False), reach_map=default_map)
    yield running
    running.stop()


def test_the_server_serves_its_page_on_localhost(viewer: Viewer) -> None:
    assert viewer.url.startswith("http://127.0.0.1:")
    with urllib.request.urlopen(viewer.url, timeout=10) as response:
        assert response.status == 200
        assert "<div id=\"root\">" in response.read().decode()


def test_every_toggle_draws(viewer: Viewer) -> None:
    """Each overlay is drawn when first shown, without an error, and hidden again."""
    for name in ("handover", "vicinity", "grasps left", "grasps right"):
        viewer.toggles[name].value = True
        assert viewer._drawn[name].visible
        viewer.toggles[name].value = False
        assert not viewer._drawn[name].visible
    for layer in overlays.MAP_LAYERS:
        viewer.map_layer.value = layer
        assert viewer._drawn[f"map {layer}"].visible
    viewer.map_layer.value = "off"
    assert not any(viewer._drawn[f"map {layer}"].visible for layer in overlays.MAP_LAYERS)


def test_the_player_plays(viewer: Viewer) -> None:
    assert viewer.time is not None and viewer.segment is not None
    viewer.time.value = viewer.time.min
    viewer.speed.value = "4"
    viewer.playing.value = True
    time.sleep(0.5)
    viewer.playing.value = False
    assert viewer.time.value > viewer.time.min + 0.5
    assert "**Motion:**" in viewer.segment.content


def test_a_taken_port_is_refused_and_a_free_one_is_found() -> None:
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        with pytest.raises(twohands.TwohandsError, match=f"port: {port} is in use"):
            free_port("127.0.0.1", port)
    assert free_port("127.0.0.1", None) > 0


def test_a_scene_views_before_planning(default_robot: twohands.Robot, default_map: twohands.ReachabilityMap) -> None:
    scene_path = Path(twohands.__file__).parent / "scenes" / "fig1_bottle_to_cart.yaml"
    task = ViewedTask.load(scene_path)
    assert task.plan is None
    running = start_viewer(ViewedTask.from_scene(task.scene, default_robot), reach_map=default_map)
    try:
        assert running.time is None
        np.testing.assert_allclose(running._object.position, task.scene.start.position, atol=1e-6)
        np.testing.assert_allclose(running._goal.position, task.scene.goal.position, atol=1e-6)
        running.toggles["handover"].value = True
        running.toggles["grasps left"].value = True
    finally:
        running.stop()


def test_an_infeasible_plan_views_with_the_robot_at_home(plan: twohands.Plan, default_robot: twohands.Robot) -> None:
    infeasible = plan.model_copy(update={"strategy": "infeasible", "trajectory": None, "holds": [], "segments": [], "grasps": [], "handover": None})
    running = start_viewer(ViewedTask.from_plan(infeasible, default_robot), ViewerSettings(environment_map=False))
    try:
        assert running.time is None
        np.testing.assert_allclose(running._object.position, plan.task.start.position, atol=1e-6)
        home = default_robot.link_poses()
        link = next(iter(running._links))
        np.testing.assert_allclose(running._links[link].position, home[link][:3, 3], atol=1e-6)
    finally:
        running.stop()


def test_view_command_serves_the_plan_file(tmp_path: Path, plan: twohands.Plan, monkeypatch: pytest.MonkeyPatch) -> None:
    from typer.testing import CliRunner

    served = []
    monkeypatch.setattr(Viewer, "wait", lambda self: (served.append(self.url), self.stop()))
    path = plan.save(tmp_path / "plan.json")
    result = CliRunner().invoke(app, ["view", str(path), "--port", str(free_port("127.0.0.1", None))])
    assert result.exit_code == 0, result.output
    assert served and served[0] in result.output.replace("\n", "")
    result = CliRunner().invoke(app, ["view", str(tmp_path / "missing.json")])
    assert result.exit_code != 0
    # `demo --view` plans, writes the plan, then serves it.
    result = CliRunner().invoke(app, ["demo", "--view", "--no-environment-map", "-o", str(tmp_path / "demo.json")])
    assert result.exit_code == 0, result.output
    assert len(served) == 2 and (tmp_path / "demo.json").is_file()


# ---- in the browser ---------------------------------------------------------------------------
def projected(points: np.ndarray) -> np.ndarray:
    """Pixel coordinates (N, 2) of world points seen from the test's camera (z up, vertical fov)."""
    forward = CAMERA_LOOK_AT - CAMERA_POSITION
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    relative = points - CAMERA_POSITION
    depth = relative @ forward
    focal = 0.5 * HEIGHT / np.tan(0.5 * viewer_module.CAMERA_FOV)
    return np.column_stack([0.5 * WIDTH + focal * (relative @ right) / depth, 0.5 * HEIGHT - focal * (relative @ up) / depth])


def settled_screenshot(page, ready, what: str, keep: Path) -> np.ndarray:
    """The page as RGB once ``ready(image)`` holds and two screenshots in a row agree (the scene
    has arrived and settled); else an error naming ``what``, the last picture kept at ``keep``."""
    import io

    from PIL import Image

    previous = None
    deadline = time.monotonic() + 30.0
    while time.monotonic() < deadline:
        png = page.screenshot()
        image = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=np.int16)
        if previous is not None and np.array_equal(image, previous) and ready(image):
            return image
        previous = image
        time.sleep(0.2)
    keep.write_bytes(png)
    raise AssertionError(f"within 30 s the page did not settle showing {what}; its last picture: {keep}")


def changed_pixels(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs(a - b).sum(axis=2) > 30


@pytest.fixture(scope="module")
def browser():
    if not CHROMIUM.exists():
        if os.environ.get("TWOHANDS_SKIP_BROWSER_TEST"):
            pytest.skip("TWOHANDS_SKIP_BROWSER_TEST is set and /usr/bin/chromium is missing")
        pytest.fail("/usr/bin/chromium is missing: `./dev test` installs it (apt-get install chromium); set TWOHANDS_SKIP_BROWSER_TEST=1 to skip")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        launched = playwright.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        yield launched
        launched.close()


def test_the_page_shows_the_robot_in_headless_chromium(browser, viewer: Viewer, tmp_path: Path) -> None:
    from playwright.sync_api import TimeoutError as PlaywrightTimeout

    viewer.time.value = viewer.time.min
    robot = viewer.task.robot
    poses = robot.link_poses(viewer.timeline.configuration(viewer.timeline.start_time))
    pixels = projected(np.array([poses[link][:3, 3] for link in robot.link_names if robot.link_geometry(link, "visual")]))
    inside = pixels[(pixels[:, 0] > 5) & (pixels[:, 0] < WIDTH - PANEL_WIDTH) & (pixels[:, 1] > 5) & (pixels[:, 1] < HEIGHT - 5)]
    assert len(inside) > 5, "the camera sees the robot's links"

    def at_links(mask: np.ndarray) -> float:
        """The share of the links' projections with a pixel of ``mask`` around them."""
        return float(np.mean([mask[int(y) - 4 : int(y) + 5, int(x) - 4 : int(x) + 5].any() for x, y in inside]))

    def sky_at_links(image: np.ndarray) -> np.ndarray:
        return ~changed_pixels(image, np.broadcast_to(image[180, 20], image.shape))

    page = browser.new_page(viewport={"width": WIDTH, "height": HEIGHT})
    try:
        page.goto(viewer.url)
        page.wait_for_selector("canvas", timeout=20_000)
        # viser's notice of software rendering covers the top left corner: closed, where it shows.
        try:
            page.locator(".mantine-Notification-closeButton").first.click(timeout=3000, force=True)
        except PlaywrightTimeout:
            pass
        # The scene has arrived when something other than sky lies at the links' projections.
        with_robot = settled_screenshot(page, lambda image: at_links(~sky_at_links(image)) > 0.8, "the scene", tmp_path / "scene.png")
        viewer.toggles["robot"].value = False
        without_robot = settled_screenshot(page, lambda image: changed_pixels(image, with_robot).mean() > 0.01, "the robot hidden", tmp_path / "hidden.png")
        viewer.toggles["robot"].value = True
        settled_screenshot(page, lambda image: changed_pixels(image, with_robot).mean() < 0.002, "the robot shown again", tmp_path / "again.png")
        if os.environ.get("TWOHANDS_VIEWER_SCREENSHOT"):
            for name in ("handover", "vicinity"):
                viewer.toggles[name].value = True
            viewer.time.value = viewer.time.min + 0.45 * (viewer.time.max - viewer.time.min)
            time.sleep(2.0)
            page.screenshot(path=os.environ["TWOHANDS_VIEWER_SCREENSHOT"])
    finally:
        page.close()
    # The robot is where the camera sees it: near the projection of each link's origin, hiding it changes pixels.
    changed = changed_pixels(with_robot, without_robot)
    assert at_links(changed) > 0.8, f"hiding the robot changed the pixels at {at_links(changed):.0%} of its links' projections"
    # Far from the robot (the sky at the left edge, below where the notice would be), nothing changed.
    assert not changed[160:200, :40].any()
