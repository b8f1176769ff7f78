//! What a motion planner is given (docs/planning.md): the joint space it plans in, and the one
//! door into collision checking it uses, [`MotionValidity`]. The planner itself is built on
//! these, on the IK solver, and on nothing else of the core.

mod space;
mod validity;

pub use space::JointSpace;
pub use validity::{CollisionValidity, MotionValidity, ValidityWorkspace};
