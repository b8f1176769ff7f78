"""The simulation's settings: physics, actuators, the object, the verdict. Choices: docs/simulation.md."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field, PositiveFloat, PositiveInt


class _Settings(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class ObjectSettings(_Settings):
    """The manipulated object: a free body."""

    #: Its mass [kg] (the inertia follows from its shape, taken as uniform).
    mass: PositiveFloat = 0.3
    #: Sliding, torsional [m] and rolling [m] friction; MuJoCo takes the larger of two geoms' values.
    friction: tuple[PositiveFloat, float, float] = (1.0, 0.01, 0.0001)


class ContactSettings(_Settings):
    """How contacts behave (MuJoCo's soft contacts)."""

    #: Contact dimensionality of the object's and the fingers' geoms: 4 adds torsional friction,
    #: which keeps an object gripped off its centre from turning about the finger axis.
    condim: int = Field(4, ge=1, le=6)
    #: The fingers' friction (sliding, torsional, rolling); the finger pads are rubbery.
    finger_friction: tuple[PositiveFloat, float, float] = (1.2, 0.02, 0.0001)
    #: MuJoCo's contact stiffness and damping (time constant [s], damping ratio) of the object's and the
    #: fingers' geoms: twice the timestep, the stiffest MuJoCo allows. At 5 ms a box held 6 cm off its
    #: centre crept 13 mm out of Baxter's fingers over a 2 s carry; slips are about 30% smaller.
    solref: tuple[PositiveFloat, PositiveFloat] = (0.004, 1.0)
    #: MuJoCo's impedance (dmin, dmax, width [m], midpoint, power) of the same geoms.
    solimp: tuple[float, float, float, float, float] = (0.95, 0.99, 0.001, 0.5, 2.0)
    #: Elliptic friction cones with a high impedance ratio: grasps slip far less than with pyramids.
    cone: str = Field("elliptic", pattern="^(elliptic|pyramidal)$")
    impratio: PositiveFloat = 10.0
    #: Iterations of MuJoCo's no-slip solver: without it soft contacts creep, and a held object
    #: slides out of the hand by centimetres over a long carry.
    noslip_iterations: int = Field(5, ge=0)
    #: A floor, so that a dropped object lands somewhere: at z = 0, or lower where the robot or
    #: an obstacle reaches below it (a robot whose frame is at its torso).
    floor: bool = True


class ConvexSettings(_Settings):
    """How the meshes the simulation collides are split into convex pieces (V-HACD), since MuJoCo
    collides each mesh geom as its convex hull."""

    #: Most pieces per mesh; 1 keeps every mesh whole (its hull).
    max_pieces: int = Field(16, ge=1, le=64)
    #: V-HACD's voxel count: more is finer and slower.
    resolution: int = Field(100_000, ge=10_000, le=10_000_000)
    #: A closed mesh whose hull holds at most this times its volume stays whole.
    max_hull_ratio: float = Field(1.2, ge=1.0)


class ActuatorSettings(_Settings):
    """Position servos on every actuated joint, with the plan's velocity fed forward."""

    #: Arm joints: stiffness [N m/rad] and damping [N m s/rad].
    arm_kp: PositiveFloat = 4000.0
    arm_kv: PositiveFloat = 200.0
    #: Reflected rotor inertia added to each arm joint [kg m²]: keeps stiff servos stable at the timestep.
    arm_armature: float = Field(0.1, ge=0.0)
    #: Fingers: stiffness [N/m], damping [N s/m] and the largest force [N] each finger pushes with,
    #: at the pad (a revolute finger's servo takes them through its pad's lever).
    finger_kp: PositiveFloat = 3000.0
    finger_kv: PositiveFloat = 40.0
    finger_force: PositiveFloat = 40.0
    #: Time constant [s] of the constraints that tie mimic finger joints to the one they follow
    #: (MuJoCo's solref; at least twice the timestep).
    mimic_time_constant: PositiveFloat = 0.004
    #: While closed on the object, each finger is commanded this far [m] past the plan's grasp value,
    #: so that it squeezes (kp × squeeze, capped at finger_force).
    squeeze: float = Field(0.01, ge=0.0)
    #: The robot's links are gravity-compensated (as a real arm's controller does); the object is not.
    gravity_compensation: bool = True


class VerdictSettings(_Settings):
    """When the object has arrived, and what counts as an event on the way."""

    #: Position error [m] and angle error [deg] to the goal within which the object has arrived.
    position_tolerance: PositiveFloat = 0.02
    angle_tolerance_deg: PositiveFloat = 10.0
    #: The object stands upright when its z axis is within this angle [deg] of the goal's.
    upright_tolerance_deg: PositiveFloat = 10.0
    #: The object slipped in the hand when it moved this far [m] from its planned place in the hand.
    slip_tolerance: PositiveFloat = 0.02
    #: The object was disturbed when it moved this far [m] while resting, before its pickup.
    disturbed_tolerance: PositiveFloat = 0.01
    #: The object resting within this distance [m] of the start or the goal may touch its support.
    rest_tolerance: PositiveFloat = 0.02
    #: A hand may touch the object this long [s] before and after its hold (the jaws' timing).
    hold_slack: float = Field(0.1, ge=0.0)


class SimSettings(_Settings):
    """Everything the simulation of a plan takes, with documented defaults (docs/simulation.md)."""

    #: MuJoCo's timestep [s]; the plan's trajectory is interpolated to it.
    timestep: PositiveFloat = 0.002
    #: Simulated time [s] after the trajectory's end, for the object to come to rest.
    settle_time: float = Field(0.5, ge=0.0)
    #: Object poses are checked (slips, drops) every this many steps; contacts at every step.
    monitor_every: PositiveInt = 5
    object: ObjectSettings = ObjectSettings()
    contact: ContactSettings = ContactSettings()
    convex: ConvexSettings = ConvexSettings()
    actuators: ActuatorSettings = ActuatorSettings()
    verdict: VerdictSettings = VerdictSettings()
