//! Time-optimal path following with bounded joint velocity and acceleration (Kunz & Stilman 2012,
//! "Time-Optimal Trajectory Generation for Path Following with Bounded Acceleration and Velocity").
//!
//! Along a [`BlendedPath`] `q(s)`, every joint's limits bound the path speed `ṡ` and acceleration
//! `s̈`: `|q'_j ṡ| ≤ v_j` and `|q'_j s̈ + q''_j ṡ²| ≤ a_j`. The time-optimal profile in the phase
//! plane accelerates as hard as it can, and brakes as hard as it can, switching between the two at
//! the switching points of the limit curve. This implementation works in the plane of `(s, u = ṡ²)`:
//! there a constant `s̈` is a straight line (`du/ds = 2 s̈`) and each joint's acceleration bounds are
//! affine in `u`, so a profile is piecewise linear, the intersection of a forward and a backward
//! profile is exact, and a whole line segment (where the bounds are constant) takes one step.
//! On arcs the profile is integrated in steps of `path_step` along the path; each step takes the
//! tighter of the bounds at its two ends. See docs/trajectory.md.

use super::path::{BlendedPath, SegmentShape};
use super::timed::TimedTrajectory;
use crate::error::{Error, Result};

/// Settings of [`time_parameterize`]. The defaults are the ones docs/trajectory.md measures.
#[derive(Clone, Debug, PartialEq)]
pub struct TimeOptimalSettings {
    /// Largest distance (Euclidean, in joint space) of the path from an interior waypoint, where
    /// the path is rounded by a circular blend. 0 blends nothing: the trajectory stops at every corner.
    /// Default 0.05.
    pub max_deviation: f64,
    /// Integration step along the path on blends (path length units). Default 1e-3; steps are
    /// further kept under 0.01 rad of turn on small blends.
    pub path_step: f64,
}

impl Default for TimeOptimalSettings {
    fn default() -> Self {
        Self { max_deviation: 0.05, path_step: 1e-3 }
    }
}

/// Smallest accepted `path_step`: smaller steps buy no accuracy, only time.
pub const MIN_PATH_STEP: f64 = 1e-6;
/// Relative rounding allowed where a step's admissible squared speeds are one value.
const ROUNDING: f64 = 1e-12;
/// Blends are integrated in steps of at most this turn (rad), whatever `path_step` is.
const MAX_STEP_TURN: f64 = 0.01;
/// ... and in at most this many steps.
const MAX_STEPS_PER_ARC: f64 = 10_000.0;

impl TimeOptimalSettings {
    pub fn validate(&self) -> Result<()> {
        if !(self.max_deviation.is_finite() && self.max_deviation >= 0.0) {
            return Err(Error::invalid("max_deviation", format!("must be finite and >= 0, got {}", self.max_deviation)));
        }
        if !(self.path_step.is_finite() && (MIN_PATH_STEP..=1.0).contains(&self.path_step)) {
            return Err(Error::invalid("path_step", format!("must be within [{MIN_PATH_STEP:e}, 1], got {}", self.path_step)));
        }
        Ok(())
    }
}

/// Per-joint velocity and acceleration limits (symmetric: |q̇_j| ≤ velocity[j], |q̈_j| ≤ acceleration[j]).
#[derive(Clone, Debug, PartialEq)]
pub struct JointLimits {
    velocity: Vec<f64>,
    acceleration: Vec<f64>,
}

impl JointLimits {
    pub fn new(velocity: Vec<f64>, acceleration: Vec<f64>) -> Result<Self> {
        if velocity.is_empty() {
            return Err(Error::invalid("velocity_limits", "must name at least one joint, got none"));
        }
        if acceleration.len() != velocity.len() {
            return Err(Error::shape(
                "acceleration_limits",
                format!("{} values (one per joint, as velocity_limits)", velocity.len()),
                acceleration.len().to_string(),
            ));
        }
        for (field, values) in [("velocity_limits", &velocity), ("acceleration_limits", &acceleration)] {
            if let Some(j) = values.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
                return Err(Error::invalid(format!("{field}[{j}]"), format!("must be positive and finite, got {}", values[j])));
            }
        }
        Ok(Self { velocity, acceleration })
    }

    pub fn joints(&self) -> usize {
        self.velocity.len()
    }

    pub fn velocity(&self) -> &[f64] {
        &self.velocity
    }

    pub fn acceleration(&self) -> &[f64] {
        &self.acceleration
    }
}

/// The time-optimal trajectory through `waypoints` (row-major, `limits.joints()` values each):
/// it starts and ends at rest, passes within `settings.max_deviation` of every interior waypoint,
/// and keeps every joint within its limits.
pub fn time_parameterize(waypoints: &[f64], limits: &JointLimits, settings: &TimeOptimalSettings) -> Result<TimedTrajectory> {
    settings.validate()?;
    let n = limits.joints();
    if !waypoints.len().is_multiple_of(n) || waypoints.is_empty() {
        return Err(Error::shape(
            "waypoints",
            format!("(N >= 1, {n}) values, one row per waypoint of the {n} joints of the limits"),
            format!("{} values", waypoints.len()),
        ));
    }
    let path = BlendedPath::new(waypoints, n, settings.max_deviation)?;
    time_parameterize_path(path, limits, settings)
}

