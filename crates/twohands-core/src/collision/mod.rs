//! Collision checking of the dual-arm robot against itself, held objects and the world.
//!
//! Layout, after VAMP: robot links that move are sphere models (structure of arrays), the world
//! and the static torso are exact primitives. `CheckMode::Fast` answers from the spheres alone
//! (conservative: never misses a collision); `CheckMode::Exact` confirms sphere hits on the true
//! geometry with parry. Choices and figures: docs/collision.md.

mod acm;
mod checker;
mod clearance;
mod distance_grid;
mod environment;
mod lanes;
mod model;
mod pair_table;
mod queries;
mod robot_model;
mod scoped;
mod shapes;
mod spheres;

pub use acm::{adjacent_pairs, srdf_disabled_pairs, structural, AllowedCollisions, DisableReason};
pub use checker::{AttachedObject, CheckMode, CheckerData, CollisionChecker, Part, Scope, EXACT_MARGIN};
pub use distance_grid::{DistanceGrid, DistanceGridSettings};
pub use environment::Obstacle;
pub use lanes::{LaneData, LaneModel, LaneVerdict, LANE_MARGIN};
pub use model::{build_collision_model, sample_allowed_collisions, AcmSettings, CollisionModelCache, ALWAYS_FRACTION, CACHE_FORMAT_VERSION};
pub use pair_table::{PairTable, PairTableSettings};
pub use queries::{check_batch, check_motion, check_motions, check_motions_in, MotionCheck};
pub use robot_model::{collision_bodies, object_spheres, Anchor, CollisionBody, MeshLoader, SphereModelSettings};
pub use scoped::check_block;
pub use shapes::{parry_pose, Primitive, TriangleMesh};
pub use spheres::{fit_spheres, measure_error, Sphere, SphereFit, SphereFitSettings};
