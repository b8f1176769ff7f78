"""A proposed robot config from a URDF (and an SRDF): ``twohands robot init``.

The two arms are the longest serial chains of actuated joints that branch from one link (the
torso); the fingers are the movable joints that end the tree below an arm, two or more on one
link (a mimic joint counts, and is left to follow); the TCP is a frame below the arm's last joint.
An SRDF gives what it knows instead: chain groups for the arms, end effectors and grippers for
the TCP, named states for home; its disabled collision pairs are named through the config's
``srdf`` key. The result is YAML text meant to be read and edited: where a choice is a guess, a
comment says so and why (docs/robot-config.md).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import numpy as np

from ._core import TwohandsError
from .poses import rpy_matrix
from .robot import srdf_group_states

ACTUATED_TYPES = ("revolute", "continuous", "prismatic")
#: Fewer actuated joints than this in a branch: not an arm (a head, a laser tilt).
MIN_ARM_JOINTS = 4
#: TCP frame names, most telling first.
TCP_HINTS = ("tcp", "tool", "endpoint", "end_effector", "eef", "ee", "gripper")
HOME_HINTS = ("home", "ready", "neutral", "rest")


@dataclass
class UrdfJoint:
    name: str
    kind: str
    parent: str
    child: str
    origin: np.ndarray  # 4x4, in the parent link's frame
    axis: np.ndarray
    lower: float
    upper: float
    mimic: Optional[str]

    @property
    def actuated(self) -> bool:
        return self.kind in ACTUATED_TYPES and self.mimic is None


@dataclass
class UrdfTree:
    root: str
    joints: dict[str, UrdfJoint]
    children: dict[str, list[UrdfJoint]]  # by parent link
    parent_joint: dict[str, UrdfJoint]  # by child link
    has_geometry: set[str]

    def below(self, link: str) -> list[str]:
        """``link`` and every link below it, parents first."""
        order, frontier = [], [link]
        while frontier:
            current = frontier.pop(0)
            order.append(current)
            frontier += [joint.child for joint in self.children.get(current, [])]
        return order

    def poses(self) -> dict[str, np.ndarray]:
        """World poses of the links with every joint at 0."""
        poses = {self.root: np.eye(4)}
        for link in self.below(self.root)[1:]:
            joint = self.parent_joint[link]
            poses[link] = poses[joint.parent] @ joint.origin
        return poses


def _origin(element: Optional[ElementTree.Element]) -> np.ndarray:
    xyz = [float(v) for v in (element.get("xyz", "0 0 0") if element is not None else "0 0 0").split()]
    rpy = [float(v) for v in (element.get("rpy", "0 0 0") if element is not None else "0 0 0").split()]
    pose = np.eye(4)
    pose[:3, :3] = rpy_matrix(rpy)
    pose[:3, 3] = xyz
    return pose


def read_urdf(path: Path) -> UrdfTree:
    try:
        root = ElementTree.parse(path).getroot()
    except ElementTree.ParseError as error:
        raise TwohandsError(f"urdf {path}: not valid XML: {error}") from None
    joints, children, parent_joint = {}, {}, {}
    for element in root.findall("joint"):
        limit, mimic, axis = element.find("limit"), element.find("mimic"), element.find("axis")
        joint = UrdfJoint(
            name=element.get("name", ""),
            kind=element.get("type", "fixed"),
            parent=element.find("parent").get("link"),  # type: ignore[union-attr]
            child=element.find("child").get("link"),  # type: ignore[union-attr]
            origin=_origin(element.find("origin")),
            axis=np.array([float(v) for v in (axis.get("xyz") if axis is not None else "1 0 0").split()]),
            lower=float(limit.get("lower", 0.0)) if limit is not None else 0.0,
            upper=float(limit.get("upper", 0.0)) if limit is not None else 0.0,
            mimic=mimic.get("joint") if mimic is not None and element.get("type") in ACTUATED_TYPES else None,
        )
        joints[joint.name] = joint
        children.setdefault(joint.parent, []).append(joint)
        parent_joint[joint.child] = joint
    links = [link.get("name", "") for link in root.findall("link")]
    roots = [link for link in links if link not in parent_joint]
    if len(roots) != 1:
        raise TwohandsError(f"urdf {path}: expected one root link, found {roots}")
    has_geometry = {link.get("name", "") for link in root.findall("link") if link.find("collision") is not None}
    return UrdfTree(roots[0], joints, children, parent_joint, has_geometry)


@dataclass
class Srdf:
    chains: dict[str, tuple[str, str]] = field(default_factory=dict)  # group -> (base link, tip link)
    group_links: dict[str, list[str]] = field(default_factory=dict)
    end_effectors: list[tuple[str, str]] = field(default_factory=list)  # (parent link, group)
    gripper_frames: list[str] = field(default_factory=list)  # <gripper><link> (Pinocchio's SRDFs)
    states: dict[str, dict[str, float]] = field(default_factory=dict)
    disabled_pairs: int = 0


def read_srdf(path: Path) -> Srdf:
    try:
        root = ElementTree.parse(path).getroot()
    except ElementTree.ParseError as error:
        raise TwohandsError(f"srdf {path}: not valid XML: {error}") from None
    srdf = Srdf(states=srdf_group_states(path), disabled_pairs=len(root.findall("disable_collisions")))
    for group in root.findall("group"):
        chain = group.find("chain")
        if chain is not None:
            srdf.chains[group.get("name", "")] = (chain.get("base_link", ""), chain.get("tip_link", ""))
        srdf.group_links[group.get("name", "")] = [link.get("name", "") for link in group.findall("link")]
    srdf.end_effectors = [(e.get("parent_link", ""), e.get("group", "")) for e in root.findall("end_effector")]
    srdf.gripper_frames = [link.get("name", "") for gripper in root.findall("gripper") for link in gripper.findall("link")]
    return srdf


@dataclass
class ProposedArm:
    side: str
    base_link: str
    joints: list[str]
    tip_link: str  # the arm's last actuated joint's child
    tcp_link: str
    tcp_rpy: Optional[tuple[float, float, float]]  # the TCP's z axis turned onto the approach, when needed
    gripper_links: list[str]
    finger_joints: list[str]
    mimics: list[str]
    home_state: Optional[str]
    notes: dict[str, str] = field(default_factory=dict)  # key -> why it is a guess


def _finger_joints(tree: UrdfTree) -> set[str]:
    """Movable joints with no actuated joint below them, two or more on one link."""
    def leaf(joint: UrdfJoint) -> bool:
        return all(not tree.parent_joint[link].actuated for link in tree.below(joint.child)[1:])

    fingers = set()
    for joints in tree.children.values():
        ends = [joint for joint in joints if joint.kind in ACTUATED_TYPES and leaf(joint)]
        if len(ends) >= 2:
            fingers |= {joint.name for joint in ends}
    # A mimic joint below a finger (a finger tip) moves with it.
    for joint in tree.joints.values():
        if joint.mimic is not None and joint.mimic in fingers:
            fingers.add(joint.name)
    return fingers


def _branch(tree: UrdfTree, joint: UrdfJoint, fingers: set[str]) -> tuple[int, list[str]]:
    """The most actuated non-finger joints on a path down through ``joint``, and that path's joints."""
    best: tuple[int, list[str]] = (0, [])
    for below in tree.children.get(joint.child, []):
        candidate = _branch(tree, below, fingers)
        if candidate[0] > best[0]:
            best = candidate
    if joint.actuated and joint.name not in fingers:
        return best[0] + 1, [joint.name] + best[1]
    return best


