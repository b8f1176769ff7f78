//! What the reachability map says of a task, as the order in which the pipeline tries options.
//! The map is a fast prior and IK the judge: an option the map rules out is still tried, after
//! those it favours, so that a sampled map's boundary never makes a feasible task infeasible.

use super::pipeline::TaskInput;
use crate::collision::Primitive;
use crate::handover::{choose_strategy, handover_candidates, HandoverSelection, HandoverSettings, StrategyChoice};
use crate::math::Frame;
use crate::model::ArmId;
use crate::reach::ReachMap;
use crate::Result;

/// The task to plan: the object's shape, where it starts and where it goes.
#[derive(Clone, Debug)]
pub struct Task {
    pub object: Primitive,
    pub start: Frame,
    pub goal: Frame,
    /// Approach-direction bins a grasp may use at the start and at the goal (see
    /// [`choose_strategy`]).
    pub usable_directions: [u64; 2],
}

/// The map's view of a task, and the pipeline's input in that order.
#[derive(Clone, Debug)]
pub struct TaskPrior {
    pub input: TaskInput,
    pub choice: StrategyChoice,
    pub handovers: HandoverSelection,
}

/// Orders the options of `task` by what `map` says: the arms that reach both poses first (the
/// more dexterous first), then the others; the handover direction from an arm that reaches the
/// start to one that reaches the goal first, then the other; handover poses ranked by `settings`.
pub fn task_prior(map: &ReachMap, task: &Task, settings: &HandoverSettings) -> Result<TaskPrior> {
    let choice = choose_strategy(map, &task.start, &task.goal, task.usable_directions[0], task.usable_directions[1]);
    let reaches = |at: &[crate::handover::ArmAtPose; 2], arm: ArmId| at[arm.index()].reachable();
    let score = |arm: ArmId| {
        let both = reaches(&choice.start, arm) && reaches(&choice.goal, arm);
        let reached = reaches(&choice.start, arm) as u8 + reaches(&choice.goal, arm) as u8;
        (both, reached, choice.start[arm.index()].manipulability + choice.goal[arm.index()].manipulability)
    };
    let mut single_arm = ArmId::BOTH.to_vec();
    single_arm.sort_by(|&a, &b| score(b).partial_cmp(&score(a)).unwrap_or(std::cmp::Ordering::Equal));
    let direction_score = |(first, second): (ArmId, ArmId)| reaches(&choice.start, first) as u8 + reaches(&choice.goal, second) as u8;
    let mut handover_directions = vec![(ArmId::Left, ArmId::Right), (ArmId::Right, ArmId::Left)];
    handover_directions.sort_by_key(|&d| std::cmp::Reverse(direction_score(d)));
    let handovers = handover_candidates(map, &task.start, &task.goal, settings)?;
    let input = TaskInput {
        object: task.object.clone(),
        start: task.start,
        goal: task.goal,
        single_arm,
        handover_directions,
        handovers: handovers.candidates.iter().map(|c| (c.pose, c.manipulability)).collect(),
    };
    Ok(TaskPrior { input, choice, handovers })
}
