//! Deciding what to do before any motion is planned (paper sections II-B and II-C.1):
//! which arm or arms the task needs, and where the object changes hands.

mod candidates;
mod task;

pub use candidates::{handover_candidates, slerp, HandoverCandidate, HandoverCriterion, HandoverSelection, HandoverSettings};
pub use task::{choose_strategy, evaluate_task, ArmAtPose, Strategy, StrategyChoice, TaskDecision};
