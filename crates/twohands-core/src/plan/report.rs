//! Rejected options counted by stage and reason, for a user to act on.

use std::collections::BTreeMap;

#[derive(Clone, Debug, Default, PartialEq)]
pub struct Report {
    /// stage → reason → count, e.g. "right grasps at the handover" → "in collision" → 24.
    pub rejections: BTreeMap<String, BTreeMap<String, usize>>,
}

impl Report {
    pub fn count(&mut self, stage: &str, reason: &str, n: usize) {
        if n > 0 {
            *self.rejections.entry(stage.to_string()).or_default().entry(reason.to_string()).or_default() += n;
        }
    }

    pub fn grasps(&mut self, stage: &str, sampled: usize, rejections: &crate::grasp::GraspRejections) {
        self.count(stage, "sampled", sampled);
        self.count(stage, "no IK", rejections.no_ik);
        self.count(stage, "IK in collision", rejections.in_collision);
    }

    /// "stage: 64 sampled, 40 no IK, 24 IK in collision; ..." for the stages that rejected.
    pub fn summary(&self) -> String {
        self.rejections
            .iter()
            .map(|(stage, reasons)| format!("{stage}: {}", reasons.iter().map(|(reason, n)| format!("{n} {reason}")).collect::<Vec<_>>().join(", ")))
            .collect::<Vec<_>>()
            .join("; ")
    }
}
