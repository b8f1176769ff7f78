//! Motion sweeps and still arms. In a sweep, each lane stands for a stretch of a segment, and
//! every test is widened by the most the bodies move over it; an arm that holds one
//! configuration across checks (a sweep's arm that does not move, or both arms of a single
//! check) is placed once, and its tests against the world, the torso and itself are skipped
//! where an earlier check in the same workspace proved that configuration free of them.
//!
//! Both live behind one guard, [`StillArms`]: made by [`LaneModel::hold_still`] (a single check)
//! or [`LaneModel::sweep`] (a segment), it recalls what the workspace remembers, runs the checks,
//! remembers the arms it proved free when told so ([`StillArms::found_free`]), and on drop ends
//! the sweep and places and tests every arm again.

use super::{widened, ArmClear, LaneData, LaneModel, LaneObjects, LaneVerdict};
use crate::collision::contact::CheckMode;
use crate::model::ArmId;
use crate::vector::{Lanes, LANES};

/// What a workspace knows of one arm across checks.
#[derive(Clone, Debug, Default)]
pub(super) struct StillArm {
    /// The last configuration a check proved free of all but the other arm.
    pub(super) clear: Option<ArmClear>,
    /// Whether the arm's frames, bounds and boxes are still placed at `clear` (no check has
    /// moved it since).
    pub(super) placed_at_clear: bool,
    /// For the checks under way: the arm's frames, bounds and boxes are those of the last check
    /// (so it is not placed again).
    pub(super) keep_placed: bool,
    /// For the checks under way: its tests against the world, the torso and itself are known to
    /// pass (so they are skipped). Its pairs with the other arm and the held objects are always
    /// tested.
    pub(super) skip_own: bool,
}

/// Checks that hold arms still, in one workspace (see the module's documentation). `D` is the
/// workspace that holds the kernel's data (a [`LaneData`], or a checker's workspace around one),
/// lent to the caller between checks through [`StillArms::data`].
pub struct StillArms<'a, D: AsMut<LaneData>> {
    model: &'a LaneModel,
    objects: &'a LaneObjects,
    data: &'a mut D,
    still: [bool; 2],
    q_arms: [&'a [f64]; 2],
    mode: CheckMode,
}

impl AsMut<LaneData> for LaneData {
    fn as_mut(&mut self) -> &mut LaneData {
        self
    }
}

impl LaneModel {
    /// Checks of configuration `q` alone (every lane holds it): both arms are still.
    pub fn hold_still<'a, D: AsMut<LaneData>>(&'a self, objects: &'a LaneObjects, data: &'a mut D, q: &'a [f64], mode: CheckMode) -> StillArms<'a, D> {
        let [left, right] = self.layout.split(q);
        StillArms::recall(self, objects, data, [true; 2], [left, right], mode)
    }

    /// A sweep of the segment from `start` to `end`: until the guard is dropped, each check widens
    /// every test by the most the bodies move within `half_width` of the lanes' configurations,
    /// so that a free lane proves that whole stretch of the segment free. An arm whose joints are
    /// the same at both ends is still.
    pub fn sweep<'a, D: AsMut<LaneData>>(
        &'a self,
        objects: &'a LaneObjects,
        data: &'a mut D,
        start: &'a [f64],
        end: &'a [f64],
        mode: CheckMode,
    ) -> StillArms<'a, D> {
        self.begin_sweep(data.as_mut(), objects, start, end);
        let ([start_left, start_right], [end_left, end_right]) = (self.layout.split(start), self.layout.split(end));
        StillArms::recall(self, objects, data, [start_left == end_left, start_right == end_right], [start_left, start_right], mode)
    }

    fn begin_sweep(&self, data: &mut LaneData, objects: &LaneObjects, start: &[f64], end: &[f64]) {
        for ((rate, a), b) in data.sweep_rates.iter_mut().zip(start).zip(end) {
            // Rounded up, so that f32 never shrinks the motion.
            *rate = ((b - a).abs() * (1.0 + 1e-6)) as f32;
        }
        data.body_rates.iter_mut().for_each(|rate| *rate = Lanes::ZERO);
        for (levers, &rate) in self.joint_levers.iter().zip(&data.sweep_rates) {
            for (body_rate, lever) in data.body_rates.iter_mut().zip(levers) {
                *body_rate = lever.mul_add(Lanes::splat(rate), *body_rate);
            }
        }
        for arm in ArmId::BOTH {
            let rates = &data.sweep_rates[self.layout.range(arm)];
            data.object_rates[arm.index()] =
                objects[arm.index()].as_ref().map_or(0.0, |object| object.levers.iter().zip(rates).map(|(lever, rate)| lever * rate).sum());
        }
        data.sweeping = true;
    }

    fn end_sweep(&self, data: &mut LaneData) {
        data.sweeping = false;
        data.half_width = Lanes::ZERO;
        data.margin.iter_mut().for_each(|m| *m = Lanes::ZERO);
        data.object_margin = [Lanes::ZERO; 2];
    }

    /// In a motion sweep, how much the distance between moving bodies `a` and `b` can change
    /// within lane `lane`'s stretch (metres, rounded up). Bodies of one arm move relative to each
    /// other only by the joints between them, so their pair takes those joints' levers about the
    /// farther body alone: far less than both bodies' own widenings, which count the shoulder.
    pub fn pair_margin(&self, data: &LaneData, a: usize, b: usize, lane: usize) -> f64 {
        let (body_a, body_b) = (&self.bodies[a], &self.bodies[b]);
        if body_a.arm != body_b.arm {
            return data.body_margin(a, lane) + data.body_margin(b, lane);
        }
        let (near, far) = if body_a.joint <= body_b.joint { (body_a, b) } else { (body_b, a) };
        let offset = self.layout.range(ArmId::BOTH[near.arm]).start;
        let joints = offset + near.joint + 1..offset + self.bodies[far].joint + 1;
        let rate: f32 = joints.map(|k| self.joint_levers[k][far / LANES].0[far % LANES] * data.sweep_rates[k]).sum();
        widened(data.half_width.0[lane] * rate)
    }
}

