"""Small two-arm robots whose links are meshes written by the tests, and coal as an oracle for them.

Used by test_mirrored_meshes.py, test_solid_meshes.py and test_caches.py.
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Optional
from xml.etree import ElementTree

import coal
import numpy as np
import pinocchio as pin
import trimesh
import yaml

import twohands

from conftest import PinocchioConfiguration


def write_mesh(path: Path, vertices: np.ndarray, faces: np.ndarray) -> Path:
    """Writes a binary STL, checking that it is a closed, outward-wound solid."""
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    assert mesh.is_watertight and mesh.volume > 0, f"{path}: not a closed outward-wound mesh"
    path.write_bytes(mesh.export(file_type="stl"))
    return path


def box_mesh(size) -> tuple[np.ndarray, np.ndarray]:
    mesh = trimesh.creation.box(extents=size)
    return np.asarray(mesh.vertices), np.asarray(mesh.faces)


def wedge_mesh(length: float, width: float, thickness: float) -> tuple[np.ndarray, np.ndarray]:
    """A triangular prism over (0, 0), (length, 0), (0, width), extruded ±thickness/2 in z: it
    lies on the +y side only, so a mirror in y moves it to the other side."""
    points = np.array([[x, y, z] for x, y in ((0, 0), (length, 0), (0, width)) for z in (-thickness / 2, thickness / 2)], dtype=float)
    hull = trimesh.convex.convex_hull(points)
    return np.asarray(hull.vertices), np.asarray(hull.faces)


def mirrored(vertices: np.ndarray, faces: np.ndarray, axis: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """The mesh mirrored across a coordinate plane, written out: winding reversed so normals point out."""
    flip = np.ones(3)
    flip[axis] = -1
    return vertices * flip, faces[:, ::-1].copy()


def _mesh_xml(path: Path, scale) -> str:
    return f'<mesh filename="{path}" scale="{scale[0]} {scale[1]} {scale[2]}"/>'


HAND = '<origin xyz="0.1 0 0"/><geometry><box size="0.2 0.04 0.04"/></geometry>'


def _arm_xml(side: str, y: float, upper_arm: str, hand: str) -> str:
    """Three revolute joints; the upper arm's collision geometry is ``upper_arm`` (URDF XML), the
    hand's (origin and geometry) ``hand``."""
    return f"""
  <joint name="{side}_mount" type="fixed"><parent link="torso"/><child link="{side}_base"/><origin xyz="0 {y} 0.5"/></joint>
  <link name="{side}_base"/>
  <joint name="{side}_j1" type="revolute"><parent link="{side}_base"/><child link="{side}_link1"/><axis xyz="0 0 1"/>
    <limit lower="-2.8" upper="2.8" effort="1" velocity="1"/></joint>
  <link name="{side}_link1"><collision><origin xyz="0 0 0.05"/><geometry><cylinder radius="0.04" length="0.1"/></geometry></collision></link>
  <joint name="{side}_j2" type="revolute"><parent link="{side}_link1"/><child link="{side}_link2"/><origin xyz="0 0 0.1"/><axis xyz="0 1 0"/>
    <limit lower="-2.8" upper="2.8" effort="1" velocity="1"/></joint>
  <link name="{side}_link2"><collision><origin xyz="0 0 0"/><geometry>{upper_arm}</geometry></collision></link>
  <joint name="{side}_j3" type="revolute"><parent link="{side}_link2"/><child link="{side}_link3"/><origin xyz="0.3 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.8" upper="2.8" effort="1" velocity="1"/></joint>
  <link name="{side}_link3"><collision>{hand}</collision></link>
  <joint name="{side}_tcp_joint" type="fixed"><parent link="{side}_link3"/><child link="{side}_tcp"/><origin xyz="0.2 0 0"/></joint>
  <link name="{side}_tcp"/>"""


def two_arm_urdf(torso: str, left_upper_arm: str, right_upper_arm: str, left_hand: str = HAND, right_hand: str = HAND) -> str:
    """A torso and two 3-joint arms 0.3 m apart at z = 0.5 m, whose upper arms reach each other
    and the torso. Each argument is a geometry element's XML (the hands' with their origin)."""
    return f"""<?xml version="1.0"?>
<robot name="mesh_arms">
  <link name="torso"><collision><origin xyz="0.05 0 0.25"/><geometry>{torso}</geometry></collision></link>
  {_arm_xml("left", 0.15, left_upper_arm, left_hand)}
  {_arm_xml("right", -0.15, right_upper_arm, right_hand)}
</robot>
"""


def write_robot(folder: Path, urdf_text: str, name: str = "mesh_arms") -> twohands.Robot:
    config = {"name": name, "arms": {side: {"base_link": f"{side}_base", "tcp_link": f"{side}_tcp"} for side in ("left", "right")}}
    urdf = folder / f"{name}.urdf"
    urdf.write_text(urdf_text)
    config_path = folder / f"{name}.yaml"
    config_path.write_text(yaml.safe_dump(config))
    return twohands.Robot.from_urdf(urdf, config_path)


def mesh_geometry(path: Path, scale=(1.0, 1.0, 1.0)) -> str:
    return _mesh_xml(path, scale)


class CoalContacts:
    """The robot's collision geometry in coal (through Pinocchio; meshes via assimp, as surfaces),
    with every pair of links that are not adjacent (joined by a joint, directly or through links
    without geometry) and not both static: derived from the URDF, not from twohands' pair filter."""

    def __init__(self, robot: twohands.Robot, moving_links: set[str], package_dirs: Optional[list[str]] = None, skip: frozenset = frozenset()) -> None:
        urdf = str(robot.urdf_path)
        self.model = pin.buildModelFromUrdf(urdf)
        self.data = self.model.createData()
        geometry = pin.buildGeomFromUrdf(self.model, urdf, pin.COLLISION, package_dirs=package_dirs or [])
        links = [self.model.frames[g.parentFrame].name for g in geometry.geometryObjects]
        with_geometry = set(links)
        parent_of = {joint.find("child").get("link"): joint.find("parent").get("link") for joint in ElementTree.parse(urdf).getroot().findall("joint")}

        def geometric_parent(link: str) -> Optional[str]:
            while (link := parent_of.get(link)) is not None:
                if link in with_geometry:
                    return link
            return None

        adjacent = {frozenset((link, parent)) for link in with_geometry if (parent := geometric_parent(link)) is not None}
        self.pairs = []
        model = geometry.copy()
        model.removeAllCollisionPairs()
        for i in range(len(links)):
            for j in range(i + 1, len(links)):
                a, b = links[i], links[j]
                key = frozenset((a, b))
                if a == b or key in adjacent or key in skip or (a not in moving_links and b not in moving_links):
                    continue
                model.addCollisionPair(pin.CollisionPair(i, j))
                self.pairs.append((a, b))
        self.geometry = model
        self.geometry_data = pin.GeometryData(model)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            for request in self.geometry_data.collisionRequests:
                request.enable_cached_gjk_guess = False
                request.gjk_initial_guess = coal.GJKInitialGuess.DefaultGuess
        self.q = PinocchioConfiguration(robot, self.model)

    def colliding_pairs(self, dual_q: np.ndarray) -> list[tuple[str, str]]:
        pin.computeCollisions(self.model, self.data, self.geometry, self.geometry_data, self.q(dual_q), False)
        return [self.pairs[k] for k, r in enumerate(self.geometry_data.collisionResults) if r.isCollision()]


def moving_links(checker) -> set[str]:
    return {body.name for body in checker.sphere_report() if body.moving}
