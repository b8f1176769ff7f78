"""Triangle meshes of what the viewer draws: the robot's links (their URDF visuals) and the scene's shapes."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping, Optional

import numpy as np
from numpy.typing import NDArray

from ..collision import load_mesh
from ..robot import Robot

#: Segments around a cylinder, capsule or sphere: smooth enough at the viewer's scale, light to send.
ROUND_SECTIONS = 24

#: (vertices (V, 3), triangles (F, 3)).
TriangleMesh = tuple[NDArray[np.float64], NDArray[np.int64]]


def shape_mesh(kind: str, fields: Mapping[str, Any], base_dir: Optional[str] = None) -> TriangleMesh:
    """The triangles of one shape in its own frame: a box by its full ``size``, a cylinder or a
    capsule by ``radius`` and ``length`` (along z, centred; a capsule's length is its cylinder's),
    a sphere by ``radius``, a mesh by ``path`` (relative to ``base_dir``) and ``scale``. The field
    names are those of the scene format and of the robot's link geometry alike."""
    import trimesh

    if kind == "box":
        mesh = trimesh.creation.box(extents=fields["size"])
    elif kind == "cylinder":
        mesh = trimesh.creation.cylinder(radius=fields["radius"], height=fields["length"], sections=ROUND_SECTIONS)
    elif kind == "capsule":
        mesh = trimesh.creation.capsule(height=fields["length"], radius=fields["radius"], count=[ROUND_SECTIONS, ROUND_SECTIONS])
    elif kind == "sphere":
        mesh = trimesh.creation.icosphere(subdivisions=2, radius=fields["radius"])
    elif kind == "mesh":
        path = Path(fields["path"])
        if base_dir is not None and not path.is_absolute():
            path = Path(base_dir) / path
        vertices, triangles = load_mesh(str(path))
        scale = np.asarray(fields.get("scale") or (1.0, 1.0, 1.0), dtype=np.float64)
        vertices = vertices * scale
        # A mirroring scale turns the triangles inside out; reverse their winding back.
        return vertices, (triangles[:, ::-1] if np.prod(scale) < 0 else triangles).copy()
    else:
        raise ValueError(f"shape.type: unknown shape type {kind!r}")
    return np.asarray(mesh.vertices, dtype=np.float64), np.asarray(mesh.faces, dtype=np.int64)


def transformed(mesh: TriangleMesh, pose: NDArray[np.float64]) -> TriangleMesh:
    vertices, triangles = mesh
    return vertices @ pose[:3, :3].T + pose[:3, 3], triangles


def merged(meshes: list[TriangleMesh]) -> TriangleMesh:
    """One mesh of several (their triangles renumbered)."""
    offsets = np.cumsum([0] + [len(vertices) for vertices, _ in meshes[:-1]])
    return np.concatenate([v for v, _ in meshes]), np.concatenate([t + offset for (_, t), offset in zip(meshes, offsets)])


def link_meshes(robot: Robot) -> dict[str, TriangleMesh]:
    """Each link's visual geometry as one mesh in the link's frame; links without visuals are left out."""
    meshes = {}
    for link in robot.link_names:
        parts = [
            transformed(shape_mesh(g.type, {"size": g.size, "radius": g.radius, "length": g.length, "path": g.path, "scale": g.scale}), g.origin)
            for g in robot.link_geometry(link, "visual")
        ]
        if parts:
            meshes[link] = merged(parts)
    return meshes
