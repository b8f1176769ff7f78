//! Inverse kinematics of one arm chain: the TCP pose → joint values.
//!
//! Two solvers share one interface ([`IkSolver`]):
//!
//! - [`AnalyticSrsIk`]: closed form for 7-DOF spherical–revolute–spherical arms (the default robot's
//!   LWA 4D), parameterised by the swivel angle of the elbow about the shoulder–wrist line, with all
//!   eight shoulder/elbow/wrist branches enumerated per swivel value.
//! - [`NumericIk`]: Levenberg–Marquardt on the 6-D pose error with joint-limit clamping and seeded
//!   random restarts, for any chain.
//!
//! Both take an [`IkSettings`], reuse an [`IkWorkspace`] (one per thread) so that a solve allocates
//! nothing, are deterministic for a given seed, and accept a caller predicate (`accept`) that can
//! reject a solution (a collision check, for example) so the solver keeps looking.
//! [`ik_batch`] solves N targets in parallel; its results do not depend on the thread count.
//! See `docs/ik.md`.

mod batch;
mod collision_free;
mod numeric;
mod srs;
mod step;

pub use batch::{ik_batch, Seeds};
pub use collision_free::{collision_free_batch, collision_free_solutions, ArmTarget, CollisionFreeSettings, RankedSolution, Ranking};
pub use numeric::NumericIk;
pub use srs::AnalyticSrsIk;

use nalgebra::{Matrix3, Vector3};

use crate::kinematics::ChainData;
use crate::math::Frame;
use crate::model::ArmChain;

/// Settings of both solvers. The defaults are the ones `docs/ik.md` measures.
#[derive(Clone, Debug, PartialEq)]
pub struct IkSettings {
    /// A solution is accepted when the TCP is within this distance of the target (m). Default 1e-9.
    pub position_tolerance: f64,
    /// ... and within this rotation angle of the target orientation (rad). Default 1e-9.
    pub orientation_tolerance: f64,
    /// Numeric: Levenberg–Marquardt iterations per start. Default 100.
    pub max_iterations: usize,
    /// Numeric: random restarts after the start from the seed configuration. Default 50.
    pub max_restarts: usize,
    /// Analytic: swivel-angle samples over the full turn (2π / steps apart). Default 256.
    pub redundancy_steps: usize,
    /// Numeric: seed of the random restarts (not the seed configuration a solve starts from);
    /// batch target i uses the stream (random_seed, i). Default 0.
    pub random_seed: u64,
    /// Numeric: damping floor μ₀ of the LM step (m²), added to ½‖e‖². Default 1e-12: it must stay
    /// below σ_min² of the Jacobian near singular solutions, or the last steps converge linearly
    /// and stall (docs/ik.md).
    pub damping_floor: f64,
}

impl Default for IkSettings {
    fn default() -> Self {
        Self {
            position_tolerance: 1e-9,
            orientation_tolerance: 1e-9,
            max_iterations: 100,
            max_restarts: 50,
            redundancy_steps: 256,
            random_seed: 0,
            damping_floor: 1e-12,
        }
    }
}

impl IkSettings {
    pub fn validate(&self) -> crate::Result<()> {
        for (field, value) in [("position_tolerance", self.position_tolerance), ("orientation_tolerance", self.orientation_tolerance)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(crate::Error::invalid(field, format!("must be a positive finite number, got {value}")));
            }
        }
        if !(self.damping_floor.is_finite() && self.damping_floor > 0.0) {
            return Err(crate::Error::invalid("damping_floor", format!("must be a positive finite number, got {}", self.damping_floor)));
        }
        if self.max_iterations == 0 {
            return Err(crate::Error::invalid("max_iterations", "must be at least 1"));
        }
        if self.redundancy_steps == 0 {
            return Err(crate::Error::invalid("redundancy_steps", "must be at least 1"));
        }
        Ok(())
    }
}

/// What a successful solve reports besides the joint values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkStats {
    /// |p(q) − p_target| (m).
    pub position_error: f64,
    /// Rotation angle between R(q) and R_target (rad).
    pub orientation_error: f64,
    /// Numeric: LM iterations over all starts. Analytic: swivel samples tried.
    pub iterations: usize,
}

