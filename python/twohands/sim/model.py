"""The MJCF model of a plan's world: the robot from its URDF, the scene's obstacles, the object as a
free body, and a position servo on every joint of the plan's trajectory. docs/simulation.md."""

from __future__ import annotations

import hashlib
import xml.etree.ElementTree as ElementTree
from copy import deepcopy as copy_element
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Optional

import numpy as np
from numpy.typing import NDArray

from ..cache import cache_dir
from ..collision import CollisionChecker, load_mesh
from ..poses import matrix_rpy, rpy_matrix
from ..scene import Scene
from .convex import cached, convex_pieces
from .settings import ConvexSettings, SimSettings

if TYPE_CHECKING:
    import mujoco

    from ..plan import Plan
    from ..robot import Arm, Robot

#: What a geom is, for the contact report (``SimModel.geom_kind``).
OBJECT, OBSTACLE, FLOOR, GRIPPER, ARM_LINK, ROBOT_BODY = range(6)
#: ``SimModel.geom_arm``: the arm a gripper or arm geom belongs to.
NO_ARM, LEFT, RIGHT = range(3)
ARM_CODES = {"left": LEFT, "right": RIGHT}
#: MuJoCo loads these mesh formats itself; others are converted through trimesh.
MUJOCO_MESH_SUFFIXES = {".stl", ".obj", ".msh"}
#: The robot's collision geoms go to this group, which renders hide by default (its visuals are group 1).
COLLISION_GROUP = 3
OBJECT_RGBA = (0.95, 0.45, 0.1, 1.0)
#: Joins an obstacle's name and the number of its convex piece in a geom name ("cart#2").
PIECE_MARK = "#"
OBSTACLE_RGBA = (0.62, 0.5, 0.38, 1.0)


@dataclass(frozen=True)
class SimModel:
    """A compiled MuJoCo model of a plan's world, with the indices the simulation and the renders need."""

    model: "mujoco.MjModel"
    #: The MJCF text of the model (``twohands simulate --mjcf``).
    xml: str
    #: The plan's trajectory joints, in its column order.
    joint_names: tuple[str, ...]
    #: Per trajectory column: the joint's qpos address, dof address and servo (actuator id).
    qpos_index: NDArray[np.int64]
    dof_index: NDArray[np.int64]
    actuator_index: NDArray[np.int64]
    #: Trajectory columns of each arm's joints and of its fingers.
    arm_columns: dict[str, NDArray[np.int64]]
    finger_columns: dict[str, NDArray[np.int64]]
    #: Per arm and finger joint: how far [m] a finger pad moves per unit of the joint
    #: (:func:`pad_rates`); the finger servos' gains and squeeze are set at the pads.
    finger_pad_rates: dict[str, NDArray[np.float64]]
    #: The object's body id and the qpos address of its free joint (position, then quaternion w, x, y, z).
    object_body: int
    object_qpos: int
    #: Body id of each arm's TCP link.
    tcp_body: dict[str, int]
    #: Per geom: what it is (OBJECT, OBSTACLE, ...), its arm (NO_ARM, LEFT, RIGHT) and a name for reports
    #: (the link's, the obstacle's, the object's, "floor").
    geom_kind: NDArray[np.int64]
    geom_arm: NDArray[np.int64]
    geom_label: tuple[str, ...]
    #: The object's shape, as in the scene (for the verdict's symmetries).
    object_shape: dict
    #: Ids of the joint equalities that tie mimic joints to their leaders (:func:`set_joints`).
    mimic_equalities: tuple[int, ...] = ()


def quat_wxyz(quaternion_xyzw) -> list[float]:
    x, y, z, w = quaternion_xyzw
    return [float(w), float(x), float(y), float(z)]


def _robot_for(plan: "Plan", scene: Scene, robot: Optional["Robot"]) -> "Robot":
    robot = robot or scene.load_robot()
    if robot.name != plan.robot.name:
        raise ValueError(f"robot: the plan was made for robot {plan.robot.name!r}, the scene loads {robot.name!r}")
    return robot


def _mujoco_mesh_file(path: Path) -> Path:
    """``path`` itself when MuJoCo reads its format, else an STL copy in the cache (through trimesh)."""
    if path.suffix.lower() in MUJOCO_MESH_SUFFIXES:
        return path
    import trimesh

    vertices, faces = load_mesh(str(path))
    key = hashlib.sha256(path.read_bytes()).hexdigest()[:16]
    converted = cache_dir() / "meshes" / f"{path.stem}-{key}.stl"
    if not converted.exists():
        converted.parent.mkdir(parents=True, exist_ok=True)
        trimesh.Trimesh(vertices, faces, process=False).export(converted)
    return converted