/// The time-optimal trajectory along an already built `path`.
pub fn time_parameterize_path(path: BlendedPath, limits: &JointLimits, settings: &TimeOptimalSettings) -> Result<TimedTrajectory> {
    settings.validate()?;
    if path.joints() != limits.joints() {
        return Err(Error::shape("limits", format!("{} joints (the path's)", path.joints()), limits.joints().to_string()));
    }
    let mut plane = PhasePlane::new(&path, limits, settings.path_step);
    let mut profile = vec![Knot { s: 0.0, u: 0.0 }];
    for pair in path.rests().windows(2) {
        plane.solve_interval(&mut profile, pair[0], pair[1]);
    }
    Ok(TimedTrajectory::from_phase_profile(path, profile.iter().map(|k| (k.s, k.u))))
}

/// A point of the phase plane: path position and squared path speed.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Knot {
    s: f64,
    u: f64,
}

/// The range of path accelerations `s̈` that every joint allows at one `(s, u)`; empty (`lo > hi`)
/// above the acceleration limit curve.
#[derive(Clone, Copy, Debug)]
struct Range {
    lo: f64,
    hi: f64,
}

impl Range {
    fn feasible(&self) -> bool {
        self.lo <= self.hi
    }

    /// Empty by no more than rounding.
    fn nearly_feasible(&self) -> bool {
        self.lo - self.hi <= 1e-9 * (1.0 + self.lo.abs() + self.hi.abs())
    }

    fn middle(&self) -> f64 {
        0.5 * (self.lo + self.hi)
    }
}

/// Which limit curve is the lower at a path position.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Active {
    /// The velocity limit curve, with `g` = its slope − 2 s̈_min there: a profile can follow the
    /// curve while `g ≥ 0`.
    Velocity { g: f64 },
    /// The acceleration limit curve.
    Acceleration,
}

/// A switching point and how the profile leaves it.
#[derive(Clone, Copy, Debug)]
struct Switch {
    at: Knot,
    /// At a corner of an arc's acceleration limit curve (a joint's velocity crosses zero) the
    /// profile passes with s̈ = 0 (docs/trajectory.md).
    level: bool,
}

enum Forward {
    /// The profile reached the end of the interval.
    End,
    /// The next step would cross the limit curve; the profile ends at its last admissible knot.
    Hit,
}

/// The workspace of one parameterisation: the path, the limits and scratch buffers reused by every step.
struct PhasePlane<'a> {
    path: &'a BlendedPath,
    velocity: &'a [f64],
    acceleration: &'a [f64],
    step: f64,
    tangent: Vec<f64>,
    curvature: Vec<f64>,
    /// The backward profile being integrated, from its start (largest s) down.
    backward: Vec<Knot>,
    turning: Vec<f64>,
}

impl<'a> PhasePlane<'a> {
    fn new(path: &'a BlendedPath, limits: &'a JointLimits, step: f64) -> Self {
        let n = path.joints();
        Self {
            path,
            velocity: limits.velocity(),
            acceleration: limits.acceleration(),
            step,
            tangent: vec![0.0; n],
            curvature: vec![0.0; n],
            backward: Vec::new(),
            turning: Vec::new(),
        }
    }

    /// The time-optimal profile from rest at `start` to rest at `end`, appended to `profile`
    /// (whose last knot is `(start, 0)`).
    fn solve_interval(&mut self, profile: &mut Vec<Knot>, start: f64, end: f64) {
        let base = profile.len() - 1;
        let mut after = f64::NEG_INFINITY;
        let (mut level, mut from_switch) = (false, false);
        loop {
            match self.forward(profile, end, level, from_switch) {
                Forward::End => break,
                Forward::Hit => {
                    let from = profile[profile.len() - 1].s;
                    match self.next_switch(from.max(start), after, end) {
                        Some(switch) => {
                            let spliced = self.backward(profile, base, switch.at, switch.level);
                            after = switch.at.s;
                            level = spliced && switch.level;
                            from_switch = spliced;
                        }
                        None => break,
                    }
                }
            }
        }
        self.backward(profile, base, Knot { s: end, u: 0.0 }, false);
    }

    fn load(&mut self, segment: usize, s: f64) {
        self.path.derivatives(segment, s, &mut self.tangent, &mut self.curvature);
    }

    /// The admissible s̈ at squared speed `u`, at the loaded position.
    fn range(&self, u: f64) -> Range {
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        for j in 0..self.tangent.len() {
            let (d, dd, a) = (self.tangent[j], self.curvature[j], self.acceleration[j]);
            if d != 0.0 {
                // |d s̈ + dd u| ≤ a  ⇔  s̈ ∈ [(-a - dd u)/d, (a - dd u)/d] (swapped for d < 0).
                let centre = -dd * u / d;
                let half = a / d.abs();
                lo = lo.max(centre - half);
                hi = hi.min(centre + half);
            } else if dd.abs() * u > a {
                return Range { lo: f64::INFINITY, hi: f64::NEG_INFINITY };
            }
        }
        Range { lo, hi }
    }

