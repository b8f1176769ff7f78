"""A picture of the sphere model: what fast collision checks see, over the robot's true links."""

from __future__ import annotations

from pathlib import Path

from numpy.typing import ArrayLike

from ..collision import CollisionChecker


def write_sphere_model_plot(checker: CollisionChecker, q: ArrayLike, path: str | Path) -> Path:
    """Front and side views of the sphere model at ``q``: arm spheres, gripper spheres in another colour."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle

    names, centres, radii = checker.world_spheres(q)
    gripper = {body.name for body in checker.sphere_report() if body.gripper}
    fig, axes = plt.subplots(1, 2, figsize=(12, 6))
    for ax, (i, j, title) in zip(axes, ((1, 2, "front view (y–z)"), (0, 2, "side view (x–z)"))):
        for name, centre, radius in zip(names, centres, radii):
            colour = "tab:orange" if name in gripper else "tab:blue"
            ax.add_patch(Circle((centre[i], centre[j]), radius, fill=True, alpha=0.25, color=colour, lw=0))
        for link, pose in checker.robot.link_poses(checker.robot.full_configuration(*checker.arm_configurations(q))).items():
            ax.plot(pose[i, 3], pose[j, 3], ".", color="black", ms=3)
        ax.set_xlabel("xyz"[i] + " [m]")
        ax.set_ylabel("xyz"[j] + " [m]")
        ax.set_title(title)
        ax.set_aspect("equal")
        ax.autoscale_view()
    fig.suptitle(f"{checker.robot.name}: {len(radii)} spheres (blue: arm links, orange: gripper); dots: link origins")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
