//! Queries through the kernel: single configurations, batches, and motion segments checked at a
//! bounded joint step (or continuously), settled in f64 where the kernel is unsure.

use rayon::prelude::*;

use super::checker::{CheckerData, CollisionChecker, Scope};
use super::clearance::Stretch;
use super::contact::CheckMode;
use super::lanes::StillArms;
use super::scoped::check_block;
use crate::model::ArmId;
use crate::parallel::{pool, Threads};
use crate::vector::{Lanes, LANES};
use crate::{Error, Result};

fn rows(checker: &CollisionChecker, values: &[f64], field: &str) -> Result<usize> {
    let n = checker.dof();
    if !values.len().is_multiple_of(n) {
        return Err(Error::shape(field, format!("(N, {n}) values"), format!("{} values", values.len())));
    }
    if let Some((i, problem)) = checker.scene().bad_joint_value(values, 0) {
        return Err(Error::invalid(format!("{field}[{}, {}]", i / n, i % n), problem));
    }
    Ok(values.len() / n)
}

/// Calls `f(workspace, scratch state, first row, slots)` for chunks of `out`, one workspace per task.
fn run<F>(threads: Threads, out: &mut [bool], checker: &CollisionChecker, f: F)
where
    F: Fn(&mut CheckerData, &mut Vec<f64>, usize, &mut [bool]) + Sync + Send,
{
    let chunk = 4 * LANES;
    let body = |out: &mut [bool]| {
        out.par_chunks_mut(chunk)
            .enumerate()
            .for_each_init(|| (checker.data(), Vec::with_capacity(checker.dof())), |(data, state), (c, slots)| f(data, state, c * chunk, slots))
    };
    match threads {
        Threads::Count(1) => {
            let (mut data, mut state) = (checker.data(), Vec::with_capacity(checker.dof()));
            for (c, slots) in out.chunks_mut(chunk).enumerate() {
                f(&mut data, &mut state, c * chunk, slots);
            }
        }
        Threads::All => body(out),
        Threads::Count(n) => pool(n).install(|| body(out)),
    }
}

impl CollisionChecker {
    /// Whether `q` collides (the caller checks `q`): the batch kernel with every lane holding
    /// `q`, and the f64 checker only where the kernel's hit needs settling. An arm at the
    /// configuration of this workspace's last free check of it (collision-free IK holds the other
    /// arm still over many checks) is neither placed nor tested against the world, the torso and
    /// itself again (see [`StillArms`]).
    pub fn in_collision(&self, data: &mut CheckerData, q: &[f64], mode: CheckMode) -> bool {
        let model = self.lane_model();
        for (j, (lanes, &value)) in data.lanes.q.iter_mut().zip(q).enumerate() {
            *lanes = Lanes::splat(model.lane_value(j, value));
        }
        let mut still = model.hold_still(self.held().lanes(), data, q, mode);
        let verdict = still.check(true);
        let collides = verdict.definite != 0 || (verdict.suspect | verdict.open != 0 && self.settle(still.data(), q, &verdict, 0, mode));
        if !collides {
            still.found_free();
        }
        collides
    }

    /// Whether `arm` at `q_arm` hits itself or the torso, the other arm (at home) and the world
    /// ignored: the samples the reachability map leaves out, one at a time.
    pub fn arm_self_collision(&self, data: &mut CheckerData, arm: ArmId, q_arm: &[f64], mode: CheckMode) -> Result<bool> {
        let layout = self.scene().layout();
        if q_arm.len() != layout.arm_dof(arm) {
            return Err(Error::shape("q", format!("({},)", layout.arm_dof(arm)), format!("({},)", q_arm.len())));
        }
        self.scene().check_joint_values("q", q_arm, layout.range(arm).start)?;
        let robot = self.robot();
        let mut q = layout.join(&robot.arms[0].home, &robot.arms[1].home);
        layout.set_arm(&mut q, arm, q_arm);
        Ok(self.collision_in_scope(data, &q, mode, Scope::arm_self(arm)).is_some())
    }
}