    /// The velocity limit curve at the loaded position, and its slope du/ds.
    fn velocity_limit(&self) -> (f64, f64) {
        let (mut limit, mut slope) = (f64::INFINITY, 0.0);
        for j in 0..self.tangent.len() {
            let d = self.tangent[j];
            if d != 0.0 {
                let u = (self.velocity[j] / d).powi(2);
                if u < limit {
                    limit = u;
                    slope = -2.0 * self.velocity[j].powi(2) * self.curvature[j] / (d * d * d);
                }
            }
        }
        (limit, slope)
    }

    /// The acceleration limit curve at the loaded position: the largest `u` with a non-empty range.
    fn acceleration_limit(&self) -> f64 {
        let n = self.tangent.len();
        let mut limit = f64::INFINITY;
        for i in 0..n {
            let (di, ddi) = (self.tangent[i], self.curvature[i]);
            if di == 0.0 {
                if ddi != 0.0 {
                    limit = limit.min(self.acceleration[i] / ddi.abs());
                }
                continue;
            }
            let (half_i, rate_i) = (self.acceleration[i] / di.abs(), ddi / di);
            for j in i + 1..n {
                let dj = self.tangent[j];
                if dj == 0.0 {
                    continue;
                }
                // Joints i and j's ranges of s̈ stop overlapping where their centres, which move
                // apart as -u·q''/q', are as far apart as their half-widths add up to.
                let apart = (rate_i - self.curvature[j] / dj).abs();
                if apart > 0.0 {
                    limit = limit.min((half_i + self.acceleration[j] / dj.abs()) / apart);
                }
            }
        }
        limit
    }

    /// Which limit curve is active at the loaded position.
    fn active(&self) -> (Active, f64) {
        let (uv, slope) = self.velocity_limit();
        let range = self.range(uv);
        if range.feasible() {
            (Active::Velocity { g: slope - 2.0 * range.lo }, uv)
        } else {
            (Active::Acceleration, uv)
        }
    }

    /// The s̈ a step may take at its first knot, with range `r0` there: 0 leaving a corner
    /// switching point; on the acceleration limit curve, where the range is one value that
    /// rounding may leave slightly empty, that value.
    fn start_range(&self, r0: Range, level: bool) -> Range {
        if level {
            Range { lo: 0.0, hi: 0.0 }
        } else if r0.feasible() {
            r0
        } else {
            Range { lo: r0.middle(), hi: r0.middle() }
        }
    }

    /// The squared speeds `u1` at the loaded position that a constant s̈ from `u0` over a step of
    /// length `h` (forward, or backward) reaches with s̈ admissible at the loaded position. Each
    /// joint's bound `|q' s̈ + q'' u1| ≤ a` with `s̈ = ±(u1 - u0) / 2h` is an interval of `u1`.
    fn reachable(&self, u0: f64, h: f64, forward: bool) -> Range {
        let (mut lo, mut hi) = (0.0f64, f64::INFINITY);
        let sign = if forward { 1.0 } else { -1.0 };
        for j in 0..self.tangent.len() {
            let (d, dd, a) = (self.tangent[j], self.curvature[j], self.acceleration[j]);
            if d == 0.0 {
                if dd != 0.0 {
                    hi = hi.min(a / dd.abs());
                }
                continue;
            }
            // u1 (1 ± 2h q''/q') ∈ [u0 - 2h a/|q'|, u0 + 2h a/|q'|].
            let factor = 1.0 + sign * 2.0 * h * dd / d;
            let (low, high) = (u0 - 2.0 * h * a / d.abs(), u0 + 2.0 * h * a / d.abs());
            if factor > 0.0 {
                lo = lo.max(low / factor);
                hi = hi.min(high / factor);
            } else if factor < 0.0 {
                lo = lo.max(high / factor);
                hi = hi.min(low / factor);
            } else if low > 0.0 {
                return Range { lo: 1.0, hi: 0.0 };
            }
        }
        Range { lo, hi }
    }

    /// The step on segment `segment`, given as the segment's remaining length when it is a line.
    fn arc_step(&self, segment: usize) -> Option<f64> {
        let seg = &self.path.segments()[segment];
        match seg.shape {
            SegmentShape::Line => None,
            SegmentShape::Arc { radius, .. } => Some(self.step.min(radius * MAX_STEP_TURN).max(seg.length / MAX_STEPS_PER_ARC)),
        }
    }

    /// The next position after `s` on a grid of `step`, snapped to `end` when within a tiny step of it.
    fn next_position(s: f64, step: f64, end: f64) -> f64 {
        if end - s <= step * 1.000_001 {
            end
        } else {
            s + step
        }
    }