impl<'a, D: AsMut<LaneData>> StillArms<'a, D> {
    /// For the checks to come, of arms that hold one configuration in every lane (`still[arm]`,
    /// its joints at `q_arms[arm]`): skips their own tests (world, torso, themselves) where an
    /// earlier check in this workspace proved that configuration free of them, in this model and
    /// `mode`, and their placement too where no check has moved them since.
    fn recall(model: &'a LaneModel, objects: &'a LaneObjects, data: &'a mut D, still: [bool; 2], q_arms: [&'a [f64]; 2], mode: CheckMode) -> Self {
        let lanes = data.as_mut();
        for (arm, state) in lanes.still.iter_mut().enumerate() {
            state.skip_own = still[arm]
                && state
                    .clear
                    .as_ref()
                    .is_some_and(|clear| clear.generation == model.generation && clear.exact == (mode == CheckMode::Exact) && clear.q == q_arms[arm]);
            state.keep_placed = state.skip_own && state.placed_at_clear;
        }
        StillArms { model, objects, data, still, q_arms, mode }
    }

    /// Checks the configurations in the kernel's `q` (see [`LaneModel::check`]); after it, the
    /// still arms keep their placement for the checks that follow.
    pub fn check(&mut self, stop_at_first: bool) -> LaneVerdict {
        let lanes = self.data.as_mut();
        let verdict = self.model.check(lanes, self.objects, self.mode, stop_at_first);
        for (state, still) in lanes.still.iter_mut().zip(self.still) {
            state.keep_placed = still;
        }
        verdict
    }

    /// The workspace, between checks (to load the lanes' configurations, or to settle a lane).
    pub fn data(&mut self) -> &mut D {
        self.data
    }

    /// Whether arm `arm` holds one configuration across these checks.
    pub fn is_still(&self, arm: ArmId) -> bool {
        self.still[arm.index()]
    }

    /// Ends the checks, all of whose configurations were found free: remembers each still arm as
    /// free of all but the other arm at its configuration (the last check placed it there, or
    /// kept it there).
    pub fn found_free(self) {
        let lanes = self.data.as_mut();
        for (arm, state) in lanes.still.iter_mut().enumerate().filter(|&(arm, _)| self.still[arm]) {
            let clear = state.clear.get_or_insert_with(|| ArmClear { generation: 0, exact: false, q: Vec::new() });
            clear.generation = self.model.generation;
            clear.exact = self.mode == CheckMode::Exact;
            clear.q.clear();
            clear.q.extend_from_slice(self.q_arms[arm]);
            state.placed_at_clear = true;
        }
    }
}

impl<D: AsMut<LaneData>> Drop for StillArms<'_, D> {
    /// Ends the sweep, if one is under way: every arm is placed and tested again.
    fn drop(&mut self) {
        let lanes = self.data.as_mut();
        if lanes.sweeping {
            self.model.end_sweep(lanes);
        }
        for state in &mut lanes.still {
            state.keep_placed = false;
            state.skip_own = false;
        }
    }
}
