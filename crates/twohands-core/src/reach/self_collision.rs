//! The reachability map's sample filter once collision checking exists: samples where the arm
//! hits itself or the torso are left out (the other arm, held at home, is ignored).

use std::any::Any;
use std::sync::Arc;

use super::builder::SampleFilter;
use crate::collision::{CheckMode, CheckerData, CollisionChecker, Scope};
use crate::kinematics::ChainData;
use crate::model::ArmId;

pub struct SelfCollisionFilter {
    checker: Arc<CollisionChecker>,
}

impl SelfCollisionFilter {
    pub fn new(checker: Arc<CollisionChecker>) -> Self {
        Self { checker }
    }
}

struct Scratch {
    data: CheckerData,
    full: Vec<f64>,
}

impl SampleFilter for SelfCollisionFilter {
    fn workspace(&self) -> Box<dyn Any + Send> {
        let robot = self.checker.robot();
        let mut full = robot.arms[0].home.clone();
        full.extend_from_slice(&robot.arms[1].home);
        Box::new(Scratch { data: self.checker.data(), full })
    }

    fn keep(&self, workspace: &mut dyn Any, arm: usize, q: &[f64], _: &ChainData) -> bool {
        let scratch = workspace.downcast_mut::<Scratch>().expect("the workspace this filter made");
        let split = self.checker.robot().arms[0].chain.dof();
        let own = if arm == 0 { 0..split } else { split..scratch.full.len() };
        scratch.full[own].copy_from_slice(q);
        self.checker.collision_in_scope(&mut scratch.data, &scratch.full, CheckMode::Exact, Scope::arm_self(ArmId::BOTH[arm])).is_none()
    }

    fn describe(&self) -> String {
        "self-collision (exact geometry: the arm against itself and the torso)".into()
    }
}