/// `out[i]` = configuration row i is in collision.
pub fn check_batch(checker: &CollisionChecker, configurations: &[f64], mode: CheckMode, threads: Threads, out: &mut [bool]) -> Result<()> {
    let count = rows(checker, configurations, "configurations")?;
    if out.len() != count {
        return Err(Error::shape("out", format!("{count} flags"), out.len().to_string()));
    }
    let n = checker.dof();
    run(threads, out, checker, |data, _, first, slots| {
        for (b, block) in slots.chunks_mut(LANES).enumerate() {
            let start = first + b * LANES;
            let hits = check_block(checker, data, &configurations[start * n..(start + block.len()) * n], mode);
            for (l, slot) in block.iter_mut().enumerate() {
                *slot = hits >> l & 1 == 1;
            }
        }
    });
    Ok(())
}

/// Stretches of a segment this long (in states) or shorter are checked state by state when a
/// sweep over them cannot be certified; longer ones are split.
const SWEEP_SINGLES: usize = 3;

/// The most states a continuous check divides a segment into (a segment whose bodies move
/// farther than this many depth tolerances is refused).
const MAX_CONTINUOUS_STATES: f64 = (1u64 << 40) as f64;

/// How a motion segment is checked.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotionCheck {
    pub mode: CheckMode,
    /// States every `max_step` radians (or metres) of the largest joint motion.
    pub max_step: f64,
    /// `Some(depth_tolerance)`: continuous. The whole segment between the states is proven
    /// free too, down to contacts shallower than `depth_tolerance` metres (see [`check_motion`]).
    pub continuous: Option<f64>,
}

impl MotionCheck {
    /// States every `max_step`, as VAMP and OMPL check motions.
    pub fn discrete(max_step: f64, mode: CheckMode) -> Self {
        Self { mode, max_step, continuous: None }
    }

    /// Every configuration of the segment, down to contacts shallower than `depth_tolerance` (m).
    pub fn continuous(max_step: f64, mode: CheckMode, depth_tolerance: f64) -> Self {
        Self { mode, max_step, continuous: Some(depth_tolerance) }
    }

    /// The default depth tolerance of continuous checks: 10 µm.
    pub const DEPTH_TOLERANCE: f64 = 1e-5;

    /// An error naming `max_step` or `depth_tolerance` where one is not a positive number.
    pub fn validate(&self) -> Result<()> {
        if !(self.max_step.is_finite() && self.max_step > 0.0) {
            return Err(Error::invalid("max_step", format!("must be positive, got {}", self.max_step)));
        }
        match self.continuous {
            Some(tolerance) if !(tolerance.is_finite() && tolerance > 0.0) => {
                Err(Error::invalid("depth_tolerance", format!("must be a positive distance in metres, got {tolerance}")))
            }
            _ => Ok(()),
        }
    }
}

