"""The plan's states as MuJoCo configurations, without physics: the joints from the trajectory, the
object where ``holds`` puts it (in a hand, else where it was last put)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ..poses import matrix_to_quaternion
from ..sim.model import SimModel, quat_wxyz, set_joints
from ..sim.run import body_pose

if TYPE_CHECKING:
    from ..plan import Plan


def plan_states(plan: "Plan", sim: SimModel, times: NDArray[np.float64]) -> NDArray[np.float64]:
    """qpos (len(times), nq) of the plan at ``times`` (ascending)."""
    import mujoco

    model = sim.model
    data = mujoco.MjData(model)
    joints = plan.trajectory.at(np.atleast_1d(times)).reshape(len(np.atleast_1d(times)), -1)
    rest = plan.task.start.matrix()
    # Where each hold leaves the object: the hand's pose at the hold's end.
    put_down = {id(hold): _tcp_pose_at(sim, data, plan.trajectory.at(hold.t_end), hold.arm) @ hold.object_in_tcp.matrix() for hold in plan.holds}
    states = np.empty((len(joints), model.nq))
    for index, (t, row) in enumerate(zip(np.atleast_1d(times), joints)):
        data.qpos[:] = model.qpos0
        set_joints(sim, data, row)
        mujoco.mj_kinematics(model, data)
        # The last hold to start is the hand that has the object (the taker, during the exchange).
        ended = [hold for hold in plan.holds if hold.t_end < t]
        holding = plan.holding(t)
        if holding:
            hold = max(holding, key=lambda h: h.t_start)
            pose = body_pose(data, sim.tcp_body[hold.arm]) @ hold.object_in_tcp.matrix()
        elif ended:
            hold = max(ended, key=lambda h: h.t_end)
            pose = put_down[id(hold)]
        else:
            pose = rest
        address = sim.object_qpos
        data.qpos[address : address + 3] = pose[:3, 3]
        data.qpos[address + 3 : address + 7] = quat_wxyz(matrix_to_quaternion(pose[:3, :3]))
        states[index] = data.qpos
    return states


def _tcp_pose_at(sim: SimModel, data, joints: NDArray[np.float64], arm: str) -> NDArray[np.float64]:
    import mujoco

    set_joints(sim, data, joints)
    mujoco.mj_kinematics(sim.model, data)
    return body_pose(data, sim.tcp_body[arm])
