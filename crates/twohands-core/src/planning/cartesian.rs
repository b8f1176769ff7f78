//! Straight lines of the TCP (approach, lift, place, retreat): poses spaced along the line, each
//! solved by IK from the previous configuration, kept only where the arm moves continuously.

use nalgebra::UnitQuaternion;

use super::validity::MotionValidity;
use crate::ik::{IkSolver, IkWorkspace};
use crate::math::Frame;
use crate::{Error, Result};

#[derive(Clone, Debug, PartialEq)]
pub struct CartesianSettings {
    /// Spacing of the poses along the line [m].
    pub position_step: f64,
    /// ... and in rotation [rad].
    pub rotation_step: f64,
    /// The largest change of any joint between two consecutive poses [rad]: more is a jump
    /// through another IK branch, not a straight line.
    pub max_joint_step: f64,
}

impl Default for CartesianSettings {
    fn default() -> Self {
        Self { position_step: 0.005, rotation_step: 0.05, max_joint_step: 0.25 }
    }
}

impl CartesianSettings {
    pub fn validate(&self) -> Result<()> {
        for (field, value) in [("position_step", self.position_step), ("rotation_step", self.rotation_step), ("max_joint_step", self.max_joint_step)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(Error::invalid(format!("cartesian.{field}"), format!("must be positive and finite, got {value}")));
            }
        }
        Ok(())
    }
}

/// Why a straight line failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CartesianFailure {
    /// No IK solution near the previous configuration at this fraction of the line.
    NoIk { fraction_permille: u32 },
    /// The motion between two consecutive configurations collides.
    Collision { fraction_permille: u32 },
}

/// Poses from `from` to `to`: positions on the segment, rotations by slerp, `steps + 1` of them.
fn line_poses(from: &Frame, to: &Frame, settings: &CartesianSettings) -> Vec<Frame> {
    let distance = (to.translation - from.translation).norm();
    let (qa, qb) = (from.quaternion(), to.quaternion());
    let angle = qa.angle_to(&qb);
    let steps = ((distance / settings.position_step).ceil().max((angle / settings.rotation_step).ceil()) as usize).max(1);
    (0..=steps)
        .map(|i| {
            let t = i as f64 / steps as f64;
            let rotation: UnitQuaternion<f64> = qa.slerp(&qb, t);
            Frame::new(rotation.to_rotation_matrix().into_inner(), from.translation + (to.translation - from.translation) * t)
        })
        .collect()
}

/// The arm's configurations along the TCP's straight line from its pose at `start` to `to`;
/// the first is `start`. Each is an IK solution within `max_joint_step` of the previous one, and
/// the motion between consecutive ones is valid.
pub fn cartesian_line<V: MotionValidity>(
    solver: &dyn IkSolver,
    validity: &V,
    workspace: &mut V::Workspace,
    start: &[f64],
    to: &Frame,
    settings: &CartesianSettings,
) -> Result<std::result::Result<Vec<Vec<f64>>, CartesianFailure>> {
    settings.validate()?;
    let chain = solver.chain();
    let mut kinematics = crate::kinematics::ChainData::new(chain);
    crate::kinematics::forward_kinematics(chain, &mut kinematics, start);
    let poses = line_poses(&kinematics.tcp, to, settings);
    let mut ik_workspace = IkWorkspace::new(chain);
    let mut path = vec![start.to_vec()];
    let mut q_out = vec![0.0; chain.dof()];
    let count = poses.len() - 1;
    for (i, pose) in poses.iter().enumerate().skip(1) {
        let fraction_permille = (1000 * i / count) as u32;
        let previous = path.last().expect("the path starts with `start`").clone();
        // A redundant arm has a self-motion at each pose: the solver looks along it, nearest the
        // previous configuration first, for one that is near enough and valid.
        let (mut near, mut valid_near) = (false, false);
        let mut accept = |q: &[f64]| {
            if !q.iter().zip(&previous).all(|(a, b)| (a - b).abs() <= settings.max_joint_step) {
                return false;
            }
            near = true;
            let valid = validity.is_valid(workspace, q);
            valid_near |= valid;
            valid
        };
        let solved = solver.solve_into(&mut ik_workspace, pose, &previous, i as u64, &mut accept, &mut q_out).is_ok();
        if !solved {
            return Ok(Err(if near && !valid_near { CartesianFailure::Collision { fraction_permille } } else { CartesianFailure::NoIk { fraction_permille } }));
        }
        if !validity.is_motion_valid(workspace, &previous, &q_out) {
            return Ok(Err(CartesianFailure::Collision { fraction_permille }));
        }
        path.push(q_out.clone());
    }
    Ok(Ok(path))
}
