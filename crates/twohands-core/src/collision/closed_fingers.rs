//! The fingers of a holding hand, closed on the object: built from the scene's open fingers.

use super::bodies::ClosedFingers;
use super::robot_model::Anchor;
use super::scene::CollisionScene;
use super::spheres::Sphere;
use crate::model::ArmId;
use crate::{Error, Result};

/// Finger links that move less than this when the jaws close are taken as not moved (the palm).
const MOVED: f64 = 1e-9;

impl CollisionScene {
    /// The fingers of `arm`'s gripper closed to `width` (its finger joints at
    /// `Gripper::finger_values(width)`, mimic joints following), in the TCP frame: each gripper
    /// body that closing moves, its spheres and shapes carried from the open pose.
    pub fn closed_fingers(&self, arm: ArmId, width: f64) -> Result<ClosedFingers> {
        if !width.is_finite() || width < 0.0 {
            return Err(Error::invalid("grasp width", format!("must be a finite, non-negative opening in metres, got {width}")));
        }
        let robot = self.robot();
        let model = &robot.model;
        let arm_model = robot.arm_by_id(arm);
        let gripper = arm_model.gripper.as_ref().ok_or_else(|| {
            Error::invalid(format!("arms.{}.gripper", arm.name()), "a held object's closed fingers need the arm's gripper in the robot config")
        })?;
        let open_q = robot.full_configuration(None, None)?;
        let mut closed_q = open_q.clone();
        for (&joint, value) in gripper.finger_joints.iter().zip(gripper.finger_values(width)) {
            if let Some(index) = model.joints[joint].q_index {
                closed_q[index] = value;
            }
        }
        let (mut open, mut closed) = (Vec::new(), Vec::new());
        model.link_poses(&open_q, &mut open)?;
        model.link_poses(&closed_q, &mut closed)?;
        let last = arm_model.chain.dof() - 1;
        let tcp_inverse = arm_model.chain.tcp_offset.inverse();
        let (mut spheres, mut parts) = (Vec::new(), Vec::new());
        for moving in self.moving() {
            let body = &self.bodies()[moving.body];
            if !body.is_gripper || body.anchor != (Anchor::Arm { arm, joint: last }) {
                continue;
            }
            let (link_open, link_closed) = (open[body.link], closed[body.link]);
            let moved = (link_open.translation - link_closed.translation).norm() + (link_open.rotation - link_closed.rotation).norm();
            if moved < MOVED {
                continue;
            }
            // Anchor-frame geometry at the open pose, to the TCP frame with the jaws closed: into
            // the link frame (offset⁻¹), by the link's move in the world (open⁻¹ · closed), and
            // back through the anchor, which closing leaves where it was.
            let open_to_closed = body.offset.compose(&link_open.inverse()).compose(&link_closed).compose(&body.offset.inverse());
            let to_tcp = tcp_inverse.compose(&open_to_closed);
            spheres.extend(body.spheres.iter().map(|s| Sphere { centre: to_tcp.transform_point(&s.centre), radius: s.radius }));
            parts.extend(moving.parry_parts.iter().map(|(shape, local)| (shape.clone(), to_tcp.compose(local))));
        }
        Ok(ClosedFingers { width, spheres, parts })
    }
}