    /// Integrates the fastest profile forward from its last knot until `end` or the limit curve.
    /// `level`: the first step keeps s̈ = 0 (leaving a corner switching point).
    fn forward(&mut self, profile: &mut Vec<Knot>, end: f64, mut level: bool, mut from_switch: bool) -> Forward {
        let origin = from_switch.then(|| profile[profile.len() - 1].s);
        loop {
            let k = profile[profile.len() - 1];
            if k.s >= end {
                return Forward::End;
            }
            let segment = self.path.segment_at(k.s);
            let seg_end = self.path.segments()[segment].end().min(end);
            let first_level = std::mem::take(&mut level);
            let leaving = std::mem::take(&mut from_switch);
            match self.arc_step(segment) {
                None => {
                    // A line: constant bounds, so accelerate to the velocity limit, then cruise.
                    self.load(segment, k.s);
                    let (uv, _) = self.velocity_limit();
                    let hi = if first_level { 0.0 } else { self.range(0.0).hi };
                    let u = k.u.min(uv);
                    let reach = if hi > 0.0 { k.s + (uv - u) / (2.0 * hi) } else { f64::INFINITY };
                    if reach >= seg_end {
                        profile.push(Knot { s: seg_end, u: (u + 2.0 * hi * (seg_end - k.s)).min(uv) });
                    } else {
                        if reach > k.s {
                            profile.push(Knot { s: reach, u: uv });
                        }
                        profile.push(Knot { s: seg_end, u: uv });
                    }
                }
                Some(step) => {
                    let step = origin.map_or(step, |o| grown_step(step, k.s - o));
                    let s1 = Self::next_position(k.s, step, seg_end);
                    let h = s1 - k.s;
                    self.load(segment, k.s);
                    let r0 = self.range(k.u);
                    if !r0.feasible() && !first_level && !r0.nearly_feasible() {
                        return Forward::Hit;
                    }
                    let start = self.start_range(r0, first_level);
                    self.load(segment, s1);
                    let (uv, _) = self.velocity_limit();
                    // The squared speeds at s1 that a constant s̈ admissible at both ends reaches.
                    let end_range = self.reachable(k.u, h, true);
                    let lo = end_range.lo.max(k.u + 2.0 * h * start.lo).max(0.0);
                    let hi = end_range.hi.min(k.u + 2.0 * h * start.hi);
                    if lo <= hi + ROUNDING * (1.0 + hi.abs()) && lo <= uv {
                        // Under the velocity limit curve, or following it.
                        profile.push(Knot { s: s1, u: hi.min(uv) });
                        continue;
                    }
                    // Leaving a switching point on the acceleration limit curve, where the
                    // admissible s̈ is a single value that changes along the curve: the first step
                    // takes the end's admissible s̈ when the start's is a hair outside it.
                    if leaving && end_range.lo.max(0.0) <= end_range.hi.min(uv) {
                        profile.push(Knot { s: s1, u: end_range.hi.min(uv) });
                        continue;
                    }
                    return Forward::Hit;
                }
            }
        }
    }

    /// Integrates the hardest braking profile backward from `start` until it meets `profile`
    /// (at or after index `base`), and splices it in: the profile then ends at `start`. Returns
    /// false, leaving the profile as it is, when `start` lies above the profile's last knot.
    fn backward(&mut self, profile: &mut Vec<Knot>, base: usize, start: Knot, level: bool) -> bool {
        let floor = profile[base].s;
        let last = profile[profile.len() - 1];
        if start.s <= last.s && start.u >= last.u {
            return false;
        }
        self.backward.clear();
        self.backward.push(start);
        let mut first_level = level;
        // profile[j - 1].s <= s <= profile[j].s for the point s being compared.
        let mut j = profile.len() - 1;
        loop {
            let k = self.backward[self.backward.len() - 1];
            if k.s <= floor {
                // The backward profile is above 0 = the forward profile at the interval's start,
                // so it has met the forward profile before; kept as a guard against a hang.
                profile.truncate(base + 1);
                profile.extend(self.backward.iter().rev().filter(|b| b.s > floor));
                return true;
            }
            let segment = self.path.segment_before(k.s);
            let seg_start = self.path.segments()[segment].start.max(floor);
            let n = self.backward_step(segment, k, seg_start, std::mem::take(&mut first_level), start.s);
            if n.s < last.s {
                let backward_at = |s: f64| if k.s > n.s { n.u + (k.u - n.u) * (s - n.s) / (k.s - n.s) } else { k.u };
                // Compare at the right end of the overlap, at every forward knot inside, and at n.
                let lowest = n.s.max(floor);
                let mut previous: Option<(f64, f64)> = None;
                let mut point = k.s.min(last.s);
                loop {
                    let d = backward_at(point) - forward_at(profile, base, &mut j, point);
                    if d >= 0.0 {
                        let crossing = previous.map(|(s_prev, d_prev)| {
                            let s = point + (s_prev - point) * d / (d - d_prev);
                            Knot { s, u: backward_at(s).max(0.0) }
                        });
                        self.splice(profile, base, crossing, k);
                        return true;
                    }
                    previous = Some((point, d));
                    if point <= lowest {
                        break;
                    }
                    // The next forward knot left of `point`, or n.
                    let mut i = j;
                    while i > base && profile[i].s >= point {
                        i -= 1;
                    }
                    point = profile[i].s.max(lowest);
                }
            }
            self.backward.push(n);
        }
    }

