//! Numeric IK for any chain: Levenberg–Marquardt on the 6-D pose error, with joint-limit clamping
//! and seeded random restarts.
//!
//! Error e = [p_t − p(q); log(R_t R(q)ᵀ)] (world axes, m and rad), Jacobian J the geometric one at
//! the TCP in world axes. Step Δq = Jᵀ (J Jᵀ + μ I)⁻¹ e with μ = ½‖e‖² + μ₀ (Sugihara's damping,
//! which grows far from the target and vanishes near it, so convergence ends quadratic), then q is
//! clamped to the joint limits. A start ends on convergence (both tolerances met), after
//! `max_iterations`, or when the error has not dropped by 1% in 12 iterations (stuck at a limit or a
//! local minimum); the next start is a uniform random configuration from the stream (seed, index).

use nalgebra::{Matrix6, Vector6};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::{log3, reach_bound, stream_seed, IkFailure, IkSettings, IkSolver, IkStats, IkWorkspace};
use crate::kinematics::{forward_kinematics, jacobian, ArmChain};
use crate::math::Frame;
use crate::Result;

/// Damping floor μ₀.
const DAMPING_FLOOR: f64 = 1e-6;
/// Give up a start when the error has not dropped by 1% over this many iterations.
const STALL_ITERATIONS: usize = 12;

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

    /// The pose error vector [position; rotation vector] from the current `data.tcp` to `target`.
    #[inline(always)]
    fn error(reached: &Frame, target: &Frame) -> Vector6<f64> {
        let ep = target.translation - reached.translation;
        let er = log3(&(target.rotation * reached.rotation.transpose()));
        Vector6::new(ep[0], ep[1], ep[2], er[0], er[1], er[2])
    }

    #[inline(always)]
    fn clamp(&self, q: &mut [f64]) {
        for ((v, lo), hi) in q.iter_mut().zip(&self.chain.lower).zip(&self.chain.upper) {
            *v = v.clamp(*lo, *hi);
        }
    }

    /// One LM run from `workspace.q`; returns (converged, position error, orientation error, iterations).
    fn run(&self, workspace: &mut IkWorkspace, target: &Frame) -> (bool, f64, f64, usize) {
        let settings = &self.settings;
        let chain = &self.chain;
        let mut history = [f64::INFINITY; STALL_ITERATIONS];
        for iteration in 0..settings.max_iterations {
            forward_kinematics(chain, &mut workspace.data, &workspace.q);
            let e = Self::error(&workspace.data.tcp, target);
            let position_error = e.fixed_rows::<3>(0).norm();
            let orientation_error = e.fixed_rows::<3>(3).norm();
            if position_error <= settings.position_tolerance && orientation_error <= settings.orientation_tolerance {
                return (true, position_error, orientation_error, iteration);
            }
            let squared = e.norm_squared();
            let slot = iteration % STALL_ITERATIONS;
            if iteration >= STALL_ITERATIONS && squared > 0.98 * history[slot] {
                return (false, position_error, orientation_error, iteration + 1);
            }
            history[slot] = squared;
            jacobian(chain, &mut workspace.data);
            let mut a = Matrix6::<f64>::zeros();
            for column in &workspace.data.jacobian {
                for r in 0..6 {
                    for c in r..6 {
                        a[(r, c)] += column[r] * column[c];
                    }
                }
            }
            let damping = 0.5 * squared + DAMPING_FLOOR;
            for r in 0..6 {
                a[(r, r)] += damping;
                for c in 0..r {
                    a[(r, c)] = a[(c, r)];
                }
            }
            let Some(cholesky) = a.cholesky() else {
                return (false, position_error, orientation_error, iteration + 1);
            };
            let y = cholesky.solve(&e);
            for (v, column) in workspace.q.iter_mut().zip(&workspace.data.jacobian) {
                *v += column.iter().zip(y.iter()).map(|(j, y)| j * y).sum::<f64>();
            }
            let mut q = std::mem::take(&mut workspace.q);
            self.clamp(&mut q);
            workspace.q = q;
        }
        forward_kinematics(chain, &mut workspace.data, &workspace.q);
        let e = Self::error(&workspace.data.tcp, target);
        let position_error = e.fixed_rows::<3>(0).norm();
        let orientation_error = e.fixed_rows::<3>(3).norm();
        let converged = position_error <= settings.position_tolerance && orientation_error <= settings.orientation_tolerance;
        (converged, position_error, orientation_error, settings.max_iterations)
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
                let rng = rng.get_or_insert_with(|| ChaCha8Rng::seed_from_u64(stream_seed(self.settings.seed, stream)));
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
