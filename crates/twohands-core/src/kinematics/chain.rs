//! Forward kinematics and the geometric Jacobian over an [`ArmChain`] and its workspace.

use nalgebra::Vector3;

use crate::math::Frame;
use crate::model::{ArmChain, ChainLink};

/// Workspace for one chain: reuse it across calls so that no call allocates.
#[derive(Clone, Debug)]
pub struct ChainData {
    /// World frame of each joint after its motion (z = joint axis).
    pub joint_frames: Vec<Frame>,
    pub tcp: Frame,
    /// Geometric Jacobian columns: [linear; angular] at the TCP origin, in world axes.
    pub jacobian: Vec<[f64; 6]>,
}

impl ChainData {
    pub fn new(chain: &ArmChain) -> Self {
        Self { joint_frames: vec![Frame::IDENTITY; chain.dof()], tcp: Frame::IDENTITY, jacobian: vec![[0.0; 6]; chain.dof()] }
    }
}

impl ArmChain {
    /// World poses of the links this chain carries, after [`forward_kinematics`].
    pub fn link_pose(&self, data: &ChainData, link: &ChainLink) -> Frame {
        match link.joint {
            None => self.base_pose.compose(&link.offset),
            Some(j) => data.joint_frames[j].compose(&link.offset),
        }
    }
}

/// Fills `data.joint_frames` and `data.tcp`. `q` must have `chain.dof()` finite values.
#[inline]
pub fn forward_kinematics(chain: &ArmChain, data: &mut ChainData, q: &[f64]) {
    debug_assert_eq!(q.len(), chain.dof());
    let mut frame = chain.base_pose;
    for ((joint, &value), out) in chain.joints.iter().zip(q).zip(data.joint_frames.iter_mut()) {
        frame = frame.compose(&joint.pre);
        if joint.prismatic {
            frame.translate_local_z(value);
        } else {
            let (sin, cos) = crate::math::sin_cos(value);
            frame.rotate_local_z(sin, cos);
        }
        *out = frame;
    }
    data.tcp = frame.compose(&chain.tcp_offset);
}

/// Fills `data.jacobian` from the frames of the last [`forward_kinematics`] call.
#[inline]
pub fn jacobian(chain: &ArmChain, data: &mut ChainData) {
    let tcp = data.tcp.translation;
    for ((joint, frame), column) in chain.joints.iter().zip(&data.joint_frames).zip(data.jacobian.iter_mut()) {
        let axis = frame.rotation.column(2);
        if joint.prismatic {
            *column = [axis[0], axis[1], axis[2], 0.0, 0.0, 0.0];
        } else {
            let r = tcp - frame.translation;
            let linear = Vector3::new(axis[1] * r[2] - axis[2] * r[1], axis[2] * r[0] - axis[0] * r[2], axis[0] * r[1] - axis[1] * r[0]);
            *column = [linear[0], linear[1], linear[2], axis[0], axis[1], axis[2]];
        }
    }
}
