//! The reachability map R of the paper (section II-A), extended into a capability map.
//!
//! Each arm samples random joint configurations; the voxel that holds the TCP
//! records the number of samples, their mean Yoshikawa manipulability (0 means
//! unreachable) and which approach directions (TCP z axes) reached it
//! (Zacharias et al.'s capability map). Choices and defaults: docs/reachability.md.

mod builder;
mod directions;
mod grid;
mod map;
mod self_collision;

pub use builder::{build, KeepAll, ReachBuilder, ReachSettings, SampleFilter, CHUNK_SAMPLES};
pub use directions::{DirectionBins, DIRECTION_BINS};
pub use grid::VoxelGrid;
pub use map::{ArmReach, ReachMap};
pub use self_collision::SelfCollisionFilter;
