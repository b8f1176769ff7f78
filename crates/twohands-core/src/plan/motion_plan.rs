//! A plan before timing: the motions of each arm and finger in order, and who holds the object.

use super::world::ObjectState;
use crate::grasp::Grasp;
use crate::math::Frame;
use crate::model::ArmId;

/// One motion of the plan: one arm's joints along a path, or one gripper's jaws.
#[derive(Clone, Debug, PartialEq)]
pub enum Motion {
    /// The arm's joint values, waypoint by waypoint (straight in joint space between them).
    Arm { arm: ArmId, path: Vec<Vec<f64>> },
    /// The jaws of `arm` from one opening to another [m].
    Fingers { arm: ArmId, from: f64, to: f64 },
}

/// What an arm motion was planned against: the other arm's configuration and the object's
/// state. Timing rounds the path's corners, and checks the timed motion against the same.
#[derive(Clone, Debug, PartialEq)]
pub struct Surroundings {
    pub other_q: Vec<f64>,
    pub object: ObjectState,
    /// Lifts start with the object on its support, and places end there: that one step is
    /// checked with the object resting (at this pose), the others with it held.
    pub support: Option<Support>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Support {
    /// The motion's first step leaves the support the object rested on at this pose.
    Leaving(Frame),
    /// Its last step puts the object down at this pose.
    Reaching(Frame),
}

#[derive(Clone, Debug, PartialEq)]
pub struct Segment {
    /// What the motion does, e.g. "left: approach".
    pub name: String,
    pub motion: Motion,
    /// For arm motions: what the motion must clear.
    pub surroundings: Option<Surroundings>,
}

/// A hand holds the object from segment `from_segment` (its jaws closing) through segment
/// `until_segment` (they open); the arm is still during both.
#[derive(Clone, Debug, PartialEq)]
pub struct HoldSpan {
    pub arm: ArmId,
    pub from_segment: usize,
    pub until_segment: usize,
    pub object_in_tcp: Frame,
}

/// A grasp the plan uses, and where.
#[derive(Clone, Debug, PartialEq)]
pub struct UsedGrasp {
    pub arm: ArmId,
    /// "start" (picked up there) or "handover" (taken over there).
    pub at: &'static str,
    pub grasp: Grasp,
    /// The arm's manipulability with this grasp where it takes the object and where it leaves it.
    pub manipulability: [f64; 2],
}

#[derive(Clone, Debug, Default, PartialEq)]
pub struct MotionPlan {
    pub segments: Vec<Segment>,
    pub holds: Vec<HoldSpan>,
    pub grasps: Vec<UsedGrasp>,
}
