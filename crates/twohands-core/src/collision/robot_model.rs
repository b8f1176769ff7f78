//! The robot's collision bodies: one per link with collision geometry, with its sphere model.
//!
//! Links that no arm joint moves (torso, pedestal, head held still) are *static*: they are
//! checked as exact primitives, like obstacles. Links an arm moves carry spheres, stored in the
//! frame of the chain joint that moves them, so one transform per sphere places them.

use nalgebra::Vector3;

use super::shapes::{Primitive, TriangleMesh};
use super::spheres::{fit_spheres, Sphere, SphereFitSettings};
use crate::math::Frame;
use crate::model::{ArmId, Robot, Shape};
use crate::{Error, Result};

#[derive(Clone, Copy, Debug)]
pub struct SphereModelSettings {
    /// Over-approximation budget for arm links, in metres.
    pub max_error: f64,
    /// Tighter budget for the gripper's links.
    pub gripper_max_error: f64,
}

impl Default for SphereModelSettings {
    fn default() -> Self {
        Self { max_error: 0.006, gripper_max_error: 0.005 }
    }
}

/// Where a body sits: fixed in the world, or carried by joint `joint` of arm `arm`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Anchor {
    Static,
    Arm { arm: ArmId, joint: usize },
}

#[derive(Clone, Debug)]
pub struct CollisionBody {
    pub name: String,
    pub link: usize,
    pub anchor: Anchor,
    /// From the anchor frame (the world, or the moved joint frame) to the link frame.
    pub offset: Frame,
    /// True geometry in the link frame.
    pub parts: Vec<(Frame, Primitive)>,
    /// Spheres in the anchor frame (empty for static bodies).
    pub spheres: Vec<Sphere>,
    /// A sphere holding all of `spheres`, in the anchor frame.
    pub bound: Sphere,
    pub sphere_error: f64,
    pub is_gripper: bool,
}

/// Meshes are handed in already loaded (the core reads no mesh files), keyed by path.
pub type MeshLoader<'a> = &'a dyn Fn(&std::path::Path, [f64; 3]) -> Result<TriangleMesh>;

pub(crate) fn link_parts(robot: &Robot, link: usize, load_mesh: MeshLoader) -> Result<Vec<(Frame, Primitive)>> {
    let mut parts = Vec::new();
    for g in &robot.model.links[link].collision {
        let primitive = match &g.shape {
            Shape::Box { size } => Primitive::Box { half: [size[0] / 2.0, size[1] / 2.0, size[2] / 2.0] },
            Shape::Cylinder { radius, length } => Primitive::Cylinder { radius: *radius, half_length: length / 2.0 },
            Shape::Capsule { radius, length } => Primitive::Capsule { radius: *radius, half_length: length / 2.0 },
            Shape::Sphere { radius } => Primitive::Sphere { radius: *radius },
            Shape::Mesh { path, scale } => Primitive::Mesh(std::sync::Arc::new(load_mesh(path, *scale)?)),
        };
        parts.push((g.origin, primitive));
    }
    Ok(parts)
}

fn bounding_sphere(spheres: &[Sphere]) -> Sphere {
    if spheres.is_empty() {
        return Sphere { centre: Vector3::zeros(), radius: 0.0 };
    }
    let centre = spheres.iter().map(|s| s.centre).sum::<Vector3<f64>>() / spheres.len() as f64;
    let radius = spheres.iter().map(|s| (s.centre - centre).norm() + s.radius).fold(0.0, f64::max);
    Sphere { centre, radius }
}

/// The collision bodies of a robot, with sphere models for the moving ones.
pub fn collision_bodies(robot: &Robot, settings: &SphereModelSettings, load_mesh: MeshLoader) -> Result<Vec<CollisionBody>> {
    if !(settings.max_error > 0.0 && settings.gripper_max_error > 0.0) {
        return Err(Error::invalid("sphere max_error", "must be positive"));
    }
    let model = &robot.model;
    let mut reference = Vec::new();
    let q_reference = robot.full_configuration(None, None)?;
    model.link_poses(&q_reference, &mut reference)?;
    let mut bodies = Vec::new();
    for (link_id, link) in model.links.iter().enumerate() {
        if link.collision.is_empty() {
            continue;
        }
        let parts = link_parts(robot, link_id, load_mesh)?;
        // The deepest chain link above this link decides what moves it.
        let mut anchor = Anchor::Static;
        let mut anchor_pose = Frame::IDENTITY;
        'search: for arm_id in ArmId::BOTH {
            let arm = robot.arm_by_id(arm_id);
            let mut current = link_id;
            loop {
                if let Some(chain_link) = arm.chain.links.iter().find(|l| l.link == current) {
                    if let Some(joint) = chain_link.joint {
                        anchor = Anchor::Arm { arm: arm_id, joint };
                        // Pose of the moved joint frame at the reference configuration.
                        let link_pose = reference[current];
                        anchor_pose = link_pose.compose(&chain_link.offset.inverse());
                        break 'search;
                    }
                    break;
                }
                match model.links[current].parent_joint {
                    Some(j) => current = model.joints[j].parent_link,
                    None => break,
                }
            }
        }
        let offset = match anchor {
            Anchor::Static => reference[link_id],
            Anchor::Arm { .. } => anchor_pose.inverse().compose(&reference[link_id]),
        };
        let is_gripper = robot.arms.iter().any(|a| a.gripper_links.contains(&link_id));
        let (spheres, sphere_error) = match anchor {
            Anchor::Static => (Vec::new(), 0.0),
            Anchor::Arm { .. } => {
                let budget = if is_gripper { settings.gripper_max_error } else { settings.max_error };
                let fit = fit_spheres(&parts, &SphereFitSettings { max_error: budget });
                let placed = fit.spheres.iter().map(|s| Sphere { centre: offset.transform_point(&s.centre), radius: s.radius }).collect();
                (placed, fit.max_error)
            }
        };
        bodies.push(CollisionBody {
            name: link.name.clone(),
            link: link_id,
            anchor,
            offset,
            bound: bounding_sphere(&spheres),
            parts,
            spheres,
            sphere_error,
            is_gripper,
        });
    }
    Ok(bodies)
}

/// Spheres for an object held in a gripper, in the TCP frame.
pub fn object_spheres(shape: &Primitive, object_in_tcp: &Frame, max_error: f64) -> (Vec<Sphere>, f64) {
    let fit = fit_spheres(&[(*object_in_tcp, shape.clone())], &SphereFitSettings { max_error });
    (fit.spheres, fit.max_error)
}

pub(crate) fn bound_of(spheres: &[Sphere]) -> Sphere {
    bounding_sphere(spheres)
}
