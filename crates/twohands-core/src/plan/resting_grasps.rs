//! SampleGrasps(A, T) on its own, for an object resting in a collision scene: what a viewer shows
//! as each arm's sampled and accepted grasps, and what a user asks when a pick fails.

use super::scene_world::SceneWorld;
use super::world::{ObjectState, PlanningWorld};
use super::PlannerSettings;
use crate::collision::{CollisionChecker, Primitive};
use crate::grasp::{grasp_set, sample_grasps, Grasp, GraspRejections, GraspSolution};
use crate::ik::IkSolver;
use crate::math::Frame;
use crate::model::ArmId;
use crate::planning::MotionValidity;
use crate::{Error, Result};

/// An arm's grasp set at a resting pose of the object, and which of its grasps have a
/// collision-free IK there (the other arm at home), best manipulability first.
#[derive(Clone, Debug)]
pub struct RestingGrasps {
    pub grasps: Vec<Grasp>,
    pub accepted: Vec<GraspSolution>,
    pub rejections: GraspRejections,
}

/// SampleGrasps(`arm`, `pose`) with `object` resting at `pose` among `checker`'s obstacles,
/// checked as the planner checks grasps (`settings.world.grasp_check`, the gripper may touch the
/// object), with the planner's grasp set and sampling settings.
pub fn resting_grasps(
    checker: &CollisionChecker,
    solver: &dyn IkSolver,
    arm: ArmId,
    object: (&str, &Primitive),
    pose: &Frame,
    settings: &PlannerSettings,
) -> Result<RestingGrasps> {
    let robot = checker.robot();
    let gripper =
        robot.arm_by_id(arm).gripper.as_ref().ok_or_else(|| {
            Error::invalid(format!("arms.{arm}.gripper"), "grasp planning needs the arm's gripper (links and finger_joints) in the robot config")
        })?;
    let grasps = grasp_set(object.1, gripper, &settings.pipeline.grasps)?;
    let world = SceneWorld::new(checker, object.0, object.1.clone(), settings.world.clone())?;
    let other_home = robot.arm_by_id(arm.other()).home.clone();
    let validity = world.configuration_validity(arm, &other_home, &ObjectState::resting(*pose, Some(arm)))?;
    let mut workspace = validity.workspace();
    let mut is_free = |_: &Grasp, q: &[f64]| validity.is_valid(&mut workspace, q);
    let mut rejections = GraspRejections::default();
    let home = robot.arm_by_id(arm).home.clone();
    let mut accepted = sample_grasps(solver, &grasps, pose, &home, &settings.pipeline.sampling, &mut is_free, &mut rejections);
    accepted.sort_by(|a, b| b.manipulability.total_cmp(&a.manipulability).then(a.grasp.cmp(&b.grasp)));
    Ok(RestingGrasps { grasps, accepted, rejections })
}
