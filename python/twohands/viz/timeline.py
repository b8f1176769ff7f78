"""What a plan shows at a time t: the robot's configuration, the object's pose, the motion under way.

Read from the plan file alone (docs/plan-format.md): the trajectory linearly interpolated between
its samples, and the object in a hand while a hold is in force, else where it was last put.
"""

from __future__ import annotations

from typing import Optional

import numpy as np
from numpy.typing import NDArray

from ..plan import Hold, Plan
from ..robot import Robot
from ..scene import SceneError


class PlanTimeline:
    """The plan's timeline on ``robot``; a plan without a trajectory (infeasible) stands still at home."""

    def __init__(self, plan: Plan, robot: Robot) -> None:
        self.plan = plan
        self.robot = robot
        self.home = robot.full_configuration()
        trajectory = plan.trajectory
        if trajectory is None:
            self.start_time = self.end_time = 0.0
            self._columns = np.zeros(0, dtype=np.int64)
            self._holds, self._put_down = [], []
            return
        index = {name: i for i, name in enumerate(robot.joint_names)}
        unknown = [name for name in trajectory.joint_names if name not in index]
        if unknown:
            raise SceneError(f"trajectory.joint_names: robot '{robot.name}' has no joint(s) {unknown}")
        self._columns = np.array([index[name] for name in trajectory.joint_names], dtype=np.int64)
        self._times = np.asarray(trajectory.time, dtype=np.float64)
        self._positions = trajectory.positions()
        self.start_time, self.end_time = float(self._times[0]), float(self._times[-1])
        # Where each hold leaves the object, in hold order: the resting pose after it.
        self._holds = sorted(plan.holds, key=lambda hold: hold.t_start)
        self._put_down = [self._held_pose(hold, hold.t_end) for hold in self._holds]

    @property
    def duration(self) -> float:
        return self.end_time - self.start_time

    def clamp(self, t: float) -> float:
        return min(max(float(t), self.start_time), self.end_time)

    def configuration(self, t: float) -> NDArray[np.float64]:
        """The robot's full configuration at ``t`` (clamped into the trajectory's span)."""
        q = self.home.copy()
        if len(self._columns):
            t = self.clamp(t)
            q[self._columns] = [np.interp(t, self._times, column) for column in self._positions.T]
        return q

    def tcp_pose(self, arm: str, t: float) -> NDArray[np.float64]:
        chain = self.robot.arms[arm]
        return chain.fk(self.configuration(t)[chain.model_q_indices])

    def _held_pose(self, hold: Hold, t: float) -> NDArray[np.float64]:
        # The plan file gives the object in the hold's tcp_link frame (a tip_link's, for configs
        # with a tcp_offset), not at the TCP.
        return self.robot.link_poses(self.configuration(t))[hold.tcp_link] @ hold.object_in_tcp.matrix()

    def object_pose(self, t: float) -> NDArray[np.float64]:
        """In the hand that holds it (the later hold during an exchange: both give the same pose),
        else where the last hold put it, else at the task's start."""
        held: Optional[Hold] = None
        last_put: Optional[NDArray[np.float64]] = None
        for hold, put_down in zip(self._holds, self._put_down):
            if hold.t_start <= t <= hold.t_end:
                held = hold
            elif hold.t_end < t:
                last_put = put_down
        if held is not None:
            return self._held_pose(held, t)
        return last_put if last_put is not None else self.plan.task.start.matrix()

    def segments(self, t: float) -> list[str]:
        """The names of the motions under way at ``t`` (the two arms' may overlap)."""
        return [segment.name for segment in self.plan.segments if segment.t_start <= t <= segment.t_end]