def _arm_chains(tree: UrdfTree, fingers: set[str]) -> tuple[str, list[list[str]]]:
    """The torso link and the two longest actuated chains branching from it."""
    best: tuple[int, str, list[list[str]]] = (0, "", [])
    for link in tree.below(tree.root):
        branches = sorted((_branch(tree, joint, fingers) for joint in tree.children.get(link, [])), key=lambda branch: -branch[0])
        branches = [branch for branch in branches if branch[0] >= MIN_ARM_JOINTS]
        if len(branches) >= 2 and branches[1][0] > best[0]:
            best = (branches[1][0], link, [branches[0][1], branches[1][1]])
    if not best[2]:
        raise TwohandsError(f"no two chains of at least {MIN_ARM_JOINTS} actuated joints branch from one link of the URDF: is it a dual-arm robot?")
    return best[1], best[2]


def _side(name: str) -> Optional[str]:
    lowered = name.lower()
    for side, marks in (("left", ("left", "l_")), ("right", ("right", "r_"))):
        if any(lowered.startswith(mark) or f"_{mark}" in lowered for mark in marks):
            return side
    return None


def _tcp_rotation(direction: np.ndarray) -> Optional[tuple[float, float, float]]:
    """rpy that turns the TCP's z axis onto ``direction`` (the gripper's approach, in the TCP frame),
    when ``direction`` lies along another axis; None when it is z already."""
    axis = int(np.argmax(np.abs(direction)))
    sign = float(np.sign(direction[axis]))
    if axis == 2 and sign > 0:
        return None
    half = math.pi / 2
    return {(0, 1.0): (0.0, half, 0.0), (0, -1.0): (0.0, -half, 0.0), (1, 1.0): (-half, 0.0, 0.0), (1, -1.0): (half, 0.0, 0.0), (2, -1.0): (math.pi, 0.0, 0.0)}[(axis, sign)]


