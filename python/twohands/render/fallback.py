"""The renderer that needs no GL: the model's visible geoms as triangles, shaded (Lambert, a key
light and a headlight), culled, sorted far to near and painted by matplotlib's Agg in one call per
frame (the painter's algorithm; the triangles are small enough that its order errors do not show)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ..sim.model import COLLISION_GROUP
from .camera import CameraSettings, camera_frame, project

if TYPE_CHECKING:
    from ..sim.model import SimModel

#: Facets around a cylinder, capsule or sphere.
SEGMENTS = 20
#: Floor tiles per side (the checker of MuJoCo's floor material).
TILES = 12
KEY_LIGHT = np.array([0.45, 0.3, 0.85]) / np.linalg.norm([0.45, 0.3, 0.85])
AMBIENT, KEY, HEAD = 0.35, 0.45, 0.3
BACKGROUND = (0.86, 0.89, 0.93)
FLOOR_COLOURS = (np.array([0.82, 0.82, 0.8]), np.array([0.74, 0.74, 0.72]))


def _box(half: NDArray[np.float64]) -> NDArray[np.float64]:
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=np.float64) * half
    # Each face as two triangles, counter-clockwise seen from outside.
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    return np.array([[corners[a], corners[b], corners[c]] for q in quads for a, b, c in ((q[0], q[1], q[2]), (q[0], q[2], q[3]))])


def _revolved(profile: NDArray[np.float64]) -> NDArray[np.float64]:
    """Triangles of the surface swept by a (radius, z) profile (from bottom to top) about z."""
    angles = np.linspace(0, 2 * np.pi, SEGMENTS + 1)
    rings = np.array([[[r * np.cos(a), r * np.sin(a), z] for a in angles] for r, z in profile])
    triangles = []
    for i in range(len(profile) - 1):
        for j in range(SEGMENTS):
            a, b, c, d = rings[i, j], rings[i, j + 1], rings[i + 1, j + 1], rings[i + 1, j]
            triangles += [[a, b, c], [a, c, d]]
    return np.array(triangles)


def _sphere_profile(radius: float, centre: float, lower: bool) -> list[tuple[float, float]]:
    angles = np.linspace(-np.pi / 2, 0, SEGMENTS // 2 + 1) if lower else np.linspace(0, np.pi / 2, SEGMENTS // 2 + 1)
    return [(radius * np.cos(a), centre + radius * np.sin(a)) for a in angles]


def geom_triangles(model, geom: int) -> NDArray[np.float64]:
    """The triangles (n, 3, 3) of a geom in its own frame, facing out."""
    import mujoco

    kind, size = model.geom_type[geom], model.geom_size[geom]
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        return _box(size)
    if kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
        r, h = size[0], size[1]
        return _revolved(np.array([(0.0, -h), (r, -h), (r, h), (0.0, h)]))
    if kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
        r, h = size[0], size[1]
        return _revolved(np.array(_sphere_profile(r, -h, True) + _sphere_profile(r, h, False)))
    if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        return _revolved(np.array(_sphere_profile(size[0], 0.0, True) + _sphere_profile(size[0], 0.0, False)[1:]))
    if kind == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
        unit = _revolved(np.array(_sphere_profile(1.0, 0.0, True) + _sphere_profile(1.0, 0.0, False)[1:]))
        return unit * size
    if kind == mujoco.mjtGeom.mjGEOM_MESH:
        mesh = model.geom_dataid[geom]
        vertices = model.mesh_vert[model.mesh_vertadr[mesh] : model.mesh_vertadr[mesh] + model.mesh_vertnum[mesh]]
        faces = model.mesh_face[model.mesh_faceadr[mesh] : model.mesh_faceadr[mesh] + model.mesh_facenum[mesh]]
        return np.asarray(vertices, dtype=np.float64)[faces]
    raise ValueError(f"geom {geom}: the fallback renderer draws no geom of type {kind}")


def _floor(model, geom: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The floor plane as a checker of tiles: triangles and their colours."""
    half = model.geom_size[geom][0] or 3.0
    edges = np.linspace(-half, half, TILES + 1)
    triangles, colours = [], []
    for i in range(TILES):
        for j in range(TILES):
            x0, x1, y0, y1 = edges[i], edges[i + 1], edges[j], edges[j + 1]
            a, b, c, d = (x0, y0, 0.0), (x1, y0, 0.0), (x1, y1, 0.0), (x0, y1, 0.0)
            triangles += [[a, b, c], [a, c, d]]
            colours += [FLOOR_COLOURS[(i + j) % 2]] * 2
    return np.array(triangles), np.array(colours)


