//! One grasp of an object: where the TCP goes, how wide the jaws close, how the hand comes and goes.

use nalgebra::Vector3;

use crate::math::Frame;

/// A grasp in the object frame. The TCP's z axis is the approach direction (the hand moves along
/// +z onto the object) and its y axis the closing direction, as in the robot config's convention.
#[derive(Clone, Debug, PartialEq)]
pub struct Grasp {
    /// Index in the grasp set it came from: grasps at two object poses are the same grasp when
    /// their ids match (Algorithm 2 intersects sets by id).
    pub id: usize,
    /// The TCP pose in the object frame, with the jaws closed on the object.
    pub tcp_in_object: Frame,
    /// The object's width between the jaws [m].
    pub width: f64,
    /// How far back along −z the hand waits before its straight approach [m].
    pub pregrasp_distance: f64,
    /// How far back along −z the hand withdraws after letting go [m].
    pub retreat_distance: f64,
}

impl Grasp {
    /// The approach direction in the object frame (the TCP's z axis).
    pub fn approach(&self) -> Vector3<f64> {
        self.tcp_in_object.rotation.column(2).into_owned()
    }

    /// The TCP pose in the world with the object at `object_pose`.
    pub fn tcp_pose(&self, object_pose: &Frame) -> Frame {
        object_pose.compose(&self.tcp_in_object)
    }

    /// The pregrasp TCP pose: the grasp pose backed off along its approach axis.
    pub fn pregrasp_pose(&self, object_pose: &Frame) -> Frame {
        backed_off(&self.tcp_pose(object_pose), self.pregrasp_distance)
    }

    /// Where the hand ends after letting go and withdrawing.
    pub fn retreat_pose(&self, object_pose: &Frame) -> Frame {
        backed_off(&self.tcp_pose(object_pose), self.retreat_distance)
    }

    /// The object's pose in the TCP frame while held.
    pub fn object_in_tcp(&self) -> Frame {
        self.tcp_in_object.inverse()
    }
}

/// `pose` moved by `distance` along its own −z.
fn backed_off(pose: &Frame, distance: f64) -> Frame {
    let z = pose.rotation.column(2).into_owned();
    Frame::new(pose.rotation, pose.translation - z * distance)
}