/// Whether the segment from `start` to `end` collides. Returns (states checked, collides).
///
/// **Discrete** (`motion.continuous` is `None`): whether any of the interpolated states
/// `start + (end − start)·k/steps`, k = 0..=steps, collides, with `steps` set by `max_step` on
/// the largest joint motion.
///
/// The states are certified in stretches (conservative advancement): a lane holds a stretch's
/// middle state with every test widened by the most the bodies move within the stretch (a
/// Lipschitz bound from each joint's lever arm, as the clearance tables use), so a free lane
/// proves every state of the stretch free. The first block splits the whole segment over the
/// lanes, so a collision anywhere tends to show at once; stretches that are not certified are
/// split (into as many pieces as fill the next block, at least halves), down to single states,
/// which are checked exactly as `in_collision` checks them. A stretch with a deep hit has its
/// middle state checked first, on its own: a colliding segment ends after a few blocks. The
/// verdict is therefore the same as checking every state, and most states cost a fraction of a
/// check.
///
/// **Continuous** (`Some(depth_tolerance)`): the states are as many as make no body or held
/// object move more than `depth_tolerance` from one to the next (at least those of `max_step`),
/// and each stretch stands for the whole interval of the segment around its states, half a
/// state beyond its ends, so the stretches cover the segment without gaps. A stretch the kernel
/// does not certify is first measured in f64: where every pair the kernel left open is farther
/// apart, exactly, than its two parts move over the stretch, the stretch is free; where one
/// touches at the stretch's middle, the segment collides. Single states are then checked as
/// `in_collision` checks them; a free one is taken as free over its interval, in which nothing
/// moves more than half the tolerance, so a contact missed there is shallower than
/// `depth_tolerance`. In fast mode, the states of `max_step` are checked in fast mode and the
/// segment between them in exact mode: fast mode's spheres, widened by the motion, would leave
/// every stretch near a contact to be checked state by state, and its point checks flag what
/// exact ones flag, or more.
pub fn check_motion(
    checker: &CollisionChecker,
    data: &mut CheckerData,
    start: &[f64],
    end: &[f64],
    motion: &MotionCheck,
    scratch: &mut Vec<f64>,
) -> (usize, bool) {
    if let (Some(_), CheckMode::Fast) = (motion.continuous, motion.mode) {
        // Fast at the states, exact between them.
        let (states, hit) = check_motion(checker, data, start, end, &MotionCheck::discrete(motion.max_step, CheckMode::Fast), scratch);
        if hit {
            return (states, true);
        }
        return check_motion(checker, data, start, end, &MotionCheck { mode: CheckMode::Exact, ..*motion }, scratch);
    }
    // An arm that does not move is placed once, and checked against all but the other arm once
    // for as long as consecutive segments leave it at the same configuration (the paper's
    // transit and transfer paths move one arm at a time).
    let mut sweep = checker.lane_model().sweep(checker.held().lanes(), data, start, end, motion.mode);
    let result = sweep_motion(checker, &mut sweep, start, end, motion, scratch);
    if !result.1 {
        sweep.found_free();
    }
    result
}

