//! A parallel-jaw gripper as the grasp planner sees it: how wide it opens, how deep an object may
//! sit between its fingers, and the finger joint values for a given opening.

use super::config::GripperConfig;
use super::geometry::Shape;
use super::tree::{JointKind, Model};
use crate::math::Frame;
use crate::{Error, Result};

#[derive(Clone, Debug, PartialEq)]
pub struct Gripper {
    /// Model joint indices of the finger joints (as in `Arm::finger_joints`).
    pub finger_joints: Vec<usize>,
    /// Finger joint values with the jaws closed and fully open.
    pub closed: Vec<f64>,
    pub open: Vec<f64>,
    /// The widest object the jaws take [m] (clearance is the grasp planner's setting). `None`
    /// for revolute fingers the config gives no value for; grasp planning then asks for it.
    pub max_opening: Option<f64>,
    /// Distance from the TCP back to the palm along the approach axis (−z of the TCP) [m]:
    /// an object may fill the jaws this deep behind the TCP. `None` when the palm is a mesh and
    /// the config gives no value; grasp planning then asks for it.
    pub palm_depth: Option<f64>,
}

impl Gripper {
    /// The widest opening, or an error saying where to give it.
    pub fn opening(&self) -> Result<f64> {
        self.max_opening.ok_or_else(|| {
            Error::invalid(
                "gripper.max_opening",
                "unknown: the finger joints are not prismatic, so give max_opening (metres) in the robot config's gripper section",
            )
        })
    }

    /// Finger joint values that open the jaws to `width` (clamped to the stroke), by linear
    /// interpolation between `closed` and `open`.
    pub fn finger_values(&self, width: f64) -> Vec<f64> {
        let t = match self.max_opening {
            Some(max) if max > 0.0 => (width / max).clamp(0.0, 1.0),
            _ => 0.0,
        };
        self.closed.iter().zip(&self.open).map(|(c, o)| c + t * (o - c)).collect()
    }
}

/// The limit of a finger joint nearest zero is taken as closed, the other as open.
fn default_closed_open(model: &Model, joint: usize) -> (f64, f64) {
    let limits = model.joints[joint].limits;
    if limits.lower.abs() <= limits.upper.abs() {
        (limits.lower.max(0.0).min(limits.upper), limits.upper)
    } else {
        (limits.upper.min(0.0).max(limits.lower), limits.lower)
    }
}

/// The palm's face behind the TCP: over the gripper links that no finger joint moves, the nearest
/// primitive whose bounds lie wholly behind the TCP. Meshes are skipped (their vertices are not
/// loaded here).
fn palm_depth_from_geometry(model: &Model, arm: &GripperOfArm) -> Option<f64> {
    let (gripper_links, finger_joints) = (arm.links, arm.finger_joints);
    let mut poses = Vec::new();
    model.link_poses(arm.reference, &mut poses).ok()?;
    let tcp_inverse = poses[arm.tip_link].compose(&arm.tcp_offset).inverse();
    let moved_by_finger = |link: usize| {
        let mut current = link;
        while let Some(joint) = model.links[current].parent_joint {
            if finger_joints.contains(&joint) || model.joints[joint].mimic.is_some_and(|m| finger_joints.contains(&m.joint)) {
                return true;
            }
            current = model.joints[joint].parent_link;
        }
        false
    };
    let mut depth: Option<f64> = None;
    for &link in gripper_links.iter().filter(|&&l| !moved_by_finger(l)) {
        for geometry in &model.links[link].collision {
            let half = match geometry.shape {
                Shape::Box { size } => [size[0] / 2.0, size[1] / 2.0, size[2] / 2.0],
                Shape::Cylinder { radius, length } => [radius, radius, length / 2.0],
                Shape::Capsule { radius, length } => [radius, radius, length / 2.0 + radius],
                Shape::Sphere { radius } => [radius; 3],
                Shape::Mesh { .. } => continue,
            };
            let in_tcp: Frame = tcp_inverse.compose(&poses[link]).compose(&geometry.origin);
            let reach_z: f64 = (0..3).map(|k| in_tcp.rotation[(2, k)].abs() * half[k]).sum();
            let front = in_tcp.translation.z + reach_z;
            if front < 0.0 {
                depth = Some(depth.map_or(-front, |d: f64| d.min(-front)));
            }
        }
    }
    depth
}

