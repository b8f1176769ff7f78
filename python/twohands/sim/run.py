"""A plan executed in MuJoCo: the servos follow the timed trajectory, the fingers squeeze the object,
and the run is watched for drops, slips and contacts the plan did not expect. docs/simulation.md."""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Optional

import numpy as np
from numpy.typing import NDArray

from .model import GRIPPER, LEFT, OBJECT, OBSTACLE, SimModel, build_sim_model, set_joints
from .outcome import ContactEvent, Event, Recording, SimResult, pose_errors, verdict
from .settings import SimSettings

if TYPE_CHECKING:
    from ..plan import Hold, Plan
    from ..robot import Robot

ARMS = ("left", "right")


def body_pose(data, body: int) -> NDArray[np.float64]:
    pose = np.eye(4)
    pose[:3, :3] = data.xmat[body].reshape(3, 3)
    pose[:3, 3] = data.xpos[body]
    return pose


def _close_end(plan: "Plan", hold: "Hold") -> float:
    """When the hold's jaws have closed (the end of its "close" motion)."""
    ends = [s.t_end for s in plan.segments if s.name == f"{hold.arm}: close" and hold.t_start - 1e-9 <= s.t_start <= hold.t_end]
    return min(ends, default=hold.t_start)


def _open_start(plan: "Plan", hold: "Hold") -> float:
    starts = [s.t_start for s in plan.segments if s.name == f"{hold.arm}: open" and hold.t_start <= s.t_end <= hold.t_end + 1e-9]
    return max(starts, default=hold.t_end)


def references(plan: "Plan", sim: SimModel, times: NDArray[np.float64], settings: SimSettings) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The servos' targets at ``times`` (ascending; past the trajectory's end it holds still): the
    trajectory interpolated (positions, and velocities as the slope between steps), each finger
    pushed ``squeeze`` past the plan's value, the way it closes, in proportion to how far the jaws
    have closed in a hold."""
    trajectory = plan.trajectory
    positions = trajectory.at(np.clip(times, trajectory.time[0], trajectory.time[-1])).reshape(len(times), -1)
    velocities = np.gradient(positions, times, axis=0) if len(times) > 1 else np.zeros_like(positions)
    for hold in plan.holds:
        columns = sim.finger_columns[hold.arm]
        inside = (times >= hold.t_start) & (times <= hold.t_end)
        if not inside.any() or settings.actuators.squeeze == 0:
            continue
        squeeze = settings.actuators.squeeze / sim.finger_pad_rates[hold.arm]  # in the joints' units
        fingers = positions[np.ix_(inside, columns)]
        # A hold begins as the jaws start to close: its first value is the open one, the farthest
        # from it the closed one, on whichever side the joint closes (a config may give a finger
        # whose joint value rises as it closes).
        opened = fingers[0]
        closed = fingers[np.argmax(np.abs(fingers - opened), axis=0), np.arange(fingers.shape[1])]
        travel = closed - opened
        span = np.where(np.abs(travel) > 1e-9, travel, 1.0)
        closure = np.clip((fingers - opened) / span, 0.0, 1.0)
        positions[np.ix_(inside, columns)] = fingers + np.sign(travel) * squeeze * closure
    return positions, velocities


#: What a pair of geoms in contact is, for the report (``_Contacts``).
TOUCH_LEFT, TOUCH_RIGHT, ON_SUPPORT, UNEXPECTED, IGNORED = range(5)


class _Contacts:
    """Aggregates the contacts that the plan did not expect, by the pair of names. Called at every
    step with a handful of contacts: plain Python over them beats numpy's per-call overhead."""

    def __init__(self, sim: SimModel) -> None:
        self.sim = sim
        self.kinds: dict[tuple[int, int], int] = {}
        self.events: dict[tuple[str, str], list] = {}

    def _kind(self, pair: tuple[int, int]) -> int:
        sim = self.sim
        first, second = pair
        labels = sorted((sim.geom_label[first], sim.geom_label[second]))
        if labels[0] == labels[1]:
            return IGNORED
        kinds = (int(sim.geom_kind[first]), int(sim.geom_kind[second]))
        if OBJECT in kinds:
            other = second if kinds[0] == OBJECT else first
            if sim.geom_kind[other] == GRIPPER:
                return TOUCH_LEFT if sim.geom_arm[other] == LEFT else TOUCH_RIGHT
            if sim.geom_kind[other] == OBSTACLE:
                return ON_SUPPORT
        return UNEXPECTED

    def record(self, data, t: float, left_may_touch: bool, right_may_touch: bool, resting: bool) -> None:
        count = data.ncon
        if count == 0:
            return
        geoms = data.contact.geom[:count].tolist()
        depths = None
        seen = set()
        for index, (first, second) in enumerate(geoms):
            pair = (first, second)
            kind = self.kinds.get(pair)
            if kind is None:
                kind = self.kinds[pair] = self._kind(pair)
            if kind == IGNORED or (kind == TOUCH_LEFT and left_may_touch) or (kind == TOUCH_RIGHT and right_may_touch) or (kind == ON_SUPPORT and resting):
                continue
            if depths is None:
                depths = data.contact.dist[:count].tolist()
            names = tuple(sorted((self.sim.geom_label[first], self.sim.geom_label[second])))
            depth = max(0.0, -depths[index])
            event = self.events.get(names)
            if event is None:
                self.events[names] = [t, t, 1, depth]
            else:
                if names not in seen:  # one step counts once, however many contact points
                    event[2] += 1
                event[1], event[3] = t, max(event[3], depth)
            seen.add(names)

    def report(self) -> list[ContactEvent]:
        return sorted(
            (ContactEvent(a, b, float(t0), float(t1), steps, depth) for (a, b), (t0, t1, steps, depth) in self.events.items()),
            key=lambda event: event.t_first,
        )


