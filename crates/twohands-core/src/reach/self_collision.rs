//! The reachability map's sample filter once collision checking exists: samples where the arm
//! hits itself or the torso are left out (the other arm, held at home, is ignored).
//!
//! Each arm's samples go through the batch kernel of a checker narrowed to that arm against
//! itself and the torso, eight at a time, and whatever the kernel leaves unsure is settled on the
//! exact geometry: each sample is kept exactly where `collision_in_scope(.., Scope::arm_self)`
//! finds it free.

use std::any::Any;

use super::builder::SampleFilter;
use crate::collision::{check_block, CheckMode, CheckerData, CollisionChecker};
use crate::model::{ArmId, DualLayout};
use crate::vector::LANES;

pub struct SelfCollisionFilter {
    /// Per arm, the checker narrowed to that arm against itself and the torso.
    narrowed: [CollisionChecker; 2],
    layout: DualLayout,
    /// Both arms at home, `LANES` times: a block's rows before its samples are written in.
    homes: Vec<f64>,
}

impl SelfCollisionFilter {
    pub fn new(checker: &CollisionChecker) -> Self {
        let robot = checker.robot();
        let layout = robot.layout();
        let home = layout.join(&robot.arms[0].home, &robot.arms[1].home);
        Self { narrowed: ArmId::BOTH.map(|arm| checker.narrowed_to_arm_self(arm)), layout, homes: home.repeat(LANES) }
    }
}

struct Scratch {
    data: [CheckerData; 2],
    block: Vec<f64>,
}

impl SampleFilter for SelfCollisionFilter {
    fn workspace(&self) -> Box<dyn Any + Send> {
        Box::new(Scratch { data: self.narrowed.each_ref().map(CollisionChecker::data), block: self.homes.clone() })
    }

    fn keep(&self, workspace: &mut dyn Any, arm: usize, configurations: &[f64], keep: &mut [bool]) {
        let scratch = workspace.downcast_mut::<Scratch>().expect("the workspace this filter made");
        let arm = ArmId::BOTH[arm];
        let (own, n) = (self.layout.arm_dof(arm), self.layout.dof());
        for (samples, flags) in configurations.chunks(LANES * own).zip(keep.chunks_mut(LANES)) {
            let block = &mut scratch.block[..flags.len() * n];
            for (row, q) in block.chunks_exact_mut(n).zip(samples.chunks_exact(own)) {
                self.layout.set_arm(row, arm, q);
            }
            // Samples lie within the sampling limits, which the checker takes.
            let hits = check_block(&self.narrowed[arm.index()], &mut scratch.data[arm.index()], block, CheckMode::Exact);
            for (l, flag) in flags.iter_mut().enumerate() {
                *flag = hits >> l & 1 == 0;
            }
        }
    }

    fn describe(&self) -> String {
        "self-collision (exact geometry: the arm against itself and the torso)".into()
    }
}
