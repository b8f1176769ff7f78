//! Grasps for a parallel-jaw gripper: grasp sets in the object frame (`sets.rs`, with antipodal
//! sampling of meshes in `antipodal.rs`), and the grasp type itself (`candidate.rs`).
//! Feasibility at an object pose and the paper's Algorithms 1 and 2 build on these.

mod antipodal;
mod candidate;
mod sets;

pub use candidate::Grasp;
pub use sets::{grasp_set, GraspSetSettings};