def simulate(plan: "Plan", settings: SimSettings = SimSettings(), robot: Optional["Robot"] = None, frame_rate: Optional[float] = None) -> SimResult:
    """Executes ``plan`` in MuJoCo and measures where the object ends. ``frame_rate`` (frames per
    simulated second) records the states for a render (``SimResult.recording``)."""
    sim = build_sim_model(plan, settings, robot)
    return run(plan, sim, settings, frame_rate)


class _Watch:
    """What is checked every ``monitor_every`` steps: tracking, a disturbed object before its
    pickup, and, while each hold is firm (jaws closed, not yet opening), slips and drops."""

    def __init__(self, plan: "Plan", sim: SimModel, q_ref: NDArray[np.float64], settings: SimSettings) -> None:
        self.sim, self.q_ref, self.verdicts = sim, q_ref, settings.verdict
        self.firm = [(hold, _close_end(plan, hold), _open_start(plan, hold), np.asarray(hold.object_in_tcp.position)) for hold in plan.holds]
        self.first_pickup = min((h.t_start for h in plan.holds), default=np.inf)
        self.rests = [plan.task.start.matrix()[:3, 3], plan.task.goal.matrix()[:3, 3]]
        self.arm_columns = np.concatenate([sim.arm_columns[arm] for arm in ARMS])
        self.arm_qpos = sim.qpos_index[self.arm_columns]
        self.events: list[Event] = []
        self.slips = [0.0] * len(self.firm)
        self.lost_since: dict[int, float] = {}
        self.dropped: set[int] = set()
        self.disturbed = False
        #: Whether the object rests within ``rest_tolerance`` of its start or goal (it may touch its support).
        self.resting = True
        self.max_error, self.max_joint, self.max_time = 0.0, "", float(plan.trajectory.time[0])

    def observe(self, data, k: int, t: float) -> None:
        verdicts = self.verdicts
        position = data.xpos[self.sim.object_body]
        self.resting = any(np.linalg.norm(position - rest) <= verdicts.rest_tolerance for rest in self.rests)
        errors = np.abs(data.qpos[self.arm_qpos] - self.q_ref[k, self.arm_columns])
        worst = int(np.argmax(errors))
        if errors[worst] > self.max_error:
            self.max_error, self.max_joint, self.max_time = float(errors[worst]), self.sim.joint_names[self.arm_columns[worst]], t
        moved = float(np.linalg.norm(position - self.rests[0]))
        if not self.disturbed and t < self.first_pickup and moved > verdicts.disturbed_tolerance:
            self.disturbed = True
            self.events.append(Event("disturbed", t, f"the object moved {moved * 100:.1f} cm from its start before the pickup"))
        for index, (hold, closed, opening, planned) in enumerate(self.firm):
            if not closed <= t <= opening or index in self.dropped:
                continue
            tcp = self.sim.tcp_body[hold.arm]
            slip = float(np.linalg.norm(data.xmat[tcp].reshape(3, 3).T @ (position - data.xpos[tcp]) - planned))
            if slip > verdicts.slip_tolerance >= self.slips[index]:
                self.events.append(Event("slipped", t, f"the object slipped {slip * 100:.1f} cm from its place in the {hold.arm} hand"))
            self.slips[index] = max(self.slips[index], slip)
            if _touches(data, self.sim, hold.arm):
                self.lost_since.pop(index, None)
                continue
            since = self.lost_since.setdefault(index, t)
            if t - since >= DROP_TIME:
                self.dropped.add(index)
                self.events.append(Event("dropped", since, f"the {hold.arm} hand lost the object (no finger contact) {slip * 100:.1f} cm from its place in the hand"))


