//! What the pipeline asks of the world, in the states a plan passes through: one arm moves, the
//! other stands still, and the object rests somewhere or is held.

use crate::grasp::Grasp;
use crate::math::Frame;
use crate::model::ArmId;
use crate::planning::MotionValidity;
use crate::Result;

/// Where the object is while one arm moves.
#[derive(Clone, Debug, PartialEq)]
pub enum ObjectState {
    /// Resting at `pose`; the gripper of `touchable_by`, if any, may touch it (it is grasping it
    /// or letting it go: the jaws are around it). The robot keeps `clearance` [m] from it (a
    /// mesh object: none).
    Resting { pose: Frame, touchable_by: Option<ArmId>, clearance: f64 },
    /// Held rigidly by `by` at `object_in_tcp`, its jaws closed to `width` [m]; during the
    /// exchange the other gripper, `also_by`, may touch it too. The other arm keeps `clearance`
    /// [m] from the object and the holding fingers.
    Held { by: ArmId, object_in_tcp: Frame, width: f64, also_by: Option<ArmId>, clearance: f64 },
}

impl ObjectState {
    /// Resting at `pose`, touchable by the gripper of `touchable_by`.
    pub fn resting(pose: Frame, touchable_by: Option<ArmId>) -> ObjectState {
        ObjectState::Resting { pose, touchable_by, clearance: 0.0 }
    }

    /// Held by `by` with `grasp`.
    pub fn held(by: ArmId, grasp: &Grasp, also_by: Option<ArmId>) -> ObjectState {
        ObjectState::Held { by, object_in_tcp: grasp.object_in_tcp(), width: grasp.width, also_by, clearance: 0.0 }
    }

    /// This state, the object (and the fingers holding it) kept `clearance` [m] clear of.
    pub fn kept_clear_by(self, clearance: f64) -> ObjectState {
        match self {
            ObjectState::Resting { pose, touchable_by, .. } => ObjectState::Resting { pose, touchable_by, clearance },
            ObjectState::Held { by, object_in_tcp, width, also_by, .. } => ObjectState::Held { by, object_in_tcp, width, also_by, clearance },
        }
    }
}

/// The world of a plan: the robot, the obstacles and the object.
pub trait PlanningWorld {
    type Validity: MotionValidity;

    /// Validity of configurations of arm `moving` (its own joints only) with the other arm at
    /// `other_q` and the object as `object`. Its motion checks leave nothing unchecked between
    /// states (continuous mode), so every path built from it is collision-free throughout.
    fn validity(&self, moving: ArmId, other_q: &[f64], object: &ObjectState) -> Result<Self::Validity>;

    /// As [`PlanningWorld::validity`], for single configurations only (grasp sampling): it may be
    /// conservative (refuse a configuration that is just clear), never lenient.
    fn configuration_validity(&self, moving: ArmId, other_q: &[f64], object: &ObjectState) -> Result<Self::Validity> {
        self.validity(moving, other_q, object)
    }

    /// The obstacle that the object at `pose` sinks into, if any (contact with a support it
    /// rests on is not sinking: the object is lifted by a small tolerance first).
    fn object_inside_obstacle(&self, pose: &Frame) -> Option<String>;
}
