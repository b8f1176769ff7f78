//! The planning world of a collision scene: the scene's obstacles, and the object either resting
//! (one more obstacle, that the gripper closing on it or letting it go may touch) or held (a
//! layer over the scene, touchable by both grippers during the exchange).

use std::sync::{Arc, Mutex};

use super::world::{ObjectState, PlanningWorld};
use crate::collision::{AttachedObject, CheckMode, CollisionChecker, MotionCheck, Obstacle, Primitive};
use crate::math::Frame;
use crate::model::ArmId;
use crate::planning::{ArmValidity, CollisionValidity};
use crate::{Error, Result};

#[derive(Clone, Debug, PartialEq)]
pub struct SceneWorldSettings {
    /// How every configuration and motion of a plan is checked: continuous and exact by default,
    /// so that nothing between a path's states goes unchecked.
    pub motion: MotionCheck,
    /// How grasp sampling checks single configurations: `Fast` (the sphere models alone) refuses
    /// only what lies within the models' error of a collision, and costs no exact settle.
    pub grasp_check: CheckMode,
    /// Largest error of the held object's sphere cover [m].
    pub object_max_error: f64,
    /// How far the object is lifted before asking whether it sinks into an obstacle: contact
    /// with the support it stands on is not sinking [m].
    pub support_tolerance: f64,
}

impl Default for SceneWorldSettings {
    fn default() -> Self {
        Self {
            motion: MotionCheck::continuous(0.05, CheckMode::Exact, MotionCheck::DEPTH_TOLERANCE),
            grasp_check: CheckMode::Fast,
            object_max_error: 0.005,
            support_tolerance: 0.002,
        }
    }
}

impl SceneWorldSettings {
    pub fn validate(&self) -> Result<()> {
        self.motion.validate()?;
        if !(self.object_max_error.is_finite() && self.object_max_error > 0.0) {
            return Err(Error::invalid("planner.object_max_error", format!("must be positive and finite [m], got {}", self.object_max_error)));
        }
        if !(self.support_tolerance.is_finite() && self.support_tolerance >= 0.0) {
            return Err(Error::invalid("planner.support_tolerance", format!("must be non-negative and finite [m], got {}", self.support_tolerance)));
        }
        Ok(())
    }
}

/// Checkers of the scene with the object resting at a pose, touchable or not by a gripper: a
/// plan rests the object at two poses (and at the handover, never), each checked many times.
type RestingCheckersCache = Mutex<Vec<((Frame, Option<ArmId>, f64), CollisionChecker)>>;

/// Resting poses kept: a plan uses six (start and goal; touchable, not, and kept clear).
const RESTING_CACHE_SIZE: usize = 16;

pub struct SceneWorld {
    /// The scene with its obstacles, hands empty.
    checker: CollisionChecker,
    object_name: String,
    object: Primitive,
    settings: SceneWorldSettings,
    /// The object held at the TCP's origin, its sphere cover fitted once.
    held_object: AttachedObject,
    resting_checkers_cache: RestingCheckersCache,
}

impl SceneWorld {
    /// The world of `checker`'s scene (its obstacles; what it holds is ignored) with `object`.
    pub fn new(checker: &CollisionChecker, object_name: &str, object: Primitive, settings: SceneWorldSettings) -> Result<SceneWorld> {
        settings.validate()?;
        object.validate("object.shape")?;
        let checker = ArmId::BOTH.into_iter().fold(checker.clone(), |c, arm| c.without(arm));
        let held_object = AttachedObject::new(object_name, object.clone(), Frame::IDENTITY, settings.object_max_error)?;
        Ok(SceneWorld { checker, object_name: object_name.to_string(), object, settings, held_object, resting_checkers_cache: Mutex::new(Vec::new()) })
    }

    pub fn checker(&self) -> &CollisionChecker {
        &self.checker
    }

    pub fn object(&self) -> &Primitive {
        &self.object
    }

    /// The object as an obstacle at `pose`.
    pub fn object_obstacle(&self, pose: &Frame) -> Result<Obstacle> {
        Obstacle::new(&self.object_name, self.object.clone(), *pose)
    }

