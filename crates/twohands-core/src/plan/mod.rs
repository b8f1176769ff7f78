//! From a task to a plan: the world a plan moves through (`world.rs`), the plan before timing
//! (`motion_plan.rs`), the rejected options (`report.rs`), the pipeline (`pipeline.rs`) and
//! the timeline of both arms and grippers (`timing.rs`).

mod motion_plan;
mod pipeline;
mod report;
mod timing;
mod world;

pub use motion_plan::{HoldSpan, Motion, MotionPlan, Segment, Support, Surroundings, UsedGrasp};
pub use pipeline::{plan_motion, PipelineOutcome, PipelineSettings, TaskInput};
pub use report::Report;
pub use timing::{time_motion_plan, HoldInterval, PlanTrajectory, TimingSettings};
pub use world::{ObjectState, PlanningWorld};
