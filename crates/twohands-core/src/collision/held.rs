//! The layer of held objects over a collision scene: which object each hand holds (none, one, or
//! the same object in both during the exchange), compiled for the kernel. Made in microseconds,
//! so a planner keeps "in the left hand", "in both" and "in the right hand" side by side on one
//! shared scene.

use std::sync::Arc;

use super::bodies::AttachedObject;
use super::lanes::{LaneModel, LaneObjects};
use crate::model::{ArmId, Robot};

#[derive(Clone, Default)]
pub struct HeldObjects {
    objects: [Option<Arc<AttachedObject>>; 2],
    lanes: LaneObjects,
}

impl HeldObjects {
    /// Empty hands.
    pub fn none() -> HeldObjects {
        HeldObjects::default()
    }

    /// The object held by `arm`, if any.
    pub fn object(&self, arm: ArmId) -> Option<&AttachedObject> {
        self.objects[arm.index()].as_deref()
    }

    /// The object held by arm `arm` (0 left, 1 right), for the checks that loop over arms.
    pub(super) fn by_index(&self, arm: usize) -> Option<&AttachedObject> {
        self.objects[arm].as_deref()
    }

    /// Both hands' objects, compiled for `kernel`.
    pub fn lanes(&self) -> &LaneObjects {
        &self.lanes
    }

    /// These objects, with `object` in `arm`'s hand instead of what it held.
    pub fn with(&self, kernel: &LaneModel, robot: &Robot, arm: ArmId, object: Arc<AttachedObject>) -> HeldObjects {
        let mut held = self.clone();
        held.lanes[arm.index()] = Some(kernel.compile_object(robot, arm, &object));
        held.objects[arm.index()] = Some(object);
        held
    }

    /// These objects, with `arm`'s hand empty.
    pub fn without(&self, arm: ArmId) -> HeldObjects {
        let mut held = self.clone();
        held.objects[arm.index()] = None;
        held.lanes[arm.index()] = None;
        held
    }

    /// The same objects compiled for another kernel (of a scene whose world changed).
    pub(super) fn recompiled(&self, kernel: &LaneModel, robot: &Robot) -> HeldObjects {
        ArmId::BOTH.into_iter().fold(HeldObjects::none(), |held, arm| match &self.objects[arm.index()] {
            Some(object) => held.with(kernel, robot, arm, object.clone()),
            None => held,
        })
    }
}