/// A joint vector that reaches the target.
#[derive(Clone, Debug, PartialEq)]
pub struct IkSolution {
    pub q: Vec<f64>,
    pub stats: IkStats,
}

/// Why a solve found nothing.
#[derive(Clone, Debug, PartialEq)]
pub enum IkFailure {
    /// The target is provably out of reach, whatever the joint limits.
    Unreachable {
        /// Human-readable reason (distances involved).
        reason: String,
    },
    /// Analytic: configurations within the joint limits were found, but even after the polish
    /// the closest one misses the tolerance (an unusually tight tolerance, or a degenerate target).
    AboveTolerance {
        /// Errors of the closest configuration (m, rad) and the tolerances it missed.
        position_error: f64,
        orientation_error: f64,
        position_tolerance: f64,
        orientation_tolerance: f64,
        rejected: usize,
    },
    /// No solution within the joint limits (and accepted by the caller) was found.
    NotFound {
        /// Best errors reached by the numeric solver; NaN for the analytic one.
        best_position_error: f64,
        best_orientation_error: f64,
        /// Whether the caller's predicate rejected at least one otherwise valid solution.
        rejected: usize,
    },
}

impl IkFailure {
    pub fn is_unreachable(&self) -> bool {
        matches!(self, IkFailure::Unreachable { .. })
    }

    /// The message the bindings raise, naming the target position.
    pub fn message(&self, target: &Frame) -> String {
        let p = target.translation;
        let head = format!("no IK solution for the target at position ({:.4}, {:.4}, {:.4}) m", p[0], p[1], p[2]);
        match self {
            IkFailure::Unreachable { reason } => format!("{head}: beyond the arm's reach ({reason})"),
            IkFailure::NotFound { best_position_error, best_orientation_error, rejected } => {
                let mut m = format!("{head}: none found within the joint limits");
                if best_position_error.is_finite() {
                    m += &format!(" (closest: {best_position_error:.3e} m, {best_orientation_error:.3e} rad)");
                }
                m + &Self::rejected_note(*rejected)
            }
            IkFailure::AboveTolerance { position_error, orientation_error, position_tolerance, orientation_tolerance, rejected } => {
                format!(
                    "{head}: the closest configuration within the joint limits is {position_error:.3e} m, {orientation_error:.3e} rad \
                     from it, above the tolerance ({position_tolerance:.1e} m, {orientation_tolerance:.1e} rad)"
                ) + &Self::rejected_note(*rejected)
            }
        }
    }

    fn rejected_note(rejected: usize) -> String {
        if rejected > 0 {
            format!("; {rejected} solution(s) were rejected by the accept predicate")
        } else {
            String::new()
        }
    }
}

/// Per-thread scratch space of the solvers: create it once with [`IkSolver::workspace`] and reuse it.
#[derive(Clone, Debug)]
pub struct IkWorkspace {
    pub(crate) data: ChainData,
    pub(crate) q: Vec<f64>,
    /// Analytic: candidate joint vectors of one swivel group, and their distance to the seed.
    pub(crate) candidates: Vec<[f64; 7]>,
    pub(crate) order: Vec<(f64, usize)>,
}

impl IkWorkspace {
    pub fn new(chain: &ArmChain) -> Self {
        let n = chain.dof();
        Self { data: ChainData::new(chain), q: vec![0.0; n], candidates: Vec::with_capacity(64), order: Vec::with_capacity(64) }
    }
}

/// The interface both solvers implement.
pub trait IkSolver: Send + Sync {
    fn chain(&self) -> &ArmChain;
    fn settings(&self) -> &IkSettings;
    /// Short name: "analytic" or "numeric".
    fn name(&self) -> &'static str;

    fn workspace(&self) -> IkWorkspace {
        IkWorkspace::new(self.chain())
    }

