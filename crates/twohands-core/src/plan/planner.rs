//! A task planned end to end: the map's prior, the pipeline of Algorithms 1 and 2 in the world of
//! a collision scene, and the timing of the result, each stage timed.

use std::time::Instant;

use super::pipeline::{plan_motion, PipelineOutcome, PipelineSettings};
use super::scene_world::{SceneWorld, SceneWorldSettings};
use super::task_prior::{task_prior, Task, TaskPrior};
use super::timing::{time_motion_plan, PlanTrajectory, TimingSettings};
use crate::collision::CollisionChecker;
use crate::handover::HandoverSettings;
use crate::ik::IkSolver;
use crate::reach::ReachMap;
use crate::Result;

#[derive(Clone, Debug, Default)]
pub struct PlannerSettings {
    pub handover: HandoverSettings,
    pub world: SceneWorldSettings,
    pub pipeline: PipelineSettings,
    pub timing: TimingSettings,
}

impl PlannerSettings {
    /// These settings with every random process seeded from `seed` (grasp sampling of meshes,
    /// path searches, shortcutting): the same seed gives the same plan.
    pub fn seeded(mut self, seed: u64) -> PlannerSettings {
        self.pipeline.grasps.seed = seed;
        self.pipeline.birrt.seed = seed;
        self.pipeline.shortcut.seed = seed;
        self
    }
}

/// What planning a task gave: the map's view, the pipeline's outcome and, when it found a plan,
/// its timeline.
#[derive(Clone, Debug)]
pub struct PlannedTask {
    pub prior: TaskPrior,
    pub outcome: PipelineOutcome,
    pub trajectory: Option<PlanTrajectory>,
    /// Wall time per stage [s], in order: the prior, the pipeline's stages, the timing.
    pub stage_seconds: Vec<(String, f64)>,
}

impl PlannedTask {
    pub fn total_seconds(&self) -> f64 {
        self.stage_seconds.iter().map(|(_, s)| s).sum()
    }
}

/// Plans `task` for the robot of `checker` (its scene's obstacles; `solvers` per arm, left then
/// right) with `map` as the prior. Errors only for bad input; an infeasible task comes back as an
/// outcome with its reason and report.
pub fn plan_task(
    checker: &CollisionChecker,
    solvers: [&dyn IkSolver; 2],
    map: &ReachMap,
    object_name: &str,
    task: &Task,
    settings: &PlannerSettings,
) -> Result<PlannedTask> {
    let began = Instant::now();
    let prior = task_prior(map, task, &settings.handover)?;
    let world = SceneWorld::new(checker, object_name, task.object.clone(), settings.world.clone())?;
    let mut stage_seconds = vec![("task evaluation".to_string(), began.elapsed().as_secs_f64())];
    let robot = checker.robot();
    let outcome = plan_motion(robot, solvers, &world, &prior.input, &settings.pipeline)?;
    stage_seconds.extend(outcome.stage_seconds.iter().cloned());
    let trajectory = match &outcome.motion {
        Some(motion) => {
            let began = Instant::now();
            let trajectory = time_motion_plan(robot, &world, motion, &settings.timing)?;
            stage_seconds.push(("timing".to_string(), began.elapsed().as_secs_f64()));
            Some(trajectory)
        }
        None => None,
    };
    Ok(PlannedTask { prior, outcome, trajectory, stage_seconds })
}