def _fix_joint(joint: ElementTree.Element, value: float) -> None:
    """Turns a movable URDF joint into a fixed one at ``value``, its motion folded into its origin."""
    origin = joint.find("origin")
    if origin is None:
        origin = ElementTree.SubElement(joint, "origin")
    xyz = np.array([float(v) for v in origin.get("xyz", "0 0 0").split()])
    rotation = rpy_matrix(np.array([float(v) for v in origin.get("rpy", "0 0 0").split()]))
    axis_element = joint.find("axis")
    axis = np.array([float(v) for v in (axis_element.get("xyz", "1 0 0") if axis_element is not None else "1 0 0").split()])
    axis /= np.linalg.norm(axis)
    if joint.get("type") == "prismatic":
        xyz = xyz + rotation @ axis * value
    else:  # revolute, continuous: Rodrigues' turn about the axis
        skew = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        rotation = rotation @ (np.eye(3) + np.sin(value) * skew + (1 - np.cos(value)) * skew @ skew)
    origin.set("xyz", " ".join(f"{v:.12g}" for v in xyz))
    origin.set("rpy", " ".join(f"{v:.12g}" for v in matrix_rpy(rotation)))
    joint.set("type", "fixed")
    for child in [c for c in joint if c.tag in ("axis", "limit", "mimic", "dynamics", "safety_controller", "calibration")]:
        joint.remove(child)


def mujoco_urdf(robot: "Robot", convex: ConvexSettings = ConvexSettings(), held: Optional[dict[str, float]] = None) -> str:
    """The robot's URDF as MuJoCo imports it: visuals kept, every link its own body, mesh paths
    resolved (as the core resolves them: relative to the URDF, package://) and converted where
    needed, and each concave collision mesh split into convex pieces, one collision element each.
    The joints of ``held`` (PR2's torso lift and head) become fixed at their values, and so do the
    joints that mimic them: the planner held them there."""
    tree = ElementTree.parse(robot.urdf_path)
    root = tree.getroot()
    held = held or {}
    for joint in root.findall("joint"):
        mimic = joint.find("mimic")
        if joint.get("name") in held:
            _fix_joint(joint, held[joint.get("name")])
        elif mimic is not None and mimic.get("joint") in held:
            _fix_joint(joint, float(mimic.get("multiplier", 1.0)) * held[mimic.get("joint")] + float(mimic.get("offset", 0.0)))
    links = root.findall("link")
    meshes = {link.get("name"): {kind: [g.path for g in robot.link_geometry(link.get("name"), kind) if g.type == "mesh"] for kind in ("visual", "collision")} for link in links}
    _decompose_with_progress([Path(path) for paths in meshes.values() for path in paths["collision"]], convex)
    for link in links:
        for kind in ("visual", "collision"):
            elements = [element for element in link.findall(kind) if element.find("geometry/mesh") is not None]
            for element, path in zip(elements, meshes[link.get("name")][kind]):
                pieces = convex_pieces(Path(path), convex) if kind == "collision" else [Path(path)]
                element.find("geometry/mesh").set("filename", str(_mujoco_mesh_file(pieces[0])))
                at = list(link).index(element)
                for offset, piece in enumerate(pieces[1:], start=1):
                    copy = copy_element(element)
                    copy.attrib.pop("name", None)
                    copy.find("geometry/mesh").set("filename", str(_mujoco_mesh_file(piece)))
                    link.insert(at + offset, copy)
    extension = ElementTree.Element("mujoco")
    ElementTree.SubElement(extension, "compiler", {"discardvisual": "false", "fusestatic": "false", "strippath": "false", "balanceinertia": "true"})
    root.insert(0, extension)
    return ElementTree.tostring(root, encoding="unicode")