    /// Solves for `target` (world frame), writing the joint values into `q_out` (dof values).
    ///
    /// `seed` (dof finite values, clamped into the joint limits) is where the search starts and what the solver stays close to;
    /// `stream` selects the random stream of the restarts (the batch passes the target index);
    /// `accept` may reject a valid solution, and the search then continues. Inputs are assumed
    /// valid (see [`IkSolver::solve`] for the checked entry point).
    fn solve_into(
        &self,
        workspace: &mut IkWorkspace,
        target: &Frame,
        seed: &[f64],
        stream: u64,
        accept: &mut dyn FnMut(&[f64]) -> bool,
        q_out: &mut [f64],
    ) -> Result<IkStats, IkFailure>;

    /// Checked, allocating convenience: validates the seed, then solves.
    fn solve(&self, target: &Frame, seed: &[f64], accept: &mut dyn FnMut(&[f64]) -> bool) -> crate::Result<Result<IkSolution, IkFailure>> {
        let chain = self.chain();
        if seed.len() != chain.dof() {
            return Err(crate::Error::shape("seed", format!("{} joint values {:?}", chain.dof(), chain.joint_names), format!("{} values", seed.len())));
        }
        crate::error::check_finite("seed", seed)?;
        let mut workspace = self.workspace();
        let mut q = vec![0.0; chain.dof()];
        Ok(self.solve_into(&mut workspace, target, seed, 0, accept, &mut q).map(|stats| IkSolution { q, stats }))
    }
}

/// Position and orientation error between the reached pose and the target.
#[inline]
pub fn pose_errors(reached: &Frame, target: &Frame) -> (f64, f64) {
    let position = (reached.translation - target.translation).norm();
    // ‖R − Rt‖_F = 2√2 sin(θ/2): accurate for small angles, unlike acos of the trace.
    let chord = (reached.rotation - target.rotation).norm() / (2.0 * std::f64::consts::SQRT_2);
    (position, 2.0 * chord.min(1.0).asin())
}

/// Rotation vector (axis × angle) of a rotation matrix, accurate near 0 and near π.
#[inline]
pub fn log3(r: &Matrix3<f64>) -> Vector3<f64> {
    let skew = Vector3::new(r[(2, 1)] - r[(1, 2)], r[(0, 2)] - r[(2, 0)], r[(1, 0)] - r[(0, 1)]);
    let cos = ((r.trace() - 1.0) * 0.5).clamp(-1.0, 1.0);
    let sin2 = skew.norm(); // 2 sin θ
    let angle = sin2.atan2(2.0 * cos);
    if angle < 1e-5 {
        // θ / (2 sin θ) ≈ ½ (1 + θ²/6)
        return skew * (0.5 * (1.0 + angle * angle / 6.0));
    }
    if angle < std::f64::consts::PI - 1e-4 {
        return skew * (angle / sin2);
    }
    // Near π: the axis from the symmetric part, R + Rᵀ = 2 cos θ I + 2 (1 − cos θ) k kᵀ.
    let b = (r + r.transpose()) * 0.5 - Matrix3::identity() * cos;
    let column = (0..3).max_by(|&i, &j| b[(i, i)].total_cmp(&b[(j, j)])).expect("three columns");
    let mut axis: Vector3<f64> = b.column(column).into_owned();
    axis /= axis.norm();
    if axis.dot(&skew) < 0.0 {
        axis = -axis;
    }
    axis * angle
}

