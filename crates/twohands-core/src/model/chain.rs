//! A serial chain from an arm's base link to its TCP, flattened out of the URDF tree (immutable;
//! its workspace and algorithms are in `kinematics`).

use nalgebra::Vector3;

use super::tree::{JointKind, Model};
use crate::math::{rotation_z_to, Frame};
use crate::{Error, Result};

/// One movable joint of a chain. Its frame is rotated so that the joint moves
/// about (or along) its local z axis: the hot loop then needs no general
/// axis-angle rotation, only a mix of two columns.
#[derive(Clone, Debug)]
pub struct ChainJoint {
    /// From the previous joint's moved frame (or the arm base) to this joint's frame.
    pub pre: Frame,
    pub prismatic: bool,
    /// A revolute joint without limits: its value may be taken modulo 2π.
    pub continuous: bool,
}

/// A link carried by the chain, placed relative to the joint that moves it.
#[derive(Clone, Debug)]
pub struct ChainLink {
    pub link: usize,
    pub name: String,
    /// Index of the chain joint that moves this link; `None` for links fixed to the base.
    pub joint: Option<usize>,
    pub offset: Frame,
}

#[derive(Clone, Debug)]
pub struct ArmChain {
    /// World pose of the arm's base link, with non-arm joints at their fixed values.
    pub base_pose: Frame,
    pub joints: Vec<ChainJoint>,
    /// From the last joint's moved frame to the TCP.
    pub tcp_offset: Frame,
    pub joint_names: Vec<String>,
    /// Indices of this arm's joints in the model's full configuration.
    pub model_q_indices: Vec<usize>,
    pub model_joints: Vec<usize>,
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
    pub velocity: Vec<f64>,
    pub effort: Vec<f64>,
    /// Limits to sample from: the position limits, with continuous joints in [-π, π].
    pub sample_lower: Vec<f64>,
    pub sample_upper: Vec<f64>,
    pub links: Vec<ChainLink>,
}

impl ArmChain {
    /// `None` when `tip` is not below `base` in the tree.
    pub fn new(model: &Model, base: usize, tip: usize, tcp_offset: Frame, fixed_configuration: &[f64]) -> Option<ArmChain> {
        let path = model.joint_path(base, tip)?;
        let root_path = model.joint_path(model.root_link, base).expect("every link is below the root");
        let mut base_pose = Frame::IDENTITY;
        for &ji in &root_path {
            let value = model.joint_value(ji, fixed_configuration);
            base_pose = base_pose.compose(&model.joints[ji].origin).compose(&model.joint_motion(ji, value));
        }
        let mut chain = ArmChain {
            base_pose,
            joints: Vec::new(),
            tcp_offset: Frame::IDENTITY,
            joint_names: Vec::new(),
            model_q_indices: Vec::new(),
            model_joints: Vec::new(),
            lower: Vec::new(),
            upper: Vec::new(),
            velocity: Vec::new(),
            effort: Vec::new(),
            sample_lower: Vec::new(),
            sample_upper: Vec::new(),
            links: vec![ChainLink { link: base, name: model.links[base].name.clone(), joint: None, offset: Frame::IDENTITY }],
        };
        // `pending` runs from the last moved joint frame (or the base) to the current link.
        let mut pending = Frame::IDENTITY;
        for &ji in &path {
            let joint = &model.joints[ji];
            pending = pending.compose(&joint.origin);
            if joint.kind.is_movable() {
                let align = rotation_z_to(&joint.axis);
                chain.joints.push(ChainJoint {
                    pre: pending.compose(&Frame::new(align, Vector3::zeros())),
                    prismatic: joint.kind == JointKind::Prismatic,
                    continuous: joint.kind == JointKind::Continuous,
                });
                pending = Frame::new(align.transpose(), Vector3::zeros());
                chain.joint_names.push(joint.name.clone());
                chain.model_q_indices.push(joint.q_index.expect("movable joints have a q index"));
                chain.model_joints.push(ji);
                let l = joint.limits;
                chain.lower.push(l.lower);
                chain.upper.push(l.upper);
                chain.velocity.push(l.velocity);
                chain.effort.push(l.effort);
                let continuous = joint.kind == JointKind::Continuous;
                chain.sample_lower.push(if continuous { -std::f64::consts::PI } else { l.lower });
                chain.sample_upper.push(if continuous { std::f64::consts::PI } else { l.upper });
            }
            chain.links.push(ChainLink {
                link: joint.child_link,
                name: model.links[joint.child_link].name.clone(),
                joint: chain.joints.len().checked_sub(1),
                offset: pending,
            });
        }
        chain.tcp_offset = pending.compose(&tcp_offset);
        Some(chain)
    }

    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    pub fn check_configuration(&self, q: &[f64]) -> Result<()> {
        if q.len() != self.dof() {
            return Err(Error::shape("q", format!("{} joint values {:?}", self.dof(), self.joint_names), format!("{} values", q.len())));
        }
        crate::error::check_finite("q", q)
    }
}