def propose_arm(tree: UrdfTree, joints: list[str], fingers: set[str], srdf: Optional[Srdf], poses: dict[str, np.ndarray]) -> ProposedArm:
    first, last = tree.joints[joints[0]], tree.joints[joints[-1]]
    tip = last.child
    hand = tree.below(tip)
    notes: dict[str, str] = {}
    finger_names = [joint.name for link in hand for joint in tree.children.get(link, []) if joint.name in fingers]
    actuated_fingers = [name for name in finger_names if tree.joints[name].actuated]
    mimics = [name for name in finger_names if not tree.joints[name].actuated]
    palm = {tree.joints[name].parent for name in finger_names}
    moved = {link for name in finger_names for link in tree.below(tree.joints[name].child)}
    gripper_links = [link for link in hand if link in tree.has_geometry and (link in palm or link in moved or any(p in palm for p in _fixed_ancestors(tree, link)))]
    if srdf is not None:
        for parent, group in srdf.end_effectors:
            if parent in hand and srdf.group_links.get(group):
                gripper_links = [link for link in srdf.group_links[group] if link in tree.has_geometry]
    # The TCP: a frame the SRDF names, else a geometry-free link fixed below the hand named like a tool frame.
    frames = [link for link in hand if link not in tree.has_geometry and not tree.children.get(link) and all(tree.parent_joint[x].kind not in ACTUATED_TYPES for x in _path(tree, tip, link))]
    named = [link for link in (srdf.gripper_frames if srdf else []) if link in hand]
    if named:
        tcp = named[0]
    else:
        ranked = sorted(frames, key=lambda link: min((i for i, hint in enumerate(TCP_HINTS) if hint in link.lower()), default=len(TCP_HINTS)))
        tcp = ranked[0] if ranked and any(hint in ranked[0].lower() for hint in TCP_HINTS) else tip
        if tcp == tip:
            notes["tcp"] = "no tool frame found below the arm: the TCP is the last arm link; give tip_link with a tcp_offset to the point between the fingertips"
        elif "tcp" not in tcp.lower() and len(ranked) > 1:
            notes["tcp"] = f"guessed from its name among {ranked}"
    # The approach: from the TCP's parent side toward the fingertips, in the TCP frame.
    rotation = None
    finger_links = [link for link in moved if link in tree.has_geometry]
    if finger_links:
        inverse = np.linalg.inv(poses[tcp])
        reference = np.mean([poses[link][:3, 3] for link in finger_links], axis=0)
        palm_point = poses[next(iter(palm))][:3, 3] if palm else poses[tip][:3, 3]
        direction = inverse[:3, :3] @ (reference - palm_point)
        if np.linalg.norm(direction) > 1e-6:
            rotation = _tcp_rotation(direction / np.linalg.norm(direction))
            if rotation is not None:
                notes["tcp_offset"] = "the fingers point along another axis of the frame than z, twohands' approach axis: the offset turns z onto them; check that y runs across the jaws"
    else:
        notes["gripper"] = "no finger joints found below the arm (two or more movable joints ending the tree on one link)"
    home_state = None
    if srdf is not None:
        covering = [name for name, values in srdf.states.items() if all(joint in values for joint in joints)]
        preferred = [name for name in covering if any(hint in name.lower() for hint in HOME_HINTS)]
        home_state = (preferred or covering or [None])[0]
        if home_state is not None and not preferred:
            notes["home_state"] = f"the SRDF has no state named like home; this one covers the arm's joints (of {covering}): a folded pose makes a poor start"
    return ProposedArm("", first.parent, joints, tip, tcp, rotation, gripper_links, actuated_fingers, mimics, home_state, notes)


