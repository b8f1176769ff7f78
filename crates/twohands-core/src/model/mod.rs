//! The robot model: an immutable kinematic tree read from a URDF, plus the
//! config that names the two arms. Mutable state lives in the kinematics workspaces.

mod config;
mod geometry;
mod robot;
mod tree;

pub use config::{ArmConfig, GripperConfig, PoseConfig, RobotConfig};
pub use geometry::{check_mesh_scale, Geometry, PackageResolver, Shape};
pub use robot::{Arm, Robot, ARM_NAMES};
pub use tree::{Joint, JointKind, Limits, Link, Model};