    /// Cuts the profile at the crossing `x` (or keeps it whole when `x` is None, joining its last
    /// knot to `k`) and appends the backward profile from `k` up.
    fn splice(&mut self, profile: &mut Vec<Knot>, base: usize, x: Option<Knot>, k: Knot) {
        if let Some(x) = x {
            let keep = base + 1 + profile[base + 1..].partition_point(|f| f.s < x.s);
            profile.truncate(keep);
            if x.s > profile[profile.len() - 1].s && x.s < k.s {
                profile.push(x);
            }
        }
        if k.s > profile[profile.len() - 1].s {
            profile.push(k);
        }
        profile.extend(self.backward.iter().rev().skip(1));
    }

    /// One backward step from `k` on `segment`, not below `seg_start`, clamped under the limit curve.
    fn backward_step(&mut self, segment: usize, k: Knot, seg_start: f64, level: bool, origin: f64) -> Knot {
        match self.arc_step(segment) {
            None => {
                self.load(segment, k.s);
                let (uv, _) = self.velocity_limit();
                let brake = if level { 0.0 } else { self.range(0.0).hi };
                let u = k.u.min(uv);
                let reach = if brake > 0.0 { k.s - (uv - u) / (2.0 * brake) } else { f64::NEG_INFINITY };
                if reach <= seg_start {
                    Knot { s: seg_start, u: (u + 2.0 * brake * (k.s - seg_start)).min(uv) }
                } else if reach < k.s {
                    Knot { s: reach, u: uv }
                } else {
                    Knot { s: seg_start, u: uv }
                }
            }
            Some(step) => {
                let step = grown_step(step, origin - k.s);
                let s1 = if k.s - seg_start <= step * 1.000_001 { seg_start } else { k.s - step };
                let h = k.s - s1;
                self.load(segment, k.s);
                let r0 = self.range(k.u);
                let start = self.start_range(r0, level);
                self.load(segment, s1);
                let (uv, _) = self.velocity_limit();
                let end_range = self.reachable(k.u, h, false);
                let lo = end_range.lo.max(k.u - 2.0 * h * start.hi).max(0.0);
                let hi = end_range.hi.min(k.u - 2.0 * h * start.lo);
                if lo <= hi + ROUNDING * (1.0 + hi.abs()) && lo <= uv {
                    return Knot { s: s1, u: hi.min(uv) };
                }
                // Above the limit curve: held on it (only where a switching point was missed).
                let cap = if self.range(uv).feasible() { uv } else { self.acceleration_limit().min(uv) };
                Knot { s: s1, u: (k.u - 2.0 * h * start.lo).max(0.0).min(cap) }
            }
        }
    }

    /// The first switching point at or after `from`, strictly after `after`, before `end`.
    fn next_switch(&mut self, from: f64, after: f64, end: f64) -> Option<Switch> {
        let segments = self.path.segments().len();
        let mut segment = self.path.segment_before(from);
        while segment < segments {
            let seg = &self.path.segments()[segment];
            let (start, seg_end) = (seg.start, seg.end());
            if start >= end {
                return None;
            }
            let lo = from.max(start);
            if matches!(seg.shape, SegmentShape::Arc { .. }) && lo < seg_end {
                if let Some(switch) = self.arc_switch(segment, lo, seg_end.min(end), after) {
                    return Some(switch);
                }
            }
            if seg_end < end && seg_end >= from && seg_end > after && segment + 1 < segments {
                if let Some(switch) = self.junction_switch(segment, seg_end) {
                    return Some(switch);
                }
            }
            segment += 1;
        }
        None
    }

    /// The limit curve's value and kind at `s` on `segment`, and `g`: its slope − 2 s̈_min there
    /// (for the acceleration curve, −3 s̈ of the curve: its slope is −s̈ on an arc).
    fn side(&mut self, segment: usize, s: f64) -> (f64, Active) {
        self.load(segment, s);
        let (active, uv) = self.active();
        match active {
            Active::Velocity { .. } => (uv, active),
            Active::Acceleration => (self.acceleration_limit().min(uv), active),
        }
    }

    /// `g` of one side at squared speed `u` (at or under that side's limit).
    fn side_g(&mut self, segment: usize, s: f64, u: f64, kind: Active) -> f64 {
        self.load(segment, s);
        match kind {
            Active::Velocity { .. } => {
                let (_, slope) = self.velocity_limit();
                slope - 2.0 * self.range(u).lo
            }
            Active::Acceleration => -3.0 * self.range(u * (1.0 - 1e-12)).middle(),
        }
    }