/// Seed of the random stream of target `stream` (splitmix64 of both).
pub(crate) fn stream_seed(seed: u64, stream: u64) -> u64 {
    let mut z = seed ^ stream.wrapping_add(1).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A point on the first joint's axis (fixed whatever q) and an upper bound on its distance to the
/// TCP for any configuration; `None` when the first joint is prismatic or a travel is unbounded.
///
/// Points cᵢ on consecutive joint axes keep their distances as the arm moves (cᵢ and cᵢ₊₁ are both
/// fixed in link i), so |TCP − c₁| ≤ Σ |cᵢ₊₁ − cᵢ| + |TCP − cₙ|; each cᵢ₊₁ is taken as the point of
/// axis i+1 nearest cᵢ to keep the bound tight. A prismatic joint adds its largest travel.
pub(crate) fn reach_bound(chain: &ArmChain) -> Option<(Vector3<f64>, f64)> {
    if chain.joints.first()?.prismatic {
        return None;
    }
    let mut data = ChainData::new(chain);
    crate::kinematics::forward_kinematics(chain, &mut data, &vec![0.0; chain.dof()]);
    let line = |i: usize| (data.joint_frames[i].translation, data.joint_frames[i].rotation.column(2).into_owned());
    let nearest_on = |i: usize, x: &Vector3<f64>| {
        let (p, w) = line(i);
        p + w * w.dot(&(x - p))
    };
    let (p1, w1) = line(0);
    let start = if chain.dof() > 1 && !chain.joints[1].prismatic {
        // The point of axis 1 nearest axis 2.
        let (p2, w2) = line(1);
        let (b, d) = (w1.dot(&w2), p1 - p2);
        let denominator = 1.0 - b * b;
        if denominator > 1e-12 {
            p1 + w1 * ((b * w2.dot(&d) - w1.dot(&d)) / denominator)
        } else {
            p1
        }
    } else {
        p1
    };
    let (mut current, mut bound) = (start, 0.0);
    for i in 1..chain.dof() {
        if chain.joints[i].prismatic {
            let travel = chain.lower[i].abs().max(chain.upper[i].abs());
            if !travel.is_finite() {
                return None;
            }
            bound += travel;
            continue;
        }
        let next = nearest_on(i, &current);
        bound += (next - current).norm();
        current = next;
    }
    if chain.joints[0].prismatic {
        return None;
    }
    Some((start, bound + (data.tcp.translation - current).norm()))
}

/// The representative of `angle` (mod 2π) within [lower, upper] closest to `seed`, if any.
#[inline]
pub(crate) fn wrap_into_limits(angle: f64, lower: f64, upper: f64, seed: f64) -> Option<f64> {
    use std::f64::consts::TAU;
    const SLACK: f64 = 1e-12;
    // k with angle + k·2π nearest the seed, then moved into the limits if possible.
    let mut k = ((seed - angle) / TAU).round();
    let mut value = angle + k * TAU;
    if value > upper + SLACK {
        k -= ((value - upper - SLACK) / TAU).ceil();
        value = angle + k * TAU;
    } else if value < lower - SLACK {
        k += ((lower - SLACK - value) / TAU).ceil();
        value = angle + k * TAU;
    }
    if value < lower - SLACK || value > upper + SLACK {
        return None;
    }
    // The other neighbour may be closer to the seed and still within the limits.
    for other in [value - TAU, value + TAU] {
        if other >= lower - SLACK && other <= upper + SLACK && (other - seed).abs() < (value - seed).abs() {
            value = other;
        }
    }
    Some(value.clamp(lower, upper))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    #[test]
    fn log3_inverts_exp_over_the_whole_range() {
        for (i, angle) in [0.0, 1e-9, 1e-6, 1e-3, 0.5, 2.0, 3.0, std::f64::consts::PI - 1e-7, std::f64::consts::PI - 1e-3].into_iter().enumerate() {
            let axis = Vector3::new(0.3, -0.5 + i as f64 * 0.1, 0.8).normalize();
            let r = Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle).into_inner();
            let w = log3(&r);
            assert!((w - axis * angle).norm() < 1e-9, "angle {angle}: {w:?}");
        }
    }

    #[test]
    fn wrap_picks_the_representative_near_the_seed() {
        use std::f64::consts::PI;
        assert_eq!(wrap_into_limits(0.5, -3.0, 3.0, 0.0), Some(0.5));
        assert!((wrap_into_limits(3.0, -10.0, 10.0, -3.0).unwrap() - (3.0 - 2.0 * PI)).abs() < 1e-12);
        assert_eq!(wrap_into_limits(3.0, -2.0, 2.0, 0.0), None);
        assert!((wrap_into_limits(-3.0, 0.0, 4.0, 0.0).unwrap() - (2.0 * PI - 3.0)).abs() < 1e-12);
        assert!((wrap_into_limits(0.1, f64::NEG_INFINITY, f64::INFINITY, 12.0).unwrap() - (0.1 + 4.0 * PI)).abs() < 1e-12);
    }

    #[test]
    fn stream_seeds_differ() {
        assert_ne!(stream_seed(0, 0), stream_seed(0, 1));
        assert_ne!(stream_seed(1, 0), stream_seed(0, 0));
    }
}
