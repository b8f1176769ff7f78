//! A parallel-jaw gripper as the grasp planner sees it: how wide it opens, how deep an object may
//! sit between its fingers, and the finger joint values for a given opening.

use super::config::GripperConfig;
use super::geometry::Shape;
use super::tree::{JointKind, Model};
use crate::math::Frame;
use crate::{Error, Result};
use nalgebra::Vector3;

#[derive(Clone, Debug, PartialEq)]
pub struct Gripper {
    /// Model joint indices of the finger joints (as in `Arm::finger_joints`).
    pub finger_joints: Vec<usize>,
    /// Finger joint values with the jaws closed and fully open.
    pub closed: Vec<f64>,
    pub open: Vec<f64>,
    /// The widest object the jaws take [m] (clearance is the grasp planner's setting): the gap
    /// between the finger pads at the `open` values. `None` for revolute fingers the config
    /// gives no value for; grasp planning then asks for it.
    pub max_opening: Option<f64>,
    /// The gap between the finger pads at the `closed` values [m]: Baxter's jaws stop 16 mm
    /// apart. An object must be wider to be squeezed.
    pub closed_width: f64,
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

    /// Finger joint values that put the pads `width` apart (clamped to the stroke), by linear
    /// interpolation between `closed` (`closed_width` apart) and `open` (`max_opening` apart).
    pub fn finger_values(&self, width: f64) -> Vec<f64> {
        let t = match self.max_opening {
            Some(max) if max > self.closed_width => ((width - self.closed_width) / (max - self.closed_width)).clamp(0.0, 1.0),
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

/// A primitive collision geometry of a gripper link, placed in the TCP frame.
struct PlacedPrimitive {
    centre: Vector3<f64>,
    /// Half its extent along each TCP axis.
    reach: Vector3<f64>,
}

/// The primitive collision geometry of `links` with the model at `q`, in the TCP frame. Meshes
/// are skipped (their vertices are not loaded here).
fn primitives_in_tcp(model: &Model, arm: &GripperOfArm, links: &[usize], q: &[f64]) -> Option<Vec<PlacedPrimitive>> {
    let mut poses = Vec::new();
    model.link_poses(q, &mut poses).ok()?;
    let tcp_inverse = poses[arm.tip_link].compose(&arm.tcp_offset).inverse();
    let mut placed = Vec::new();
    for &link in links {
        for geometry in &model.links[link].collision {
            let half = match geometry.shape {
                Shape::Box { size } => [size[0] / 2.0, size[1] / 2.0, size[2] / 2.0],
                Shape::Cylinder { radius, length } => [radius, radius, length / 2.0],
                Shape::Capsule { radius, length } => [radius, radius, length / 2.0 + radius],
                Shape::Sphere { radius } => [radius; 3],
                Shape::Mesh { .. } => continue,
            };
            let in_tcp: Frame = tcp_inverse.compose(&poses[link]).compose(&geometry.origin);
            let reach = Vector3::from_fn(|axis, _| (0..3).map(|k| in_tcp.rotation[(axis, k)].abs() * half[k]).sum());
            placed.push(PlacedPrimitive { centre: in_tcp.translation, reach });
        }
    }
    Some(placed)
}

/// Whether a finger joint (or a joint that mimics one) moves `link`.
fn moved_by_finger(model: &Model, finger_joints: &[usize], link: usize) -> bool {
    let mut current = link;
    while let Some(joint) = model.links[current].parent_joint {
        if finger_joints.contains(&joint) || model.joints[joint].mimic.is_some_and(|m| finger_joints.contains(&m.joint)) {
            return true;
        }
        current = model.joints[joint].parent_link;
    }
    false
}

/// The palm's face behind the TCP: over the gripper links that no finger joint moves, the nearest
/// primitive whose bounds lie wholly behind the TCP.
fn palm_depth_from_geometry(model: &Model, arm: &GripperOfArm) -> Option<f64> {
    let fixed: Vec<usize> = arm.links.iter().copied().filter(|&l| !moved_by_finger(model, arm.finger_joints, l)).collect();
    let fronts = primitives_in_tcp(model, arm, &fixed, arm.reference)?.into_iter().map(|p| p.centre.z + p.reach.z);
    fronts.filter(|&front| front < 0.0).map(|front| -front).reduce(f64::min)
}

/// The gap between the finger pads along the closing axis (y of the TCP) with the finger joints at
/// `closed`, over the primitives of the finger links in front of the palm: each primitive belongs
/// to the jaw it moves with on opening (to `open`), and the gap is from the +y jaw's innermost face
/// to the −y jaw's. A primitive that still spans the middle with the jaws open is no pad (Baxter's
/// finger bases cross under each other). `None` when a jaw has no pad primitive (mesh fingers).
fn closed_width_from_geometry(model: &Model, arm: &GripperOfArm, closed: &[f64], open: &[f64], palm_depth: Option<f64>) -> Option<f64> {
    let fingers: Vec<usize> = arm.links.iter().copied().filter(|&l| moved_by_finger(model, arm.finger_joints, l)).collect();
    let with_fingers = |values: &[f64]| {
        let mut q = arm.reference.to_vec();
        for (&joint, &value) in arm.finger_joints.iter().zip(values) {
            q[model.joints[joint].q_index?] = value;
        }
        primitives_in_tcp(model, arm, &fingers, &q)
    };
    let (at_closed, at_open) = (with_fingers(closed)?, with_fingers(open)?);
    let behind_palm = palm_depth.map_or(f64::NEG_INFINITY, |depth| -depth);
    let (mut plus_inner, mut minus_inner) = (None::<f64>, None::<f64>);
    for (shut, opened) in at_closed.iter().zip(&at_open) {
        let opens_by = opened.centre.y - shut.centre.y;
        let spans_the_middle = opened.centre.y.abs() < opened.reach.y;
        if shut.centre.z + shut.reach.z <= behind_palm || opens_by.abs() < 1e-6 || spans_the_middle {
            continue;
        }
        if opens_by > 0.0 {
            let face = shut.centre.y - shut.reach.y;
            plus_inner = Some(plus_inner.map_or(face, |f| f.min(face)));
        } else {
            let face = shut.centre.y + shut.reach.y;
            minus_inner = Some(minus_inner.map_or(face, |f| f.max(face)));
        }
    }
    Some((plus_inner? - minus_inner?).max(0.0))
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
    let palm_depth = match config.palm_depth {
        Some(depth) if !(depth.is_finite() && depth >= 0.0) => {
            return Err(config_error(format!("{field}.palm_depth"), format!("must be non-negative and finite, got {depth}")))
        }
        Some(depth) => Some(depth),
        None => palm_depth_from_geometry(model, arm),
    };
    let closed_width = match config.closed_width {
        Some(width) if !(width.is_finite() && width >= 0.0) => {
            return Err(config_error(format!("{field}.closed_width"), format!("must be non-negative and finite, got {width}")))
        }
        Some(width) => width,
        None => closed_width_from_geometry(model, arm, &closed, &open, palm_depth).unwrap_or(0.0),
    };
    let max_opening = match config.max_opening {
        Some(width) if !(width.is_finite() && width > 0.0) => {
            return Err(config_error(format!("{field}.max_opening"), format!("must be positive and finite, got {width}")))
        }
        Some(width) => Some(width),
        // Prismatic fingers open by their strokes (a prismatic joint that mimics one adds its
        // stroke times its multiplier) from the closed gap; revolute ones need the config's value.
        None if finger_joints.iter().all(|&j| model.joints[j].kind == JointKind::Prismatic) => {
            let followers = |leader: usize| -> f64 {
                let mimics = model.joints.iter().filter_map(|j| j.mimic.filter(|m| m.joint == leader && j.kind == JointKind::Prismatic));
                mimics.map(|m| m.multiplier.abs()).sum()
            };
            let strokes: f64 = closed.iter().zip(&open).zip(finger_joints).map(|((c, o), &j)| (o - c).abs() * (1.0 + followers(j))).sum();
            Some(closed_width + strokes)
        }
        None => None,
    };
    if let Some(max) = max_opening.filter(|&max| max <= closed_width) {
        return Err(config_error(
            format!("{field}.closed_width"),
            format!("the jaws' gap when closed ({closed_width} m) must be less than max_opening ({max} m)"),
        ));
    }
    Ok(Some(Gripper { finger_joints: finger_joints.to_vec(), closed, open, max_opening, closed_width, palm_depth }))
}