def _path(tree: UrdfTree, ancestor: str, link: str) -> list[str]:
    path = []
    while link != ancestor and link in tree.parent_joint:
        path.append(link)
        link = tree.parent_joint[link].parent
    return path


def _fixed_ancestors(tree: UrdfTree, link: str) -> list[str]:
    """The links above ``link`` reached through fixed joints only."""
    above = []
    while link in tree.parent_joint and tree.parent_joint[link].kind == "fixed":
        link = tree.parent_joint[link].parent
        above.append(link)
    return above


def _srdf_chain_arms(tree: UrdfTree, srdf: Srdf) -> Optional[dict[str, list[str]]]:
    """Arm joints from the SRDF's chain groups named for a side, when it has one per side."""
    found: dict[str, list[str]] = {}
    for group, (base, tip) in srdf.chains.items():
        side = _side(group)
        if side is None or side in found or base not in tree.parent_joint and base != tree.root:
            continue
        joints = [tree.parent_joint[link].name for link in reversed(_path(tree, base, tip))]
        actuated = [name for name in joints if tree.joints[name].actuated]
        # The chain group that starts at the torso, not one that takes the torso lift along.
        if actuated and tree.joints[actuated[0]].parent == base and len(actuated) >= MIN_ARM_JOINTS and not any(_side(other) == side and srdf.chains[other][1] == tip and len(_path(tree, srdf.chains[other][0], tip)) < len(_path(tree, base, tip)) for other in srdf.chains):
            found[side] = actuated
    return found if set(found) == {"left", "right"} else None


