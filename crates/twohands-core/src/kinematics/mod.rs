//! Forward kinematics, geometric Jacobian and manipulability of serial arm chains.
//!
//! Pinocchio's split: an immutable [`crate::model::ArmChain`] and a reusable [`ChainData`]
//! workspace, with the algorithms as plain functions over the two.

mod batch;
mod chain;
mod lanes;
mod manipulability;

pub use batch::{fk_batch, jacobian_batch, manipulability_batch};
pub use chain::{forward_kinematics, jacobian, ChainData};
pub use lanes::{FixedTransform, LaneChain, LaneFrame};
pub use manipulability::{manipulability, manipulability_from_jacobian};
