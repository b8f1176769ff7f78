//! The damped least-squares step both solvers take: Δq = Jᵀ (J Jᵀ + μ I)⁻¹ e on the 6-D pose error.

use nalgebra::{Matrix6, Vector6};

use super::log3;
use crate::math::Frame;

/// The pose error [p_t − p; log(R_t Rᵀ)] from `reached` to `target` (world axes, m and rad).
#[inline(always)]
pub(crate) fn pose_error(reached: &Frame, target: &Frame) -> Vector6<f64> {
    let ep = target.translation - reached.translation;
    let er = log3(&(target.rotation * reached.rotation.transpose()));
    Vector6::new(ep[0], ep[1], ep[2], er[0], er[1], er[2])
}

/// Norms of the position and orientation parts of a pose error.
#[inline(always)]
pub(crate) fn error_norms(e: &Vector6<f64>) -> (f64, f64) {
    (e.fixed_rows::<3>(0).norm(), e.fixed_rows::<3>(3).norm())
}

/// J Jᵀ of the Jacobian's columns (6 × 6 whatever the dof).
#[inline(always)]
pub(crate) fn normal_matrix(jacobian: &[[f64; 6]]) -> Matrix6<f64> {
    let mut a = Matrix6::<f64>::zeros();
    for column in jacobian {
        for r in 0..6 {
            for c in r..6 {
                a[(r, c)] += column[r] * column[c];
            }
        }
    }
    for r in 0..6 {
        for c in 0..r {
            a[(r, c)] = a[(c, r)];
        }
    }
    a
}

/// q += Jᵀ (J Jᵀ + μ I)⁻¹ e, with `normal` = J Jᵀ; false (q untouched) when the system is not
/// positive definite (μ too small for a rank-deficient J).
#[inline(always)]
pub(crate) fn add_damped_step(jacobian: &[[f64; 6]], normal: &Matrix6<f64>, damping: f64, e: &Vector6<f64>, q: &mut [f64]) -> bool {
    let mut a = *normal;
    for r in 0..6 {
        a[(r, r)] += damping;
    }
    let Some(cholesky) = a.cholesky() else {
        return false;
    };
    let y = cholesky.solve(e);
    for (v, column) in q.iter_mut().zip(jacobian) {
        *v += column.iter().zip(y.iter()).map(|(j, y)| j * y).sum::<f64>();
    }
    true
}
