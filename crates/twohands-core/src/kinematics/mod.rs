//! Forward kinematics, geometric Jacobian and manipulability of serial arm chains.
//!
//! Pinocchio's split: an immutable [`ArmChain`] and a reusable [`ChainData`]
//! workspace, with the algorithms as plain functions over the two.

mod batch;
mod chain;
mod lanes;
mod manipulability;
mod parallel;

pub use batch::{fk_batch, jacobian_batch, manipulability_batch};
pub use chain::{forward_kinematics, jacobian, ArmChain, ChainData, ChainJoint, ChainLink};
pub use lanes::{FixedTransform, LaneChain, LaneFrame};
pub use manipulability::{manipulability, manipulability_from_jacobian};
pub use parallel::{pool, Threads};
