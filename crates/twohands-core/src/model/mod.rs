//! The robot model: an immutable kinematic tree read from a URDF, plus the
//! config that names the two arms. Mutable state lives in the kinematics workspaces.

mod chain;
mod config;
mod geometry;
mod gripper;
mod layout;
mod robot;
mod tree;

pub use chain::{ArmChain, ChainJoint, ChainLink};
pub use config::{ArmConfig, CollisionConfig, FileSource, GripperConfig, PackageFile, PoseConfig, RobotConfig};
pub use geometry::{check_mesh_scale, Geometry, PackageResolver, Shape};
pub use gripper::Gripper;
pub use layout::{ArmId, DualLayout};
pub use robot::{Arm, Robot, ARM_NAMES};
pub use tree::{Joint, JointKind, Limits, Link, Mimic, Model};