/// What of an arm its gripper is built from.
pub(super) struct GripperOfArm<'a> {
    pub links: &'a [usize],
    pub finger_joints: &'a [usize],
    /// The TCP is `tcp_offset` from link `tip_link`.
    pub tip_link: usize,
    pub tcp_offset: Frame,
    /// A full model configuration to place the gripper's links at.
    pub reference: &'a [f64],
}

/// The gripper of one arm from its config; `field` prefixes errors ("arms.left.gripper").
pub(super) fn build_gripper(
    model: &Model,
    config: Option<&GripperConfig>,
    arm: &GripperOfArm,
    field: &str,
    config_error: &dyn Fn(String, String) -> Error,
) -> Result<Option<Gripper>> {
    let Some(config) = config else { return Ok(None) };
    let finger_joints = arm.finger_joints;
    if finger_joints.is_empty() {
        return Ok(None);
    }
    let values = |name: &str, given: &Option<Vec<f64>>, default: &dyn Fn(usize) -> f64| -> Result<Vec<f64>> {
        match given {
            None => Ok((0..finger_joints.len()).map(default).collect()),
            Some(v) if v.len() != finger_joints.len() => {
                Err(config_error(format!("{field}.{name}"), format!("has {} values, but the gripper has {} finger joints", v.len(), finger_joints.len())))
            }
            Some(v) => {
                for (i, (&value, &joint)) in v.iter().zip(finger_joints).enumerate() {
                    let limits = model.joints[joint].limits;
                    if !value.is_finite() || value < limits.lower - 1e-12 || value > limits.upper + 1e-12 {
                        return Err(config_error(
                            format!("{field}.{name}[{i}]"),
                            format!("{value} is outside the limits [{}, {}] of joint '{}'", limits.lower, limits.upper, model.joints[joint].name),
                        ));
                    }
                }
                Ok(v.clone())
            }
        }
    };
    let closed = values("closed", &config.closed, &|i| default_closed_open(model, finger_joints[i]).0)?;
    let open = values("open", &config.open, &|i| default_closed_open(model, finger_joints[i]).1)?;
    let max_opening = match config.max_opening {
        Some(width) if !(width.is_finite() && width > 0.0) => {
            return Err(config_error(format!("{field}.max_opening"), format!("must be positive and finite, got {width}")))
        }
        Some(width) => Some(width),
        // Prismatic fingers open by their strokes (a prismatic joint that mimics one adds its
        // stroke times its multiplier); revolute ones need the config's value.
        None if finger_joints.iter().all(|&j| model.joints[j].kind == JointKind::Prismatic) => {
            let followers = |leader: usize| -> f64 {
                let mimics = model.joints.iter().filter_map(|j| j.mimic.filter(|m| m.joint == leader && j.kind == JointKind::Prismatic));
                mimics.map(|m| m.multiplier.abs()).sum()
            };
            Some(closed.iter().zip(&open).zip(finger_joints).map(|((c, o), &j)| (o - c).abs() * (1.0 + followers(j))).sum())
        }
        None => None,
    };
    let palm_depth = match config.palm_depth {
        Some(depth) if !(depth.is_finite() && depth >= 0.0) => {
            return Err(config_error(format!("{field}.palm_depth"), format!("must be non-negative and finite, got {depth}")))
        }
        Some(depth) => Some(depth),
        None => palm_depth_from_geometry(model, arm),
    };
    Ok(Some(Gripper { finger_joints: finger_joints.to_vec(), closed, open, max_opening, palm_depth }))
}
