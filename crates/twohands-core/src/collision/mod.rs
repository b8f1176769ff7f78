//! Collision checking of the dual-arm robot against itself, held objects and the world.
//!
//! Layout, after VAMP: robot links that move are sphere models (structure of arrays), the world
//! and the static torso are exact primitives. `CheckMode::Fast` answers from the spheres alone
//! (conservative: never misses a collision); `CheckMode::Exact` confirms sphere hits on the true
//! geometry with parry. Choices and figures: docs/collision.md.
//!
//! Files, each importing only those above it: shapes, spheres, robot_model, acm; contact (what
//! counts as contact); distance_grid, environment (obstacles); bodies (what moves); pair_table;
//! scene (the immutable [`CollisionScene`]); closed_fingers (a holding hand's fingers); lanes/ (the batch kernel, compiled from the scene);
//! held (the layer of held objects); checker (scene + layer, and the f64 placement); exact (the
//! f64 checks); clearance (f64 certificates of sweep stretches); queries (single checks,
//! batches and motions through the kernel); model (building and caching the collision model).

mod acm;
mod bodies;
mod checker;
mod clearance;
mod closed_fingers;
mod contact;
mod distance_grid;
mod environment;
mod exact;
mod held;
mod lanes;
mod model;
mod pair_table;
mod queries;
mod robot_model;
mod scene;
mod scoped;
mod shapes;
mod spheres;

pub use acm::{adjacent_pairs, srdf_disabled_pairs, structural, AllowedCollisions, DisableReason};
pub use bodies::{AttachedObject, ClosedFingers, MovingBody, SphereArrays};
pub use checker::{CheckerData, CollisionChecker, Part, Scope};
pub use contact::{CheckMode, EXACT_MARGIN};
pub use distance_grid::{DistanceGrid, DistanceGridSettings};
pub use environment::Obstacle;
pub use held::HeldObjects;
pub use lanes::{LaneData, LaneModel, LaneObject, LaneObjects, LaneVerdict, StillArms, LANE_MARGIN};
pub use model::{build_collision_model, sample_allowed_collisions, AcmSettings, CollisionModelCache, ALWAYS_FRACTION, CACHE_FORMAT_VERSION};
pub use pair_table::{PairTable, PairTableSettings};
pub use queries::{check_batch, check_motion, check_motions, check_motions_in, MotionCheck};
pub use robot_model::{collision_bodies, object_spheres, Anchor, CollisionBody, MeshLoader, SphereModelSettings};
pub use scene::{CollisionScene, GROUPS_PER_ARM};
pub use scoped::check_block;
pub use shapes::{inflated, parry_pose, Primitive, TriangleMesh};
pub use spheres::{fit_spheres, measure_error, Sphere, SphereFit, SphereFitSettings};