    /// A switching point at the junction `s` between `segment` and the next, if it is one.
    fn junction_switch(&mut self, segment: usize, s: f64) -> Option<Switch> {
        let (u_left, kind_left) = self.side(segment, s);
        let (u_right, kind_right) = self.side(segment + 1, s);
        let u = u_left.min(u_right);
        if !u.is_finite() {
            return None;
        }
        let tolerance = 1e-9 * u;
        let left_ok = u_left > u + tolerance || self.side_g(segment, s, u, kind_left) <= 0.0;
        let right_ok = u_right > u + tolerance || self.side_g(segment + 1, s, u, kind_right) >= 0.0;
        (left_ok && right_ok).then_some(Switch { at: Knot { s, u }, level: false })
    }

    /// The first switching point inside arc `segment` within [lo, hi), strictly after `after`.
    fn arc_switch(&mut self, segment: usize, lo: f64, hi: f64, after: f64) -> Option<Switch> {
        let SegmentShape::Arc { radius, .. } = self.path.segments()[segment].shape else { return None };
        // Corners of the acceleration limit curve: a switching point where the curve has a local minimum.
        let mut turning = std::mem::take(&mut self.turning);
        turning.clear();
        self.path.turning_points(segment, &mut turning);
        turning.sort_by(f64::total_cmp);
        let epsilon = radius * 1e-8;
        let mut corner = None;
        for &t in turning.iter().filter(|&&t| t >= lo && t < hi && t > after) {
            self.load(segment, t);
            let (uv, _) = self.velocity_limit();
            let u = self.acceleration_limit();
            if u >= uv {
                continue;
            }
            self.load(segment, t - epsilon);
            let left = self.acceleration_limit();
            self.load(segment, t + epsilon);
            let right = self.acceleration_limit();
            if left >= u && right >= u {
                corner = Some(Switch { at: Knot { s: t, u }, level: true });
                break;
            }
        }
        self.turning = turning;
        let scan_end = corner.map_or(hi, |c| c.at.s);
        // The velocity limit curve: where it becomes followable, and where it crosses the acceleration curve.
        let step = self.arc_step(segment).unwrap_or(self.step);
        let mut s0 = lo;
        self.load(segment, s0);
        let mut a0 = self.active().0;
        while s0 < scan_end {
            let s1 = Self::next_position(s0, step, scan_end);
            self.load(segment, s1);
            let a1 = self.active().0;
            let candidate = match (a0, a1) {
                (Active::Velocity { g: g0 }, Active::Velocity { g: g1 }) => g0 < 0.0 && g1 >= 0.0,
                (Active::Velocity { .. }, Active::Acceleration) | (Active::Acceleration, Active::Velocity { .. }) => true,
                (Active::Acceleration, Active::Acceleration) => false,
            };
            if candidate {
                if let Some(switch) = self.velocity_switch(segment, s0, a0, s1).filter(|sw| sw.at.s > after) {
                    return Some(switch);
                }
            }
            s0 = s1;
            a0 = a1;
        }
        corner
    }

    /// Locates, by bisection in (s0, s1], where the limit curve's state changes from `a0`, and
    /// returns it if it is a switching point.
    fn velocity_switch(&mut self, segment: usize, mut s0: f64, a0: Active, mut s1: f64) -> Option<Switch> {
        let same = |a: Active, b: Active| match (a, b) {
            (Active::Velocity { g: x }, Active::Velocity { g: y }) => (x < 0.0) == (y < 0.0),
            (Active::Acceleration, Active::Acceleration) => true,
            _ => false,
        };
        let (mut left, mut right) = (a0, a0);
        for _ in 0..60 {
            if s1 - s0 <= 1e-12 * (1.0 + s1.abs()) {
                break;
            }
            let mid = 0.5 * (s0 + s1);
            self.load(segment, mid);
            let a = self.active().0;
            if same(a, a0) {
                s0 = mid;
                left = a;
            } else {
                s1 = mid;
                right = a;
            }
        }
        if same(right, a0) {
            self.load(segment, s1);
            right = self.active().0;
        }
        self.load(segment, s1);
        let (uv, _) = self.velocity_limit();
        let ok = match (left, right) {
            (Active::Velocity { g: g0 }, Active::Velocity { g: g1 }) => g0 < 0.0 && g1 >= 0.0,
            // Acceleration curve, then velocity curve: the profile must brake into the crossing
            // (acceleration curve's s̈ ≥ 0 on the left) and can follow the velocity curve after.
            (Active::Acceleration, Active::Velocity { g }) => g >= 0.0 && self.side_g(segment, s0, uv, Active::Acceleration) <= 0.0,
            (Active::Velocity { g }, Active::Acceleration) => g <= 0.0 && self.side_g(segment, s1, uv, Active::Acceleration) >= 0.0,
            _ => false,
        };
        let u = match right {
            Active::Velocity { .. } => uv,
            Active::Acceleration => self.acceleration_limit().min(uv),
        };
        ok.then_some(Switch { at: Knot { s: s1, u }, level: false })
    }
}

