//! Motion planning for one arm: the joint space (`space.rs`), the planners' door to collision
//! checking (`validity.rs`), IK-BiRRT toward a goal region (`ik_birrt.rs`), shortcutting, and
//! straight lines of the TCP (`cartesian.rs`).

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
pub use validity::MotionValidity;