fn sweep_motion(
    checker: &CollisionChecker,
    sweep: &mut StillArms<'_, CheckerData>,
    start: &[f64],
    end: &[f64],
    motion: &MotionCheck,
    scratch: &mut Vec<f64>,
) -> (usize, bool) {
    let data = sweep.data();
    let mode = motion.mode;
    // A plain comparison, not `f64::max`: the values are finite, and the NaN handling of `max`
    // made a serial chain that cost a sixth of this function.
    let span = start.iter().zip(end).map(|(a, b)| (b - a).abs()).fold(0.0, |largest, d| if d > largest { d } else { largest });
    let mut steps = (span / motion.max_step).ceil().max(1.0) as usize;
    // In continuous checks a stretch (first, last) stands for states first − ½ to last + ½.
    let mut cover = 0;
    if let Some(tolerance) = motion.continuous {
        // Fast mode's continuous checks come here in exact mode (see `check_motion`), whose
        // kernel lists every hit for the f64 measurement and proves none definite.
        debug_assert_eq!(mode, CheckMode::Exact);
        steps = steps.max((data.lanes.sweep_reach() / tolerance).ceil().min(MAX_CONTINUOUS_STATES) as usize);
        cover = 1;
    }
    let states = steps + 1;
    let model = checker.lane_model();
    scratch.resize(start.len(), 0.0);
    // Stretches of states (first, last), oldest first.
    let mut queue = std::mem::take(&mut data.stretches);
    queue.clear();
    let parts = states.min(LANES);
    // In f64, exact here (a quotient is never within rounding of the next integer), because an
    // integer division per stretch cost more than the rest of this setup.
    let share = states as f64 / parts as f64;
    let boundary = |i: usize| (i as f64 * share).floor() as usize;
    queue.extend((0..parts).map(|i| (boundary(i), boundary(i + 1) - 1)));
    let mut head = 0;
    let mut checked = 0;
    let collides = 'search: loop {
        if head == queue.len() {
            break false;
        }
        let block = head..(head + LANES).min(queue.len());
        head = block.end;
        let stretches: [(usize, usize); LANES] = std::array::from_fn(|l| queue[(block.start + l).min(block.end - 1)]);
        let stretch = |l: usize| stretches[l];
        let singles = (0..LANES).all(|l| stretch(l).0 == stretch(l).1);
        // Middle and half-width of each lane's stretch, as fractions of the segment.
        // Divided, not multiplied by an inverse, so that a single state is exactly state k/steps.
        let middles: [f64; LANES] = std::array::from_fn(|l| (stretch(l).0 + stretch(l).1) as f64 / (2 * steps) as f64);
        let middle = |l: usize| middles[l];
        let per_state = 1.0 / (2 * steps) as f64;
        let data = sweep.data();
        data.lanes.half_width = Lanes(std::array::from_fn(|l| ((stretch(l).1 - stretch(l).0 + cover) as f64 * per_state * (1.0 + 1e-6)) as f32));
        for (j, lanes) in data.lanes.q.iter_mut().enumerate() {
            let (a, d) = (start[j], end[j] - start[j]);
            *lanes = model.lane_values(j, &middles.map(|t| a + d * t));
        }
        let verdict = sweep.check(singles);
        let data = sweep.data();
        let lanes = block.len();
        let single = (0..lanes).filter(|&l| stretch(l).0 == stretch(l).1).fold(0u32, |mask, l| mask | 1 << l);
        if verdict.definite & single != 0 {
            checked += (verdict.definite & single).trailing_zeros() as usize + 1;
            break true;
        }
        let mut open = verdict.definite | verdict.suspect | verdict.open;
        let mut settle = open & single;
        while settle != 0 {
            let l = settle.trailing_zeros() as usize;
            settle &= settle - 1;
            let t = middle(l);
            for ((q, a), e) in scratch.iter_mut().zip(start).zip(end) {
                *q = a + (e - a) * t;
            }
            // A continuous single that its interval's widening certifies is free; one that it
            // does not is checked at its state, as `in_collision` checks it.
            let measured = if cover == 1 { checker.stretch_clearance(data, scratch, &verdict, l) } else { Stretch::Open };
            let collides = match measured {
                Stretch::Free => false,
                Stretch::Contact => true,
                Stretch::Open => checker.settle(data, scratch, &verdict, l, mode),
            };
            if collides {
                checked += 1;
                break 'search true;
            }
        }
        if cover == 1 {
            let mut certify = open & !single;
            while certify != 0 {
                let l = certify.trailing_zeros() as usize;
                certify &= certify - 1;
                let t = middle(l);
                for ((q, a), e) in scratch.iter_mut().zip(start).zip(end) {
                    *q = a + (e - a) * t;
                }
                match checker.stretch_clearance(data, scratch, &verdict, l) {
                    Stretch::Free => open &= !(1 << l),
                    Stretch::Contact => {
                        checked += 1;
                        break 'search true;
                    }
                    Stretch::Open => {}
                }
            }
        }
        // Stretches not certified are split, into as many pieces as fill the lanes the next block
        // would leave empty (at least halves); the pieces of those with a definite hit, where the
        // collision most likely is, go first.
        let failed = (0..lanes).filter(|&l| open >> l & 1 == 1 && stretch(l).0 != stretch(l).1).count();
        let spare = LANES.saturating_sub(queue.len() - head);
        let pieces = spare.checked_div(failed).map_or(0, |per| per.max(2));
        let mut first_pieces = std::mem::take(&mut data.stretch_pieces);
        first_pieces.clear();
        for l in 0..lanes {
            let (first, last) = stretch(l);
            if open >> l & 1 == 0 || first == last {
                checked += last - first + 1;
                continue;
            }
            let length = last - first + 1;
            let count = if length <= SWEEP_SINGLES { length } else { pieces.min(length) };
            if verdict.definite >> l & 1 == 1 {
                // The middle state itself comes first, unwidened: a deep hit there is likely a
                // collision, and then the search ends one block later. (Continuous checks measure
                // every open stretch's middle in f64 instead, which finds such a contact at once.)
                let middle = (first + last) / 2;
                first_pieces.push((middle, middle));
                let side = count.div_ceil(2);
                split_stretch(first, middle, side, &mut first_pieces);
                split_stretch(middle + 1, last + 1, side, &mut first_pieces);
            } else {
                split_stretch(first, last + 1, count, &mut queue);
            }
        }
        queue.splice(head..head, first_pieces.drain(..));
        data.stretch_pieces = first_pieces;
    };
    sweep.data().stretches = queue;
    (checked.min(states), collides)
}

