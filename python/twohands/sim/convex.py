"""Convex pieces of the meshes the simulation collides: MuJoCo collides a mesh as its convex hull,
which swells a concave link (Baxter's pedestal with its spread feet, PR2's elbow) over the space
the arms and the object pass through. Each such mesh is split by V-HACD into convex pieces, once,
and the pieces are cached as STL files. docs/simulation.md."""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np

from ..cache import cache_dir
from ..collision import load_mesh
from .settings import ConvexSettings

#: Bumped when the pieces' files or their making change.
FORMAT_VERSION = 2
#: A piece thinner than this [m] in some direction is dropped: MuJoCo cannot hull a flat one.
FLAT = 1e-5


def _is_nearly_convex(vertices: np.ndarray, faces: np.ndarray, settings: ConvexSettings) -> bool:
    """Whether the mesh's convex hull holds at most ``max_hull_ratio`` times its volume (closed meshes
    only: an open one's volume says nothing)."""
    import trimesh

    mesh = trimesh.Trimesh(vertices, faces, process=True)
    if not mesh.is_watertight or abs(mesh.volume) <= 0.0:
        return False
    return mesh.convex_hull.volume <= settings.max_hull_ratio * abs(mesh.volume)


def _key(path: Path, settings: ConvexSettings) -> str:
    digest = hashlib.sha256(path.read_bytes())
    digest.update(f"{FORMAT_VERSION}:{settings.max_pieces}:{settings.resolution}:{settings.max_hull_ratio}".encode())
    return digest.hexdigest()[:20]


def cached(path: Path, settings: ConvexSettings) -> bool:
    """Whether ``path``'s pieces are already in the cache."""
    return (cache_dir() / "convex" / _key(path, settings) / "done").exists()


def convex_pieces(path: Path, settings: ConvexSettings) -> list[Path]:
    """STL files of the convex pieces of the mesh at ``path`` (in its own units and frame), or
    ``[path]`` itself when it is nearly convex already (or decomposition is off)."""
    if settings.max_pieces <= 1:
        return [path]
    folder = cache_dir() / "convex" / _key(path, settings)
    done = folder / "done"
    if not done.exists():
        import trimesh
        import vhacdx

        vertices, faces = load_mesh(str(path))
        if _is_nearly_convex(vertices, faces, settings):
            pieces = []
        else:
            pieces = vhacdx.compute_vhacd(
                np.asarray(vertices, dtype=np.float64), np.asarray(faces, dtype=np.uint32), maxConvexHulls=settings.max_pieces, resolution=settings.resolution
            )
        folder.mkdir(parents=True, exist_ok=True)
        solid = [(v, f) for v, f in pieces if len(v) >= 4 and np.linalg.svd(v - v.mean(axis=0), compute_uv=False)[-1] > FLAT]
        # MuJoCo names a mesh asset by its file's stem: the stems are unique across meshes.
        for index, (piece_vertices, piece_faces) in enumerate(solid):
            trimesh.Trimesh(piece_vertices, np.asarray(piece_faces).reshape(-1, 3), process=False).export(folder / f"{folder.name}_{index:03d}.stl")
        done.write_text(str(len(solid)))
    pieces = sorted(folder.glob(f"{folder.name}_*.stl"))
    return pieces or [path]
