//! What a motion planner is given (docs/planning.md): the joint space it plans in and the one
//! door into collision checking it uses, [`MotionValidity`]; and the planning of one arm's
//! motion on those and on the IK solver alone: IK-BiRRT toward a goal region (`ik_birrt.rs`),
//! shortcutting, straight lines of the TCP (`cartesian.rs`), and one arm's view of a two-arm
//! checker (`arm.rs`).

mod arm;
mod cartesian;
mod ik_birrt;
mod shortcut;
mod space;
mod validity;

pub use arm::{ArmValidity, ArmValidityWorkspace};
pub use cartesian::{cartesian_line, CartesianFailure, CartesianSettings};
pub use ik_birrt::{ik_birrt, GoalConfigurations, GoalRegion, IkBiRrtSettings, PathFailure, PlannerStats};
pub use shortcut::{path_length, shortcut, ShortcutSettings};
pub use space::JointSpace;
pub use validity::{CollisionValidity, MotionValidity, ValidityWorkspace};