def propose_config(urdf: Path, srdf_path: Optional[Path] = None, output: Optional[Path] = None) -> str:
    """The proposed config for ``urdf`` (and ``srdf_path``) as commented YAML; paths in it are
    relative to ``output``'s folder (default: the current folder)."""
    tree = read_urdf(urdf)
    srdf = read_srdf(srdf_path) if srdf_path is not None else None
    fingers = _finger_joints(tree)
    poses = tree.poses()
    from_srdf = _srdf_chain_arms(tree, srdf) if srdf is not None else None
    if from_srdf is not None:
        chains = [from_srdf["left"], from_srdf["right"]]
        torso = tree.joints[chains[0][0]].parent
        chain_note = "from the SRDF's chain groups"
    else:
        torso, chains = _arm_chains(tree, fingers)
        chain_note = f"the two longest chains of actuated joints that branch from '{torso}'"
    arms = [propose_arm(tree, joints, fingers, srdf, poses) for joints in chains]
    sides = [_side(arm.base_link) or _side(arm.joints[0]) for arm in arms]
    side_note = None
    if sorted(s or "" for s in sides) != ["left", "right"]:
        # Without names, the arm on the robot's +y side (REP 103: x forward, y left) is the left one.
        y = [poses[arm.base_link][1, 3] if arm.base_link != torso else poses[tree.joints[arm.joints[0]].child][1, 3] for arm in arms]
        sides = ["left", "right"] if y[0] >= y[1] else ["right", "left"]
        side_note = "the names do not say which arm is which: the one at +y (REP 103: y to the robot's left) is taken as left"
    for arm, side in zip(arms, sides):
        arm.side = side
    arms.sort(key=lambda arm: arm.side)
    in_arms = {joint for arm in arms for joint in arm.joints} | fingers
    held = [joint for joint in tree.joints.values() if joint.actuated and joint.name not in in_arms]
    base = (output.parent if output is not None else Path(".")).resolve()

    def relative(path: Path) -> str:
        """Relative to the config's folder when below it, else absolute."""
        resolved = path.resolve()
        return str(resolved.relative_to(base)) if resolved.is_relative_to(base) else str(resolved)

    lines = [
        f"# Proposed by `twohands robot init` from {urdf.name}" + (f" and {srdf_path.name}" if srdf_path else "") + ": read it, then edit (docs/robot-config.md).",
        f"name: {tree_name(urdf)}",
        f"urdf: {relative(urdf)}",
    ]
    if srdf_path is not None:
        lines.append(f"srdf: {relative(srdf_path)}   # its {srdf.disabled_pairs if srdf else 0} disabled collision pairs join the ACM")
    lines.append(f"arms:   # {chain_note}" + (f"; {side_note}" if side_note else ""))
    for arm in arms:
        lines += [f"  {arm.side}:", f"    base_link: {arm.base_link}", f"    # joints: {', '.join(arm.joints)}"]
        if arm.tcp_rpy is None and "tcp" not in arm.notes:
            lines.append(f"    tcp_link: {arm.tcp_link}")
        elif arm.tcp_rpy is None:
            lines.append(f"    tcp_link: {arm.tcp_link}   # GUESS: {arm.notes['tcp']}")
        else:
            rpy = ", ".join(_number(v) for v in arm.tcp_rpy)
            comment = "   # GUESS: " + arm.notes["tcp"] if "tcp" in arm.notes else ""
            lines += [f"    tip_link: {arm.tcp_link}{comment}", f"    tcp_offset: {{xyz: [0, 0, 0], rpy: [{rpy}]}}   # CHECK: {arm.notes['tcp_offset']}"]
        if arm.finger_joints:
            lines += ["    gripper:", f"      links: [{', '.join(arm.gripper_links)}]", f"      finger_joints: [{', '.join(arm.finger_joints)}]" + (f"   # followed by the mimic joints {', '.join(arm.mimics)}" if arm.mimics else "")]
            if any(tree.joints[name].kind != "prismatic" for name in arm.finger_joints):
                lines.append("      # max_opening: 0.0   # NEEDED for grasps: the fingers turn, so the widest opening (m) cannot be read from their limits")
        elif "gripper" in arm.notes:
            lines.append(f"    # gripper: none found ({arm.notes['gripper']})")
        if arm.home_state is not None:
            lines.append(f"    home_state: {arm.home_state}" + (f"   # CHECK: {arm.notes['home_state']}" if "home_state" in arm.notes else "   # the SRDF's named state"))
        else:
            lines.append("    # home: [...]   # one value per joint above; default 0 (clamped into the limits)")
    if held:
        lines.append("fixed_joints:   # actuated joints outside both arms, held still: CHECK the values")
        for joint in held:
            value = min(max(0.0, joint.lower), joint.upper) if joint.kind != "continuous" else 0.0
            lines.append(f"  {joint.name}: {_number(value)}")
    return "\n".join(lines) + "\n"


def tree_name(urdf: Path) -> str:
    return ElementTree.parse(urdf).getroot().get("name") or urdf.stem


def _number(value: float) -> str:
    return repr(float(value)) if value not in (0.0, -0.0) else "0"
