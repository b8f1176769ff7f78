"""PNG pictures of a reachability map: slices and projections, with the robot and the scene drawn in."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Optional

import numpy as np
from numpy.typing import NDArray

from ..reach import ReachabilityMap
from ..robot import Robot
from ..scene import Scene

LAYERS = ("left", "right", "both")


def _layer(reach_map: ReachabilityMap, layer: str) -> NDArray[np.float64]:
    if layer != "both":
        return reach_map.manipulability(layer)
    left, right = reach_map.manipulability("left"), reach_map.manipulability("right")
    # The paper's handover criterion: the mean of the two arms, where both reach.
    return np.where((left > 0) & (right > 0), 0.5 * (left + right), 0.0)


def _boxes(robot: Robot, scene: Optional[Scene]) -> list[tuple[str, NDArray[np.float64], NDArray[np.float64]]]:
    """World-axis bounding boxes (label, lower, upper) of the torso links and of the scene's obstacles."""
    arm_links = {name for arm in robot.arms.values() for name in arm.link_names[1:]}
    arm_links |= {name for arm in robot.arms.values() for name in arm.gripper_links}
    poses = robot.link_poses()
    boxes = []
    for link, pose in poses.items():
        if link in arm_links:
            continue
        for geometry in robot.link_geometry(link):
            corners = _local_corners(geometry)
            if corners is None:
                continue
            world = (pose @ geometry.origin @ np.c_[corners, np.ones(len(corners))].T).T[:, :3]
            boxes.append(("robot", world.min(axis=0), world.max(axis=0)))
    if scene is not None:
        for obstacle in scene.obstacles:
            corners = _local_corners(obstacle.shape)
            if corners is None:
                continue
            world = (obstacle.pose.matrix() @ np.c_[corners, np.ones(len(corners))].T).T[:, :3]
            boxes.append((obstacle.name, world.min(axis=0), world.max(axis=0)))
    return boxes


def _local_corners(shape: Any) -> Optional[NDArray[np.float64]]:
    """The corners of a shape's box in its frame: a link's ``LinkGeometry`` or a scene shape model
    (both name their fields alike); None for a mesh."""
    kind = shape.type
    if kind == "box":
        half = np.asarray(shape.size) / 2
    elif kind in ("cylinder", "capsule"):
        extra = shape.radius if kind == "capsule" else 0.0
        half = np.array([shape.radius, shape.radius, shape.length / 2 + extra])
    elif kind == "sphere":
        half = np.full(3, shape.radius)
    else:
        return None
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)
    return signs * half


def _draw(ax, image: NDArray[np.float64], extent: list[float], boxes, axes: tuple[int, int], points, vmax: float, title: str):
    from matplotlib.patches import Rectangle

    masked = np.ma.masked_where(image <= 0, image)
    artist = ax.imshow(masked.T, origin="lower", extent=extent, cmap="viridis", vmin=0, vmax=vmax, interpolation="nearest")
    for label, lower, upper in boxes:
        colour = "dimgray" if label == "robot" else "tab:red"
        ax.add_patch(Rectangle((lower[axes[0]], lower[axes[1]]), upper[axes[0]] - lower[axes[0]], upper[axes[1]] - lower[axes[1]], fill=False, lw=1.2, ec=colour))
        if label != "robot":
            ax.text(lower[axes[0]], upper[axes[1]], label, color=colour, fontsize=7, va="bottom")
    for label, point, marker in points:
        ax.plot(point[axes[0]], point[axes[1]], marker, color="white", mec="black", ms=7)
        ax.text(point[axes[0]], point[axes[1]], " " + label, fontsize=7, color="black")
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("xyz"[axes[0]] + " [m]")
    ax.set_ylabel("xyz"[axes[1]] + " [m]")
    ax.set_aspect("equal")
    return artist


def write_reach_plots(reach_map: ReachabilityMap, robot: Robot, out_dir: str | Path, scene: Optional[Scene] = None) -> list[Path]:
    """Writes slices_horizontal.png, slices_vertical.png and projections.png to ``out_dir``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    centres = reach_map.voxel_centres()
    lower, res = reach_map.origin, reach_map.resolution
    upper = lower + np.array(reach_map.dims) * res
    layers = {name: _layer(reach_map, name) for name in LAYERS}
    vmax = max(float(layers["left"].max()), float(layers["right"].max()), 1e-9)
    boxes = _boxes(robot, scene)
    points = []
    if scene is not None:
        points = [("start", scene.start.position, "o"), ("goal", scene.goal.position, "s")]
    written = []

    def figure(rows: list[tuple[str, tuple[int, int], callable]], name: str, suptitle: str) -> None:
        fig, axes = plt.subplots(len(rows), 3, figsize=(13, 4.2 * len(rows)), squeeze=False)
        artist = None
        for r, (row_title, plane_axes, take) in enumerate(rows):
            extent = [lower[plane_axes[0]], upper[plane_axes[0]], lower[plane_axes[1]], upper[plane_axes[1]]]
            for c, layer in enumerate(LAYERS):
                artist = _draw(axes[r][c], take(layers[layer]), extent, boxes, plane_axes, points, vmax, f"{layer}: {row_title}")
        fig.colorbar(artist, ax=axes, shrink=0.6, label="mean manipulability sqrt(det(J Jᵀ))")
        fig.suptitle(suptitle)
        path = out / name
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)

    def at(axis: int, value: float) -> int:
        return int(np.clip(np.searchsorted(centres[axis], value) , 0, reach_map.dims[axis] - 1))

    heights = [0.74, 0.86, 1.0] if scene is None else sorted({round(scene.goal.position[2], 3), round(scene.start.position[2], 3), 1.0})
    figure(
        [(f"z = {centres[2][at(2, z)]:.3f} m (top view)", (0, 1), lambda m, k=at(2, z): m[:, :, k]) for z in heights],
        "slices_horizontal.png",
        f"Reachability map, horizontal slices ({reach_map.samples_per_arm:,} samples/arm, {res} m voxels)",
    )
    x_value = 0.45 if scene is None else float(np.mean([scene.start.position[0], scene.goal.position[0]]))
    figure(
        [
            (f"x = {centres[0][at(0, x_value)]:.3f} m (front view)", (1, 2), lambda m: m[at(0, x_value), :, :]),
            (f"y = {centres[1][at(1, 0.0)]:.3f} m (side view)", (0, 2), lambda m: m[:, at(1, 0.0), :]),
        ],
        "slices_vertical.png",
        "Reachability map, vertical slices",
    )
    figure(
        [
            ("max over z (top view)", (0, 1), lambda m: m.max(axis=2)),
            ("max over x (front view)", (1, 2), lambda m: m.max(axis=0)),
            ("max over y (side view)", (0, 2), lambda m: m.max(axis=1)),
        ],
        "projections.png",
        "Reachability map, projections (maximum along the viewing axis)",
    )
    return written