    /// The object held at `object_in_tcp` (its sphere cover fitted once, then moved).
    pub fn held_object(&self, object_in_tcp: &Frame) -> Result<AttachedObject> {
        Ok(self.held_object.held_at(*object_in_tcp))
    }

    fn resting_checker(&self, pose: &Frame, touchable_by: Option<ArmId>, clearance: f64) -> Result<CollisionChecker> {
        let key = (*pose, touchable_by, clearance);
        if let Some((_, checker)) = self.resting_checkers_cache.lock().expect("not poisoned").iter().find(|(k, _)| *k == key) {
            return Ok(checker.clone());
        }
        let shape = self.object.grown_by(clearance).unwrap_or_else(|| self.object.clone());
        let mut object = Obstacle::new(&self.object_name, shape, *pose)?;
        if let Some(arm) = touchable_by {
            object = object.touchable_by_gripper(arm);
        }
        let mut obstacles = self.checker.scene().obstacles().to_vec();
        obstacles.push(object);
        let checker = CollisionChecker::new(Arc::new(self.checker.scene().with_obstacles(obstacles)));
        let mut cache = self.resting_checkers_cache.lock().expect("not poisoned");
        if cache.len() >= RESTING_CACHE_SIZE {
            cache.remove(0);
        }
        cache.push((key, checker.clone()));
        Ok(checker)
    }

    /// The checker of both arms with the object in `state`.
    pub fn checker_for(&self, state: &ObjectState) -> Result<CollisionChecker> {
        match state {
            ObjectState::Resting { pose, touchable_by, clearance } => self.resting_checker(pose, *touchable_by, *clearance),
            ObjectState::Held { by, object_in_tcp, width, also_by, clearance } => {
                let fingers = self.checker.scene().closed_fingers(*by, *width)?;
                let mut object = self.held_object(object_in_tcp)?.gripped_by(Arc::new(fingers));
                if also_by.is_some() {
                    object = object.shared_by_both_grippers();
                }
                if *clearance > 0.0 {
                    object = object.kept_clear_by(*clearance);
                }
                Ok(self.checker.holding(*by, Arc::new(object)))
            }
        }
    }
}

impl PlanningWorld for SceneWorld {
    type Validity = ArmValidity<CollisionValidity>;

    fn validity(&self, moving: ArmId, other_q: &[f64], object: &ObjectState) -> Result<Self::Validity> {
        let layout = self.checker.scene().layout();
        let other = moving.other();
        if other_q.len() != layout.arm_dof(other) {
            return Err(Error::invalid(
                format!("{other} arm configuration"),
                format!("expected {} joint values, got {}", layout.arm_dof(other), other_q.len()),
            ));
        }
        let checker = self.checker_for(object)?;
        Ok(ArmValidity::new(CollisionValidity::new(checker, self.settings.motion)?, layout, moving, other_q))
    }

    fn configuration_validity(&self, moving: ArmId, other_q: &[f64], object: &ObjectState) -> Result<Self::Validity> {
        let motion = MotionCheck { mode: self.settings.grasp_check, ..self.settings.motion };
        let checker = self.checker_for(object)?;
        Ok(ArmValidity::new(CollisionValidity::new(checker, motion)?, self.checker.scene().layout(), moving, other_q))
    }

    fn object_inside_obstacle(&self, pose: &Frame) -> Option<String> {
        let raised = Frame::new(pose.rotation, pose.translation + nalgebra::Vector3::z() * self.settings.support_tolerance);
        let object = self.object_obstacle(&raised).ok()?;
        let scene = self.checker.scene();
        let obstacles = scene.obstacles().iter().map(|o| (o.name.clone(), o));
        let torso = scene.static_parts().iter().map(|(body, part)| (scene.bodies()[*body].name.clone(), part));
        obstacles.chain(torso).find(|(_, obstacle)| obstacle.touches(&object)).map(|(name, _)| name)
    }
}