/// Splits the states `first..end` into `count` stretches as even as can be (fewer if there are
/// fewer states), appended to `out`.
fn split_stretch(first: usize, end: usize, count: usize, out: &mut Vec<(usize, usize)>) {
    let length = end.saturating_sub(first);
    let count = count.min(length);
    out.extend((0..count).map(|i| (first + i * length / count, first + (i + 1) * length / count - 1)));
}

/// Checks the arguments of [`check_motions`] and [`check_motions_in`].
fn validate_motions(checker: &CollisionChecker, starts: &[f64], ends: &[f64], motion: &MotionCheck, out: &[bool]) -> Result<()> {
    let count = rows(checker, starts, "starts")?;
    if rows(checker, ends, "ends")? != count {
        return Err(Error::shape("ends", format!("{count} rows like starts"), (ends.len() / checker.dof()).to_string()));
    }
    motion.validate()?;
    if out.len() != count {
        return Err(Error::shape("out", format!("{count} flags"), out.len().to_string()));
    }
    Ok(())
}

/// `out[i]` = the segment from `starts` row i to `ends` row i collides somewhere, checked as
/// `motion` says (see [`check_motion`]). Returns the states checked (fewer than the segments
/// hold when early exits cut a colliding segment short).
pub fn check_motions(checker: &CollisionChecker, starts: &[f64], ends: &[f64], motion: &MotionCheck, threads: Threads, out: &mut [bool]) -> Result<usize> {
    validate_motions(checker, starts, ends, motion, out)?;
    let states = std::sync::atomic::AtomicUsize::new(0);
    run(threads, out, checker, |data, state, first, slots| {
        states.fetch_add(
            motions_into(checker, data, state, &starts[first * checker.dof()..], &ends[first * checker.dof()..], motion, slots),
            std::sync::atomic::Ordering::Relaxed,
        );
    });
    Ok(states.into_inner())
}

/// As [`check_motions`], on one thread with the caller's workspace (`scratch` holds an
/// interpolated state), which then keeps what the checks proved about still arms: for small
/// batches, where making a workspace costs more than the checks.
pub fn check_motions_in(
    checker: &CollisionChecker,
    data: &mut CheckerData,
    scratch: &mut Vec<f64>,
    starts: &[f64],
    ends: &[f64],
    motion: &MotionCheck,
    out: &mut [bool],
) -> Result<usize> {
    validate_motions(checker, starts, ends, motion, out)?;
    Ok(motions_into(checker, data, scratch, starts, ends, motion, out))
}

/// Checks the first `out.len()` segments of `starts` and `ends` (validated) in turn; returns the
/// states checked.
fn motions_into(
    checker: &CollisionChecker,
    data: &mut CheckerData,
    scratch: &mut Vec<f64>,
    starts: &[f64],
    ends: &[f64],
    motion: &MotionCheck,
    out: &mut [bool],
) -> usize {
    let n = checker.dof();
    let mut states = 0;
    for (i, slot) in out.iter_mut().enumerate() {
        let (checked, hit) = check_motion(checker, data, &starts[i * n..(i + 1) * n], &ends[i * n..(i + 1) * n], motion, scratch);
        states += checked;
        *slot = hit;
    }
    states
}