/// Steps grow from a switching point in proportion to the distance from it: a profile leaves the
/// acceleration limit curve tangentially, and the corridor of admissible s̈ under the curve widens
/// only as the profile gets away from it.
fn grown_step(step: f64, distance: f64) -> f64 {
    step.min(distance.max(step * 1e-4))
}

/// The forward profile's `u` at `s`, moving `j` left until profile[j - 1].s <= s <= profile[j].s.
fn forward_at(profile: &[Knot], base: usize, j: &mut usize, s: f64) -> f64 {
    while *j > base + 1 && profile[*j - 1].s > s {
        *j -= 1;
    }
    if *j <= base {
        return profile[base].u;
    }
    let (a, b) = (profile[*j - 1], profile[*j]);
    if b.s > a.s {
        a.u + (b.u - a.u) * ((s - a.s) / (b.s - a.s)).clamp(0.0, 1.0)
    } else {
        b.u
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits(v: &[f64], a: &[f64]) -> JointLimits {
        JointLimits::new(v.to_vec(), a.to_vec()).unwrap()
    }

    fn solve(waypoints: &[f64], v: &[f64], a: &[f64], deviation: f64) -> TimedTrajectory {
        time_parameterize(waypoints, &limits(v, a), &TimeOptimalSettings { max_deviation: deviation, ..Default::default() }).unwrap()
    }

    /// The largest ratio of |q̇_j| / v_j and |q̈_j| / a_j over samples every `dt`.
    fn worst_ratios(trajectory: &TimedTrajectory, v: &[f64], a: &[f64], dt: f64) -> (f64, f64) {
        let n = v.len();
        let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let (mut worst_v, mut worst_a) = (0.0f64, 0.0f64);
        let steps = (trajectory.duration() / dt).ceil() as usize;
        for i in 0..=steps {
            trajectory.state_at((i as f64 * dt).min(trajectory.duration()), &mut q, &mut qd, &mut qdd);
            for j in 0..n {
                worst_v = worst_v.max(qd[j].abs() / v[j]);
                worst_a = worst_a.max(qdd[j].abs() / a[j]);
            }
        }
        (worst_v, worst_a)
    }

    #[test]
    fn one_joint_triangular_and_trapezoidal_profiles() {
        // Distance 1, a = 2: bang-bang reaches ṡ = sqrt(a d) = 1.414 > v = 1? With v = 10 it is a
        // triangle of duration 2 sqrt(d / a); with v = 0.5 a trapezoid of d / v + v / a.
        let triangle = solve(&[0.0, 1.0], &[10.0], &[2.0], 0.1);
        assert!((triangle.duration() - 2.0 * (1.0f64 / 2.0).sqrt()).abs() < 1e-12, "{}", triangle.duration());
        let trapezoid = solve(&[0.0, 1.0], &[0.5], &[2.0], 0.1);
        assert!((trapezoid.duration() - (1.0 / 0.5 + 0.5 / 2.0)).abs() < 1e-12, "{}", trapezoid.duration());
        let (wv, wa) = worst_ratios(&trapezoid, &[0.5], &[2.0], 1e-3);
        assert!(wv <= 1.0 + 1e-12 && wa <= 1.0 + 1e-12, "{wv} {wa}");
        assert!(wa > 0.999 && wv > 0.999, "bang-bang uses the limits: {wv} {wa}");
    }

    #[test]
    fn a_straight_line_in_many_joints_is_limited_by_its_slowest_joint() {
        // Joint 1 moves 2, joint 0 moves 1: joint 1 with v = 1, a = 1 takes 2/1 + 1/1 = 3 s,
        // joint 0 (v = 1, a = 4) would need far less.
        let t = solve(&[0.0, 0.0, 1.0, 2.0], &[1.0, 1.0], &[4.0, 1.0], 0.1);
        assert!((t.duration() - 3.0).abs() < 1e-12, "{}", t.duration());
        let (mut q, mut qd, mut qdd) = (vec![0.0; 2], vec![0.0; 2], vec![0.0; 2]);
        t.state_at(t.duration(), &mut q, &mut qd, &mut qdd);
        assert_eq!(q, vec![1.0, 2.0]);
        assert_eq!(qd, vec![0.0, 0.0]);
    }

    #[test]
    fn collinear_and_duplicate_waypoints_change_nothing() {
        let straight = solve(&[0.0, 0.0, 2.0, 2.0], &[1.0, 1.0], &[1.0, 1.0], 0.1);
        let split = solve(&[0.0, 0.0, 0.0, 0.0, 0.5, 0.5, 0.5, 0.5, 2.0, 2.0], &[1.0, 1.0], &[1.0, 1.0], 0.1);
        assert!((straight.duration() - split.duration()).abs() < 1e-12, "{} {}", straight.duration(), split.duration());
    }

    #[test]
    fn a_reversal_stops_at_the_turn() {
        // 0 → 1 → 0 with v = 10, a = 1: two triangles of 2 s each.
        let t = solve(&[0.0, 1.0, 0.0], &[10.0], &[1.0], 0.1);
        assert!((t.duration() - 4.0).abs() < 1e-12, "{}", t.duration());
        let (mut q, mut qd, mut qdd) = (vec![0.0], vec![0.0], vec![0.0]);
        t.state_at(2.0, &mut q, &mut qd, &mut qdd);
        assert!((q[0] - 1.0).abs() < 1e-12 && qd[0].abs() < 1e-12);
    }

    #[test]
    fn a_single_waypoint_is_a_trajectory_of_zero_duration() {
        let t = solve(&[0.5, -0.5, 0.5, -0.5], &[1.0, 1.0], &[1.0, 1.0], 0.1);
        assert_eq!(t.duration(), 0.0);
        let (mut q, mut qd, mut qdd) = (vec![0.0; 2], vec![1.0; 2], vec![1.0; 2]);
        t.state_at(3.0, &mut q, &mut qd, &mut qdd);
        assert_eq!((q, qd, qdd), (vec![0.5, -0.5], vec![0.0; 2], vec![0.0; 2]));
    }

    #[test]
    fn blended_corners_respect_every_limit_densely() {
        let mut rng = 12345u64;
        let mut uniform = move || {
            rng = rng.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (rng >> 11) as f64 / (1u64 << 53) as f64
        };
        for trial in 0..20 {
            let n = 2 + trial % 13;
            let points = 3 + trial % 9;
            let waypoints: Vec<f64> = (0..points * n).map(|_| 4.0 * uniform() - 2.0).collect();
            let v: Vec<f64> = (0..n).map(|_| 0.5 + 2.0 * uniform()).collect();
            let a: Vec<f64> = (0..n).map(|_| 0.5 + 5.0 * uniform()).collect();
            let t = solve(&waypoints, &v, &a, 0.1 + 0.2 * uniform());
            let (wv, wa) = worst_ratios(&t, &v, &a, 2e-4);
            assert!(wv <= 1.0 + 1e-5, "trial {trial}: velocity ratio {wv}");
            assert!(wa <= 1.0 + 1e-4, "trial {trial}: acceleration ratio {wa}");
            assert!(t.duration().is_finite() && t.duration() > 0.0);
        }
    }

    #[test]
    fn a_blend_is_slower_than_its_corner_is_rounded_tighter() {
        // A tighter blend (smaller deviation) must slow down more at the corner.
        let w = [0.0, 0.0, 1.0, 0.0, 1.0, 1.0];
        let loose = solve(&w, &[1.0, 1.0], &[1.0, 1.0], 0.2);
        let tight = solve(&w, &[1.0, 1.0], &[1.0, 1.0], 0.01);
        let stop = solve(&w, &[1.0, 1.0], &[1.0, 1.0], 0.0);
        assert!(loose.duration() < tight.duration() && tight.duration() < stop.duration(), "{} {} {}", loose.duration(), tight.duration(), stop.duration());
        // Stopping at the corner: two trapezoids of 1/1 + 1/1 = 2 s each.
        assert!((stop.duration() - 4.0).abs() < 1e-12, "{}", stop.duration());
    }

    #[test]
    fn bad_limits_and_settings_name_the_field_and_value() {
        let err = |v: Vec<f64>, a: Vec<f64>| JointLimits::new(v, a).unwrap_err().to_string();
        assert!(err(vec![1.0, f64::NAN], vec![1.0, 1.0]).contains("velocity_limits[1]: must be positive and finite, got NaN"));
        assert!(err(vec![1.0, 1.0], vec![1.0, 0.0]).contains("acceleration_limits[1]: must be positive and finite, got 0"));
        assert!(err(vec![1.0, 1.0], vec![-2.0, 1.0]).contains("acceleration_limits[0]: must be positive and finite, got -2"));
        assert!(err(vec![1.0, 1.0], vec![1.0]).contains("acceleration_limits: expected 2 values"));
        let l = limits(&[1.0, 1.0], &[1.0, 1.0]);
        let bad = |w: &[f64], s: TimeOptimalSettings| time_parameterize(w, &l, &s).unwrap_err().to_string();
        assert!(bad(&[0.0, 0.0, 1.0], TimeOptimalSettings::default()).contains("waypoints: expected (N >= 1, 2) values"));
        assert!(bad(&[0.0, 0.0], TimeOptimalSettings { path_step: 0.0, ..Default::default() }).contains("path_step: must be within"));
        assert!(
            bad(&[0.0, 0.0], TimeOptimalSettings { max_deviation: f64::NAN, ..Default::default() }).contains("max_deviation: must be finite and >= 0, got NaN")
        );
        assert!(bad(&[0.0, 0.0, f64::INFINITY, 0.0], TimeOptimalSettings::default()).contains("waypoints[1][0]: must be finite, got inf"));
    }
}