def _decompose_with_progress(paths: list[Path], convex: ConvexSettings) -> None:
    """Splits the meshes not yet in the cache, with a progress bar (PR2's take about 40 s, once)."""
    todo = sorted({path for path in paths if not cached(path, convex)})
    if not todo:
        return
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    with Progress(TextColumn("simulation: convex pieces of {task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(), transient=True) as bar:
        task = bar.add_task("the meshes", total=len(todo))
        for path in todo:
            bar.update(task, description=path.name)
            convex_pieces(path, convex)
            bar.advance(task)


_ALLOWED_PAIRS: dict[str, tuple[tuple[str, str], ...]] = {}


def allowed_pairs(robot: "Robot") -> tuple[tuple[str, str], ...]:
    """The link pairs the planner's collision model leaves unchecked (its ACM), once per robot
    and process: building the checker takes seconds even from its cache."""
    if robot.hash not in _ALLOWED_PAIRS:
        _ALLOWED_PAIRS[robot.hash] = tuple(CollisionChecker(robot).allowed_pairs())
    return _ALLOWED_PAIRS[robot.hash]


def _add_shape(spec: "mujoco.MjSpec", parent: "mujoco.MjsBody", name: str, shape: dict, base_dir: Optional[str], convex: Optional[ConvexSettings] = None) -> list["mujoco.MjsGeom"]:
    """The geoms of a scene shape (docs/scene-format.md) on ``parent``, at the parent's origin: one,
    or with ``convex`` one per convex piece of a mesh."""
    import mujoco

    kind = shape["type"]
    if kind == "mesh" and convex is not None:
        path = Path(shape["path"])
        if not path.is_absolute() and base_dir is not None:
            path = Path(base_dir) / path
        pieces = convex_pieces(path, convex)
        if len(pieces) > 1:
            parts = [{**shape, "path": str(piece)} for piece in pieces]
            return [_add_shape(spec, parent, f"{name}{PIECE_MARK}{index}" if index else name, part, None)[0] for index, part in enumerate(parts)]
    geom = parent.add_geom(name=name)
    if kind == "box":
        geom.type, geom.size = mujoco.mjtGeom.mjGEOM_BOX, [s / 2 for s in shape["size"]]
    elif kind in ("cylinder", "capsule"):
        geom.type = mujoco.mjtGeom.mjGEOM_CYLINDER if kind == "cylinder" else mujoco.mjtGeom.mjGEOM_CAPSULE
        geom.size = [shape["radius"], shape["length"] / 2, 0.0]
    elif kind == "sphere":
        geom.type, geom.size = mujoco.mjtGeom.mjGEOM_SPHERE, [shape["radius"], 0.0, 0.0]
    elif kind == "mesh":
        path = Path(shape["path"])
        if not path.is_absolute() and base_dir is not None:
            path = Path(base_dir) / path
        vertices, faces = load_mesh(str(path))
        scale = np.asarray(shape.get("scale", (1.0, 1.0, 1.0)))
        if np.prod(scale) < 0:  # a mirror: keep the triangles facing out
            faces = faces[:, ::-1]
        mesh = spec.add_mesh(name=f"{name}_mesh")
        mesh.uservert = (vertices * scale).ravel().tolist()
        mesh.userface = np.asarray(faces, dtype=np.int32).ravel().tolist()
        geom.type, geom.meshname = mujoco.mjtGeom.mjGEOM_MESH, mesh.name
    else:
        raise ValueError(f"shape.type: unknown shape type {kind!r}")
    return [geom]


def _corners(half: NDArray[np.float64], centre: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
    return signs * half + (0.0 if centre is None else centre)


def floor_height(robot: "Robot", scene: Scene) -> float:
    """Where the floor goes: at z = 0, or lower where the robot (at home) or an obstacle reaches
    below it (Baxter's frame is at its torso, 0.93 m above its pedestal's foot)."""
    lowest = 0.0
    poses = robot.link_poses(robot.full_configuration())
    for link, pose in poses.items():
        for geometry in robot.link_geometry(link, "collision"):
            if geometry.type == "mesh":
                vertices = load_mesh(str(geometry.path))[0] * np.asarray(geometry.scale)
                lower, upper = vertices.min(axis=0), vertices.max(axis=0)
                local = _corners((upper - lower) / 2, (upper + lower) / 2)
            elif geometry.type == "box":
                local = _corners(np.asarray(geometry.size) / 2)
            else:
                radius = geometry.radius
                local = _corners(np.array([radius, radius, (getattr(geometry, "length", None) or 0.0) / 2 + radius]))
            world = (pose @ geometry.origin @ np.c_[local, np.ones(len(local))].T)[2]
            lowest = min(lowest, float(world.min()))
    for obstacle in scene.obstacles:
        rotation = obstacle.pose.matrix()[:3, :3]
        lowest = min(lowest, float(obstacle.pose.position[2]) - _reach_below(obstacle.shape.model_dump(), rotation))
    return lowest


def _reach_below(shape: dict, rotation: NDArray[np.float64]) -> float:
    """How far below its centre a shape turned by ``rotation`` reaches (meshes: not counted)."""
    axis_z = abs(float(rotation[2, 2]))
    if shape["type"] == "box":
        return float(np.abs(rotation[2]) @ (np.asarray(shape["size"]) / 2))
    if shape["type"] == "sphere":
        return float(shape["radius"])
    if shape["type"] == "cylinder":
        return axis_z * shape["length"] / 2 + shape["radius"] * float(np.sqrt(max(0.0, 1.0 - axis_z**2)))
    if shape["type"] == "capsule":
        return axis_z * shape["length"] / 2 + shape["radius"]
    return 0.0


def _add_environment(spec: "mujoco.MjSpec", settings: SimSettings, floor_z: float = 0.0) -> None:
    """Lights, sky and floor: what makes a render readable."""
    import mujoco

    spec.add_texture(name="sky", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX, builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT, rgb1=[0.92, 0.94, 0.97], rgb2=[0.6, 0.68, 0.78], width=256, height=256)
    spec.add_texture(name="grid", type=mujoco.mjtTexture.mjTEXTURE_2D, builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER, rgb1=[0.82, 0.82, 0.8], rgb2=[0.74, 0.74, 0.72], width=256, height=256)
    material = spec.add_material(name="floor")
    material.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "grid"
    material.texrepeat = [8, 8]
    material.reflectance = 0.05
    spec.worldbody.add_light(name="key", pos=[1.5, 1.0, 3.0], dir=[-0.45, -0.3, -0.85], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL, diffuse=[0.7, 0.7, 0.7], castshadow=True)
    spec.worldbody.add_light(name="fill", pos=[1.5, -1.5, 2.0], dir=[-0.5, 0.5, -0.7], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL, diffuse=[0.3, 0.3, 0.3], castshadow=False)
    spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
    spec.visual.headlight.diffuse = [0.3, 0.3, 0.3]
    spec.visual.global_.offwidth = 1920
    spec.visual.global_.offheight = 1080
    if settings.contact.floor:
        spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[3.0, 3.0, 0.05], pos=[0.0, 0.0, floor_z], material="floor")


def build_sim_model(plan: "Plan", settings: SimSettings = SimSettings(), robot: Optional["Robot"] = None) -> SimModel:
    """The plan's world in MuJoCo: the robot (its URDF, the planner's allowed collisions excluded),
    the scene's obstacles, the object (a free body at ``task.start``) and the servos."""
    import mujoco

    if plan.trajectory is None:
        raise ValueError(f"plan: infeasible ({plan.reason}): it has no trajectory to simulate")
    scene = Scene.from_dict(plan.scene)
    robot = _robot_for(plan, scene, robot)
    planned = set(plan.trajectory.joint_names)
    held = {name: float(value) for name, value in zip(robot.joint_names, robot.fixed_configuration) if name not in planned}
    spec = mujoco.MjSpec.from_string(mujoco_urdf(robot, settings.convex, held))
    spec.option.timestep = settings.timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC if settings.contact.cone == "elliptic" else mujoco.mjtCone.mjCONE_PYRAMIDAL
    spec.option.impratio = settings.contact.impratio
    spec.option.noslip_iterations = settings.contact.noslip_iterations
    _add_environment(spec, settings, floor_height(robot, scene))
    # The URDF's mimic joints come as joint equalities, by default soft enough that an object
    # squeezed in the jaws pushes a mimic finger a centimetre open; a gripper's coupling is rigid.
    # A mimic joint's own limits mean nothing beside its rule (PR2's r_parallel_root_joint, at
    # minus the finger's angle, has limits [0, 0.548]: enforced, they hold the jaws shut), and the
    # planner does not read them either.
    for equality in spec.equalities:
        if equality.type == mujoco.mjtEq.mjEQ_JOINT:
            equality.solref = [max(settings.actuators.mimic_time_constant, 2 * settings.timestep), 1.0]
            equality.solimp = [0.99, 0.999, 0.001, 0.5, 2.0]
            spec.joint(equality.name1).limited = mujoco.mjtLimited.mjLIMITED_FALSE

    gripper_links = {link for arm in robot.arms.values() for link in arm.gripper_links}
    contact = settings.contact
    for body in spec.bodies:
        if body.name == "world":
            continue
        body.gravcomp = 1.0 if settings.actuators.gravity_compensation else 0.0
        for geom in body.geoms:
            if geom.contype == 0 and geom.conaffinity == 0:
                continue  # a visual
            geom.group = COLLISION_GROUP
            if body.name in gripper_links:
                geom.friction, geom.condim = list(contact.finger_friction), contact.condim
                geom.solref, geom.solimp = list(contact.solref), list(contact.solimp)
    # The planner does not check these link pairs (adjacent or never touching): neither does the simulation.
    for first, second in allowed_pairs(robot):
        spec.add_exclude(bodyname1=first, bodyname2=second)

    for obstacle in scene.obstacles:
        for geom in _add_shape(spec, spec.worldbody, obstacle.name, obstacle.shape.model_dump(), scene.base_dir, settings.convex):
            geom.pos, geom.quat, geom.rgba = list(obstacle.pose.position), quat_wxyz(obstacle.pose.orientation), list(OBSTACLE_RGBA)

    start = plan.task.start
    body = spec.worldbody.add_body(name=scene.object.name, pos=list(start.position), quat=quat_wxyz(start.quaternion))
    body.add_freejoint(name=f"{scene.object.name}_free")
    (geom,) = _add_shape(spec, body, scene.object.name, scene.object.shape.model_dump(), scene.base_dir)
    geom.mass, geom.rgba = settings.object.mass, list(OBJECT_RGBA)
    geom.friction, geom.condim = list(settings.object.friction), contact.condim
    geom.solref, geom.solimp = list(contact.solref), list(contact.solimp)

    joint_names = tuple(plan.trajectory.joint_names)
    rates = {side: pad_rates(arm) for side, arm in robot.arms.items()}
    finger_rate = {name: rate for side, arm in robot.arms.items() for name, rate in zip(arm.finger_joints, rates[side])}
    actuators = settings.actuators
    for name in joint_names:
        joint = spec.joint(name)
        if joint is None:
            raise ValueError(f"trajectory.joint_names: joint {name!r} is not in the robot's URDF ({robot.urdf_path})")
        servo = spec.add_actuator(name=f"{name}_servo", target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        if name in finger_rate:
            # Gains at the pad, in the joint's units: a revolute finger (PR2's) turns a pad
            # 8 cm out, so N/m become N m/rad by the rate squared, and force a torque.
            rate = finger_rate[name]
            servo.set_to_position(kp=actuators.finger_kp * rate**2, kv=actuators.finger_kv * rate**2)
            servo.forcelimited, servo.forcerange = True, [-actuators.finger_force * rate, actuators.finger_force * rate]
        else:
            servo.set_to_position(kp=actuators.arm_kp, kv=actuators.arm_kv)
            joint.armature = actuators.arm_armature

    model = spec.compile()
    columns = {name: index for index, name in enumerate(joint_names)}

    def columns_of(names: list[str], what: str) -> NDArray[np.int64]:
        missing = [name for name in names if name not in columns]
        if missing:
            raise ValueError(f"trajectory.joint_names: the {what} joints {missing} are missing")
        return np.array([columns[name] for name in names], dtype=np.int64)

    kinds, arms, labels = _geom_roles(model, robot, scene.object.name)
    object_body = model.body(scene.object.name).id
    _static_links_touch_only_the_object(model, robot, object_body)
    return SimModel(
        model=model,
        xml=spec.to_xml(),
        joint_names=joint_names,
        qpos_index=np.array([model.joint(name).qposadr[0] for name in joint_names], dtype=np.int64),
        dof_index=np.array([model.joint(name).dofadr[0] for name in joint_names], dtype=np.int64),
        actuator_index=np.array([model.actuator(f"{name}_servo").id for name in joint_names], dtype=np.int64),
        arm_columns={side: columns_of(arm.joint_names, f"{side} arm's") for side, arm in robot.arms.items()},
        finger_columns={side: columns_of(arm.finger_joints, f"{side} finger") for side, arm in robot.arms.items()},
        finger_pad_rates=rates,
        object_body=object_body,
        object_qpos=int(model.jnt_qposadr[model.body_jntadr[object_body]]),
        tcp_body={side: model.body(arm.tcp_link).id for side, arm in robot.arms.items()},
        geom_kind=kinds,
        geom_arm=arms,
        geom_label=labels,
        object_shape=scene.object.shape.model_dump(),
        mimic_equalities=tuple(i for i in range(model.neq) if model.eq_type[i] == mujoco.mjtEq.mjEQ_JOINT),
    )


def set_joints(sim: SimModel, data, values: NDArray[np.float64]) -> None:
    """Puts the plan's joints (one value per trajectory column) into ``data.qpos``, and each mimic
    joint where its equality puts it (the URDF's rule): the plan carries the actuated finger only."""
    model = sim.model
    data.qpos[sim.qpos_index] = values
    for index in sim.mimic_equalities:
        follower, leader = model.eq_obj1id[index], model.eq_obj2id[index]
        offset, multiplier = model.eq_data[index][:2]
        data.qpos[model.jnt_qposadr[follower]] = offset + multiplier * data.qpos[model.jnt_qposadr[leader]]


def pad_rates(arm: "Arm") -> NDArray[np.float64]:
    """How far [m] a finger pad moves per unit of each finger joint: the jaws' opening beyond their
    closed gap over the joints' strokes, where one finger joint moves both pads (a mimic pair) or
    each its own. 1 for prismatic fingers; PR2's revolute ones move a pad 8 cm per radian."""
    gripper = arm.gripper
    strokes = np.abs(np.asarray(gripper.open) - np.asarray(gripper.closed))
    if gripper.max_opening is None or strokes.sum() <= 0:
        return np.ones(len(strokes))
    pads_per_joint = 2.0 / len(strokes)
    return np.full(len(strokes), (gripper.max_opening - gripper.closed_width) / (pads_per_joint * strokes.sum()))


#: Contact bit of the robot's static links and the object (every other geom keeps bit 1).
STATIC_LINK_BIT = 2


def _static_links_touch_only_the_object(model: "mujoco.MjModel", robot: "Robot", object_body: int) -> None:
    """MuJoCo collides a mesh as its convex hull, and even split into convex pieces a mesh is
    over-filled (V-HACD's pieces of Baxter's pedestal hold 1.5 times its volume): a static link
    would swell over the space the arms move in. The planner and the oracle check the arms against
    the true meshes, so in the simulation the robot's static links touch only the object (which may
    fall on them); links that an arm joint moves keep every contact."""
    arm_joints = {name for arm in robot.arms.values() for name in arm.joint_names}
    moved = np.zeros(model.nbody, dtype=bool)
    for body in range(1, model.nbody):
        joints = range(model.body_jntadr[body], model.body_jntadr[body] + model.body_jntnum[body])
        moved[body] = moved[model.body_parentid[body]] or any(model.joint(j).name in arm_joints for j in joints)
    for geom in range(model.ngeom):
        body = int(model.geom_bodyid[geom])
        if model.geom_contype[geom] == 0 and model.geom_conaffinity[geom] == 0:
            continue
        if body == object_body:
            model.geom_contype[geom] |= STATIC_LINK_BIT
            model.geom_conaffinity[geom] |= STATIC_LINK_BIT
        elif body != 0 and not moved[body] and model.body_rootid[body] != object_body:
            model.geom_contype[geom] = STATIC_LINK_BIT
            model.geom_conaffinity[geom] = STATIC_LINK_BIT


def _geom_roles(model: "mujoco.MjModel", robot: "Robot", object_name: str) -> tuple[NDArray[np.int64], NDArray[np.int64], tuple[str, ...]]:
    gripper = {link: ARM_CODES[side] for side, arm in robot.arms.items() for link in arm.gripper_links}
    arm_links = {link: ARM_CODES[side] for side, arm in robot.arms.items() for link in arm.link_names}
    kinds, arms, labels = [], [], []
    for geom in range(model.ngeom):
        body = model.body(int(model.geom_bodyid[geom])).name
        name = model.geom(geom).name
        if body == object_name:
            kind, arm, label = OBJECT, NO_ARM, object_name
        elif model.geom_bodyid[geom] == 0:
            kind, arm, label = (FLOOR, NO_ARM, "floor") if name == "floor" else (OBSTACLE, NO_ARM, name.split(PIECE_MARK, 1)[0])
        elif body in gripper:
            kind, arm, label = GRIPPER, gripper[body], body
        elif body in arm_links:
            kind, arm, label = ARM_LINK, arm_links[body], body
        else:
            kind, arm, label = ROBOT_BODY, NO_ARM, body
        kinds.append(kind)
        arms.append(arm)
        labels.append(label)
    return np.array(kinds, dtype=np.int64), np.array(arms, dtype=np.int64), tuple(labels)
