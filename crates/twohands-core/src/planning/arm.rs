//! One arm's view of a two-arm validity checker: the planner moves one arm, the other stands
//! still at a given configuration (the paper's transit and transfer paths move one arm at a time).

use super::validity::MotionValidity;
use crate::model::{ArmId, DualLayout};

/// `inner` (over both arms' joints) seen from `arm`, the other arm held at `other_q`.
pub struct ArmValidity<V> {
    inner: V,
    layout: DualLayout,
    arm: ArmId,
    other_q: Vec<f64>,
}

impl<V> ArmValidity<V> {
    pub fn new(inner: V, layout: DualLayout, arm: ArmId, other_q: &[f64]) -> Self {
        debug_assert_eq!(other_q.len(), layout.arm_dof(arm.other()));
        Self { inner, layout, arm, other_q: other_q.to_vec() }
    }

    pub fn inner(&self) -> &V {
        &self.inner
    }
}

/// The inner workspace and the two dual vectors the arm's values are written into.
pub struct ArmValidityWorkspace<W> {
    inner: W,
    a: Vec<f64>,
    b: Vec<f64>,
}

impl<V: MotionValidity> ArmValidity<V> {
    fn place(&self, out: &mut [f64], q_arm: &[f64]) {
        self.layout.set_arm(out, self.arm, q_arm);
    }
}

impl<V: MotionValidity> MotionValidity for ArmValidity<V> {
    type Workspace = ArmValidityWorkspace<V::Workspace>;

    fn workspace(&self) -> Self::Workspace {
        let mut dual = vec![0.0; self.layout.dof()];
        self.layout.set_arm(&mut dual, self.arm.other(), &self.other_q);
        ArmValidityWorkspace { inner: self.inner.workspace(), a: dual.clone(), b: dual }
    }

    fn is_valid(&self, workspace: &mut Self::Workspace, q: &[f64]) -> bool {
        self.place(&mut workspace.a, q);
        self.inner.is_valid(&mut workspace.inner, &workspace.a)
    }

    fn is_motion_valid(&self, workspace: &mut Self::Workspace, a: &[f64], b: &[f64]) -> bool {
        self.place(&mut workspace.a, a);
        self.place(&mut workspace.b, b);
        self.inner.is_motion_valid(&mut workspace.inner, &workspace.a, &workspace.b)
    }
}
