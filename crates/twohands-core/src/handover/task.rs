//! Task evaluation (section II-B): one arm, a handover either way, or infeasible.

use nalgebra::Vector3;

use super::candidates::{handover_candidates, HandoverSelection, HandoverSettings};
use crate::math::Frame;
use crate::reach::{ReachMap, DIRECTION_BINS};
use crate::Result;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Strategy {
    SingleLeft,
    SingleRight,
    HandoverLeftToRight,
    HandoverRightToLeft,
    Infeasible,
}

impl Strategy {
    pub fn name(self) -> &'static str {
        match self {
            Strategy::SingleLeft => "single_left",
            Strategy::SingleRight => "single_right",
            Strategy::HandoverLeftToRight => "handover_left_to_right",
            Strategy::HandoverRightToLeft => "handover_right_to_left",
            Strategy::Infeasible => "infeasible",
        }
    }

    pub fn is_handover(self) -> bool {
        matches!(self, Strategy::HandoverLeftToRight | Strategy::HandoverRightToLeft)
    }
}

/// What the map says about one arm at one pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmAtPose {
    pub samples: u32,
    pub manipulability: f64,
    /// Direction bins reached in the voxel that a grasp may use there.
    pub usable_directions: u32,
    pub inside_map: bool,
}

impl ArmAtPose {
    /// Reached, and with at least one approach direction that a grasp can use.
    pub fn reachable(&self) -> bool {
        self.samples > 0 && self.usable_directions > 0
    }
}

/// The strategy the map alone decides, and why.
#[derive(Clone, Debug)]
pub struct StrategyChoice {
    pub strategy: Strategy,
    pub reason: String,
    /// [left, right] at the start and at the goal.
    pub start: [ArmAtPose; 2],
    pub goal: [ArmAtPose; 2],
}

/// The task's evaluation: the strategy and, for a handover, the ranked handover poses.
#[derive(Clone, Debug)]
pub struct TaskDecision {
    pub choice: StrategyChoice,
    pub handover: Option<HandoverSelection>,
}

fn at_pose(map: &ReachMap, arm: usize, point: &Vector3<f64>, usable: u64) -> ArmAtPose {
    let inside_map = map.grid.index_of(point).is_some();
    ArmAtPose {
        samples: map.count_at(arm, point),
        manipulability: map.manipulability_at(arm, point),
        usable_directions: (map.directions_at(arm, point) & usable).count_ones(),
        inside_map,
    }
}

fn describe_point(p: &Vector3<f64>) -> String {
    format!("({:.3}, {:.3}, {:.3})", p[0], p[1], p[2])
}

/// Why one pose is or is not reachable, per arm, in words.
fn describe_pose(map: &ReachMap, label: &str, point: &Vector3<f64>, arms: &[ArmAtPose; 2], usable: u64) -> String {
    let names = &map.arm_names;
    if !arms[0].inside_map {
        return format!("the {label} {} is outside both arms' workspace", describe_point(point));
    }
    if arms.iter().all(|a| a.samples == 0) {
        return format!("the {label} {} is unreachable for both arms", describe_point(point));
    }
    let mut parts = Vec::new();
    for (arm, arm_at_pose) in arms.iter().enumerate() {
        let text = if arm_at_pose.reachable() {
            format!("reachable by the {} arm (manipulability {:.4})", names[arm], arm_at_pose.manipulability)
        } else if arm_at_pose.samples > 0 {
            format!(
                "reached by the {} arm only with approach directions that no grasp can use there ({} of {} direction bins usable, none reached)",
                names[arm],
                usable.count_ones(),
                DIRECTION_BINS
            )
        } else {
            format!("unreachable for the {} arm", names[arm])
        };
        parts.push(text);
    }
    format!("the {label} {} is {} and {}", describe_point(point), parts[0], parts[1])
}

/// Decides the strategy from the map at the start and the goal, as in the paper:
/// both poses reachable by one arm → that arm alone (the one with the higher
/// manipulability if both qualify); start and goal reachable only by different
/// arms → a handover; otherwise infeasible. `*_usable` masks the approach
/// directions a grasp may use at each pose.
pub fn choose_strategy(map: &ReachMap, start: &Frame, goal: &Frame, start_usable: u64, goal_usable: u64) -> StrategyChoice {
    let (ps, pg) = (start.translation, goal.translation);
    let s = [at_pose(map, 0, &ps, start_usable), at_pose(map, 1, &ps, start_usable)];
    let g = [at_pose(map, 0, &pg, goal_usable), at_pose(map, 1, &pg, goal_usable)];
    let alone = [s[0].reachable() && g[0].reachable(), s[1].reachable() && g[1].reachable()];
    let details = format!("{}; {}", describe_pose(map, "start", &ps, &s, start_usable), describe_pose(map, "goal", &pg, &g, goal_usable));
    let names = &map.arm_names;
    let (strategy, summary) = match alone {
        [true, true] => {
            let score = |arm: usize| s[arm].manipulability + g[arm].manipulability;
            let arm = if score(0) >= score(1) { 0 } else { 1 };
            (
                if arm == 0 { Strategy::SingleLeft } else { Strategy::SingleRight },
                format!(
                    "both arms reach start and goal; the {} arm has the higher manipulability there ({:.4} vs {:.4}, summed over the two poses)",
                    names[arm],
                    score(arm),
                    score(1 - arm)
                ),
            )
        }
        [true, false] => (Strategy::SingleLeft, format!("only the {} arm reaches both start and goal", names[0])),
        [false, true] => (Strategy::SingleRight, format!("only the {} arm reaches both start and goal", names[1])),
        [false, false] => {
            if s[0].reachable() && g[1].reachable() {
                (Strategy::HandoverLeftToRight, format!("no arm reaches both poses: the {} arm picks, the {} arm places", names[0], names[1]))
            } else if s[1].reachable() && g[0].reachable() {
                (Strategy::HandoverRightToLeft, format!("no arm reaches both poses: the {} arm picks, the {} arm places", names[1], names[0]))
            } else {
                (Strategy::Infeasible, "no arm reaches both poses, and no handover helps: the start and the goal are not reached by one arm each".to_string())
            }
        }
    };
    StrategyChoice { strategy, reason: format!("{summary}: {details}"), start: s, goal: g }
}

/// Evaluates the task and, when it needs a handover, ranks the handover poses.
/// A handover with no voxel that both arms reach becomes infeasible.
pub fn evaluate_task(map: &ReachMap, start: &Frame, goal: &Frame, start_usable: u64, goal_usable: u64, settings: &HandoverSettings) -> Result<TaskDecision> {
    let mut choice = choose_strategy(map, start, goal, start_usable, goal_usable);
    if !choice.strategy.is_handover() {
        return Ok(TaskDecision { choice, handover: None });
    }
    let selection = handover_candidates(map, start, goal, settings)?;
    if selection.candidates.is_empty() {
        choice.strategy = Strategy::Infeasible;
        choice.reason = format!("a handover is needed but no voxel is reachable by both arms: {}", choice.reason);
    }
    Ok(TaskDecision { choice, handover: Some(selection) })
}
