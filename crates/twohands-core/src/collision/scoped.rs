//! Checks narrowed to one arm against itself and the torso, through the batch kernel: what the
//! reachability map leaves out ([`Scope::arm_self`]), eight samples per kernel call.

use std::sync::Arc;

use super::checker::{CheckerData, CollisionChecker};
use super::contact::CheckMode;
use crate::model::ArmId;
use crate::vector::{Lanes, Mask, LANES};

impl CollisionChecker {
    /// This checker narrowed to `arm` against itself and the torso: no obstacles, no held
    /// objects, and only the pairs and torso parts that [`Scope::arm_self`] checks, with its
    /// kernel compiled for those alone. Its whole check (`first_collision`, [`check_block`]) of a
    /// configuration answers as `collision_in_scope(.., Scope::arm_self(arm))` of this one.
    pub fn narrowed_to_arm_self(&self, arm: ArmId) -> CollisionChecker {
        CollisionChecker::new(Arc::new(self.scene().narrowed_to_arm_self(arm)))
    }
}

/// Bit l of the result: row l of `block` collides. `block` holds 1 to [`LANES`] configurations,
/// row-major, that the caller has checked (see [`CollisionChecker::check_joint_values`]). One
/// kernel call, then the f64 test of whatever the kernel left unsure in each row, so each bit
/// is what `in_collision` answers for its row.
pub fn check_block(checker: &CollisionChecker, data: &mut CheckerData, block: &[f64], mode: CheckMode) -> Mask {
    let n = checker.dof();
    let rows = block.len() / n;
    assert!((1..=LANES).contains(&rows) && block.len() == rows * n, "check_block takes 1 to {LANES} rows of {n} values, got {} values", block.len());
    // Lanes past the last row repeat it.
    let row = |l: usize| &block[l.min(rows - 1) * n..][..n];
    let model = checker.lane_model();
    for (j, lanes) in data.lanes.q.iter_mut().enumerate() {
        *lanes = Lanes(std::array::from_fn(|l| model.lane_value(j, row(l)[j])));
    }
    let verdict = model.check(&mut data.lanes, checker.held().lanes(), mode, false);
    let used: Mask = (1 << rows) - 1;
    let mut collides = verdict.definite & used;
    let mut open = (verdict.suspect | verdict.open) & used & !collides;
    while open != 0 {
        let l = open.trailing_zeros() as usize;
        open &= open - 1;
        if checker.settle(data, row(l), &verdict, l, mode) {
            collides |= 1 << l;
        }
    }
    collides
}
