//! Numeric IK for any chain: Levenberg–Marquardt on the 6-D pose error, with joint-limit clamping
//! and seeded random restarts.
//!
//! Error e = [p_t − p(q); log(R_t R(q)ᵀ)] (world axes, m and rad), Jacobian J the geometric one at
//! the TCP in world axes. Step Δq = Jᵀ (J Jᵀ + μ I)⁻¹ e with μ = ½‖e‖² + μ₀ (Sugihara's damping,
//! which grows far from the target and vanishes near it, so convergence ends quadratic; μ₀ =
//! `settings.damping_floor`, 1e-12: with the former 1e-6, above σ_min² of J near a stretched arm,
//! the last steps contracted the error only by σ²/(σ² + μ₀) each and starts stalled), then q is
//! clamped to the joint limits. A start ends on convergence (both tolerances met), after
//! `max_iterations`, or when ‖e‖² has not dropped by 2% in 12 iterations (stuck at a limit or a
//! local minimum); the next start is a uniform random configuration from the stream (seed, index).

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::step::{add_damped_step, error_norms, normal_matrix, pose_error};
use super::{reach_bound, stream_seed, IkFailure, IkSettings, IkSolver, IkStats, IkWorkspace};
use crate::kinematics::{forward_kinematics, jacobian};
use crate::math::Frame;
use crate::model::ArmChain;
use crate::Result;

/// Give up a start when ‖e‖² has not dropped below this ratio over this many iterations.
const STALL_ITERATIONS: usize = 12;
const STALL_RATIO: f64 = 0.98;

#[derive(Clone, Debug)]
pub struct NumericIk {
    chain: ArmChain,
    pub settings: IkSettings,
    /// A fixed point and the largest distance the TCP can be from it.
    reach: Option<(nalgebra::Vector3<f64>, f64)>,
}

impl NumericIk {
    pub fn new(chain: &ArmChain, settings: IkSettings) -> Result<Self> {
        settings.validate()?;
        if chain.dof() == 0 {
            return Err(crate::Error::invalid("numeric IK", "the arm has no joints"));
        }
        Ok(Self { chain: chain.clone(), settings, reach: reach_bound(chain) })
    }

    #[inline(always)]
    fn clamp(&self, q: &mut [f64]) {
        for ((v, lo), hi) in q.iter_mut().zip(&self.chain.lower).zip(&self.chain.upper) {
            *v = v.clamp(*lo, *hi);
        }
    }

    fn converged(&self, position_error: f64, orientation_error: f64) -> bool {
        position_error <= self.settings.position_tolerance && orientation_error <= self.settings.orientation_tolerance
    }

    /// One LM run from `workspace.q`; returns (converged, position error, orientation error, iterations).
    fn run(&self, workspace: &mut IkWorkspace, target: &Frame) -> (bool, f64, f64, usize) {
        let chain = &self.chain;
        let IkWorkspace { data, q, .. } = workspace;
        let mut history = [f64::INFINITY; STALL_ITERATIONS];
        let mut boost = 1.0;
        for iteration in 0..self.settings.max_iterations {
            forward_kinematics(chain, data, q);
            let e = pose_error(&data.tcp, target);
            let (position_error, orientation_error) = error_norms(&e);
            if self.converged(position_error, orientation_error) {
                return (true, position_error, orientation_error, iteration);
            }
            let squared = e.norm_squared();
            let slot = iteration % STALL_ITERATIONS;
            if iteration >= STALL_ITERATIONS && squared > STALL_RATIO * history[slot] {
                return (false, position_error, orientation_error, iteration + 1);
            }
            history[slot] = squared;
            jacobian(chain, data);
            let normal = normal_matrix(&data.jacobian);
            // Rounding can leave J Jᵀ + μ₀ I short of positive definite at an exact singularity.
            while !add_damped_step(&data.jacobian, &normal, boost * (0.5 * squared + self.settings.damping_floor), &e, q) {
                boost *= 1e3;
            }
            self.clamp(q);
        }
        forward_kinematics(chain, data, q);
        let (position_error, orientation_error) = error_norms(&pose_error(&data.tcp, target));
        (self.converged(position_error, orientation_error), position_error, orientation_error, self.settings.max_iterations)
    }
}

impl IkSolver for NumericIk {
    fn chain(&self) -> &ArmChain {
        &self.chain
    }

    fn settings(&self) -> &IkSettings {
        &self.settings
    }

    fn name(&self) -> &'static str {
        "numeric"
    }

    fn solve_into(
        &self,
        workspace: &mut IkWorkspace,
        target: &Frame,
        seed: &[f64],
        stream: u64,
        accept: &mut dyn FnMut(&[f64]) -> bool,
        q_out: &mut [f64],
    ) -> std::result::Result<IkStats, IkFailure> {
        let chain = &self.chain;
        if let Some((origin, bound)) = self.reach {
            // Nothing farther than the chain can stretch is reachable, whatever the joint limits.
            let distance = (target.translation - origin).norm();
            if distance > bound + 1e-9 {
                return Err(IkFailure::Unreachable {
                    reason: format!("it is {distance:.4} m from the first joint's axis point; the arm reaches at most {bound:.4} m from it"),
                });
            }
        }
        let mut rng: Option<ChaCha8Rng> = None;
        let mut iterations = 0;
        let mut rejected = 0;
        let (mut best_position, mut best_orientation) = (f64::INFINITY, f64::INFINITY);
        for start in 0..=self.settings.max_restarts {
            if start == 0 {
                workspace.q.copy_from_slice(seed);
                let mut q = std::mem::take(&mut workspace.q);
                self.clamp(&mut q);
                workspace.q = q;
            } else {
                let rng = rng.get_or_insert_with(|| ChaCha8Rng::seed_from_u64(stream_seed(self.settings.random_seed, stream)));
                for (j, v) in workspace.q.iter_mut().enumerate() {
                    let (lo, hi) = (chain.sample_lower[j], chain.sample_upper[j]);
                    *v = lo + (hi - lo) * rng.random::<f64>();
                }
            }
            let (converged, position_error, orientation_error, used) = self.run(workspace, target);
            iterations += used;
            if position_error + orientation_error < best_position + best_orientation {
                best_position = position_error;
                best_orientation = orientation_error;
            }
            if converged {
                if accept(&workspace.q) {
                    q_out.copy_from_slice(&workspace.q);
                    return Ok(IkStats { position_error, orientation_error, iterations });
                }
                rejected += 1;
            }
        }
        Err(IkFailure::NotFound { best_position_error: best_position, best_orientation_error: best_orientation, rejected })
    }
}
