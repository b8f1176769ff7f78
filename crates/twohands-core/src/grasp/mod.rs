//! Grasps for a parallel-jaw gripper: grasp sets in the object frame (`sets.rs`, with antipodal
//! sampling of meshes in `antipodal.rs`), and the grasp type itself (`candidate.rs`).
//! Feasibility at an object pose and Algorithm 2 (`feasibility.rs`) build on these.

mod antipodal;
mod candidate;
mod feasibility;
mod sets;

pub use candidate::Grasp;
pub use feasibility::{intersect_by_goal_manipulability, sample_grasps, GraspPair, GraspRejections, GraspSampling, GraspSolution, SolutionChoice};
pub use sets::{grasp_set, GraspSetSettings};