class PainterRenderer:
    """Renders a model's visible geoms (the groups a MuJoCo render shows) without GL."""

    backend = "fallback"

    def __init__(self, sim: "SimModel", camera: CameraSettings, width: int, height: int) -> None:
        import mujoco
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        self.sim, self.camera, self.width, self.height = sim, camera, width, height
        model = sim.model
        self.data = mujoco.MjData(model)
        pieces, owners, colours = [], [], []
        for geom in range(model.ngeom):
            rgba = model.geom_rgba[geom]
            if model.geom_group[geom] == COLLISION_GROUP or rgba[3] == 0:
                continue
            if model.geom_type[geom] == mujoco.mjtGeom.mjGEOM_PLANE:
                triangles, shades = _floor(model, geom)
            else:
                triangles = geom_triangles(model, geom)
                material = model.geom_matid[geom]
                colour = model.mat_rgba[material][:3] if material >= 0 else rgba[:3]
                shades = np.repeat(colour[None, :], len(triangles), axis=0)
            pieces.append(triangles)
            colours.append(shades)
            owners.append(np.full(len(triangles), geom))
        self.local = np.concatenate(pieces)
        self.owner = np.concatenate(owners)
        self.colour = np.concatenate(colours)
        self.figure = Figure(figsize=(width / 100, height / 100), dpi=100, facecolor=BACKGROUND)
        self.canvas = FigureCanvasAgg(self.figure)
        self.axes = self.figure.add_axes((0, 0, 1, 1))
        self.axes.set_xlim(0, width)
        self.axes.set_ylim(height, 0)
        self.axes.set_axis_off()
        self.collection = None

    def render(self, qpos: NDArray[np.float64]) -> NDArray[np.uint8]:
        import mujoco
        from matplotlib.collections import PolyCollection

        self.data.qpos[:] = qpos
        mujoco.mj_kinematics(self.sim.model, self.data)
        rotation = self.data.geom_xmat[self.owner].reshape(-1, 3, 3)
        world = np.einsum("tij,tvj->tvi", rotation, self.local) + self.data.geom_xpos[self.owner][:, None, :]
        normals = np.cross(world[:, 1] - world[:, 0], world[:, 2] - world[:, 0])
        lengths = np.linalg.norm(normals, axis=1)
        normals = normals / np.where(lengths > 0, lengths, 1.0)[:, None]
        position, forward, _, _ = camera_frame(self.camera)
        towards_eye = position - world.mean(axis=1)
        facing = np.einsum("ti,ti->t", normals, towards_eye) > 0
        pixels, depth = project(world, self.camera, self.width, self.height)
        keep = facing & (lengths > 0) & (depth.min(axis=1) > 0.05)
        view = -forward
        light = AMBIENT + KEY * np.clip(normals @ KEY_LIGHT, 0, 1) + HEAD * np.clip(normals @ view, 0, 1)
        shaded = np.clip(self.colour * light[:, None], 0, 1)[keep]
        order = np.argsort(-depth[keep].mean(axis=1))
        if self.collection is not None:
            self.collection.remove()
        colours = shaded[order]
        self.collection = PolyCollection(pixels[keep][order], facecolors=colours, edgecolors=colours, linewidths=0.4, antialiased=True)
        self.axes.add_collection(self.collection)
        self.canvas.draw()
        image = np.asarray(self.canvas.buffer_rgba())[:, :, :3]
        return image[: self.height, : self.width].copy()

    def close(self) -> None:
        self.figure.clear()
