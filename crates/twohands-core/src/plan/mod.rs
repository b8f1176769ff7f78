//! From a task to a plan: the world a plan moves through (`world.rs`), the plan before timing
//! (`motion_plan.rs`), the rejected options (`report.rs`), SampleGrasps at a resting pose
//! (`resting_grasps.rs`), the pipeline (`pipeline.rs`) and
//! the timeline of both arms and grippers (`timing.rs`).

mod motion_plan;
mod pipeline;
mod planner;
mod report;
mod resting_grasps;
mod scene_world;
mod task_prior;
mod timing;
mod world;

pub use motion_plan::{HoldSpan, Motion, MotionPlan, Segment, Support, Surroundings, UsedGrasp};
pub use pipeline::{plan_motion, PipelineOutcome, PipelineSettings, TaskInput};
pub use planner::{plan_task, PlannedTask, PlannerSettings};
pub use report::Report;
pub use resting_grasps::{resting_grasps, RestingGrasps};
pub use scene_world::{SceneWorld, SceneWorldSettings};
pub use task_prior::{task_prior, Task, TaskPrior};
pub use timing::{time_motion_plan, HoldInterval, PlanTrajectory, TimingSettings};
pub use world::{ObjectState, PlanningWorld};