#: No contact with the holding fingers this long [s] during a firm hold is a drop.
DROP_TIME = 0.05


def run(plan: "Plan", sim: SimModel, settings: SimSettings = SimSettings(), frame_rate: Optional[float] = None) -> SimResult:
    """Executes ``plan`` on an already built model (see :func:`simulate`)."""
    import mujoco

    model = sim.model
    data = mujoco.MjData(model)
    trajectory = plan.trajectory
    dt = model.opt.timestep
    t0 = trajectory.time[0]
    steps = int(np.ceil((trajectory.duration + settings.settle_time) / dt))
    times = t0 + dt * np.arange(1, steps + 1)
    q_ref, qd_ref = references(plan, sim, times, settings)
    # A position servo with damping kv drives kp (q* - q) - kv q̇; aiming it at q* + (kv/kp) q̇* makes
    # it kp (q* - q) + kv (q̇* - q̇): the plan's velocity fed forward, no lag.
    ratio = model.actuator_gainprm[sim.actuator_index, 0]
    kv = -model.actuator_biasprm[sim.actuator_index, 2]
    controls = np.zeros((steps, model.nu))
    controls[:, sim.actuator_index] = q_ref + qd_ref * (kv / ratio)
    set_joints(sim, data, trajectory.at(t0))
    mujoco.mj_forward(model, data)

    # When each hand may touch the object: its holds, widened by the jaws' slack.
    slack = settings.verdict.hold_slack
    may_touch = {arm: np.zeros(steps, dtype=bool) for arm in ARMS}
    for hold in plan.holds:
        may_touch[hold.arm] |= (times >= hold.t_start - slack) & (times <= hold.t_end + slack)
    left_may_touch, right_may_touch = may_touch["left"].tolist(), may_touch["right"].tolist()
    contacts = _Contacts(sim)
    watch = _Watch(plan, sim, q_ref, settings)
    frame_every = None if frame_rate is None else max(1, int(round(1.0 / (frame_rate * dt))))
    frames_t, frames_q = [t0], [data.qpos.copy()]

    step_times = times.tolist()
    begin = time.perf_counter()
    for k in range(steps):
        data.ctrl[:] = controls[k]
        mujoco.mj_step(model, data)
        t = step_times[k]
        contacts.record(data, t, left_may_touch[k], right_may_touch[k], watch.resting)
        if frame_every is not None and (k + 1) % frame_every == 0:
            frames_t.append(t)
            frames_q.append(data.qpos.copy())
        if (k + 1) % settings.monitor_every == 0:
            watch.observe(data, k, t)
    wall = time.perf_counter() - begin

    mujoco.mj_kinematics(model, data)  # a step leaves the poses of its start
    final = body_pose(data, sim.object_body)
    position_error, angle_error, axis_error = pose_errors(final, plan.task.goal.matrix(), sim.object_shape)
    events = sorted(watch.events, key=lambda event: event.t)
    arrived, upright, reason = verdict(position_error, angle_error, axis_error, events, settings.verdict)
    sim_time = steps * dt
    if frame_every is not None and frames_t[-1] != step_times[-1]:
        frames_t.append(step_times[-1])
        frames_q.append(data.qpos.copy())
    return SimResult(
        arrived=arrived,
        reason=reason,
        final_pose=final,
        position_error=position_error,
        angle_error_deg=angle_error,
        upright_error_deg=axis_error,
        upright=upright,
        max_tracking_error=watch.max_error,
        max_tracking_joint=watch.max_joint,
        max_tracking_time=watch.max_time,
        max_slip=max(watch.slips, default=0.0),
        events=events,
        unexpected_contacts=contacts.report(),
        sim_time=sim_time,
        wall_time=wall,
        real_time_factor=sim_time / wall if wall > 0 else float("inf"),
        recording=None if frame_every is None else Recording(np.asarray(frames_t), np.asarray(frames_q)),
    )


def _touches(data, sim: SimModel, arm: str) -> bool:
    """Whether the object touches ``arm``'s gripper now."""
    count = data.ncon
    if count == 0:
        return False
    geoms = np.asarray(data.contact.geom[:count])
    kinds, arms = sim.geom_kind[geoms], sim.geom_arm[geoms]
    code = 1 if arm == "left" else 2
    gripper = (kinds == GRIPPER) & (arms == code)
    return bool(np.any((kinds[:, 0] == OBJECT) & gripper[:, 1] | (kinds[:, 1] == OBJECT) & gripper[:, 0]))

