//! Yoshikawa manipulability sqrt(det(J Jᵀ)).

use super::chain::{forward_kinematics, jacobian, ChainData};
use crate::model::ArmChain;

/// FK, Jacobian and manipulability at `q`; leaves the frames and Jacobian in `data`.
#[inline]
pub fn manipulability(chain: &ArmChain, data: &mut ChainData, q: &[f64]) -> f64 {
    forward_kinematics(chain, data, q);
    jacobian(chain, data);
    manipulability_from_jacobian(&data.jacobian)
}

/// sqrt(det(J Jᵀ)) for arms with 6 or more joints. Arms with fewer joints have
/// det(J Jᵀ) = 0 everywhere, so for them the measure is sqrt(det(Jᵀ J)), the
/// volume of the velocity ellipsoid in the subspace the arm can move in.
#[inline]
pub fn manipulability_from_jacobian(columns: &[[f64; 6]]) -> f64 {
    let mut gram = [[0.0f64; 6]; 6];
    let dim = if columns.len() == 7 {
        // The common 7-joint case: rows padded to 8 lanes, so each Gram entry is one
        // vectorised dot product.
        let mut rows = [[0.0f64; 8]; 6];
        for (c, column) in columns.iter().enumerate() {
            for r in 0..6 {
                rows[r][c] = column[r];
            }
        }
        for r in 0..6 {
            for s in 0..=r {
                gram[r][s] = dot8(&rows[r], &rows[s]);
            }
        }
        6
    } else if columns.len() >= 6 {
        for c in columns {
            for r in 0..6 {
                for s in 0..=r {
                    gram[r][s] += c[r] * c[s];
                }
            }
        }
        6
    } else {
        for (a, ca) in columns.iter().enumerate() {
            for (b, cb) in columns.iter().enumerate().take(a + 1) {
                gram[a][b] = (0..6).map(|k| ca[k] * cb[k]).sum();
            }
        }
        columns.len()
    };
    sqrt_det_spd(&mut gram, dim)
}

#[inline(always)]
fn dot8(a: &[f64; 8], b: &[f64; 8]) -> f64 {
    let mut lanes = [0.0; 4];
    for i in 0..4 {
        lanes[i] = a[i] * b[i] + a[i + 4] * b[i + 4];
    }
    (lanes[0] + lanes[2]) + (lanes[1] + lanes[3])
}

/// sqrt(det(A)) of a symmetric positive semi-definite matrix (lower triangle used),
/// by an LDLᵀ factorisation: det(A) = Π D_j, with one square root at the end.
/// A non-positive pivot means a singular matrix.
#[inline]
fn sqrt_det_spd(a: &mut [[f64; 6]; 6], dim: usize) -> f64 {
    let mut pivots = [0.0f64; 6];
    let mut product = 1.0;
    for j in 0..dim {
        let mut pivot = a[j][j];
        for k in 0..j {
            pivot -= a[j][k] * a[j][k] * pivots[k];
        }
        if pivot <= 0.0 {
            return 0.0;
        }
        pivots[j] = pivot;
        product *= pivot;
        let inverse = 1.0 / pivot;
        for i in (j + 1)..dim {
            let mut value = a[i][j];
            for k in 0..j {
                value -= a[i][k] * a[j][k] * pivots[k];
            }
            a[i][j] = value * inverse;
        }
    }
    product.sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, SMatrix};

    #[test]
    fn matches_dense_determinant() {
        let mut seed = 1u64;
        let mut next = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        for n in [3usize, 5, 6, 7, 9] {
            let columns: Vec<[f64; 6]> = (0..n).map(|_| std::array::from_fn(|_| next())).collect();
            let j = DMatrix::from_fn(6, n, |r, c| columns[c][r]);
            let gram = if n >= 6 { &j * j.transpose() } else { j.transpose() * &j };
            let expected = gram.determinant().max(0.0).sqrt();
            let got = manipulability_from_jacobian(&columns);
            assert!((got - expected).abs() < 1e-12 * expected.max(1.0), "n={n}: {got} vs {expected}");
        }
    }

    #[test]
    fn rank_deficient_is_zero() {
        // Two equal columns in a 6-column Jacobian: singular.
        let m = SMatrix::<f64, 6, 6>::from_fn(|r, c| {
            if c == 5 {
                (r as f64) * 0.1
            } else if r == c {
                1.0
            } else {
                0.0
            }
        });
        let mut columns: Vec<[f64; 6]> = (0..6).map(|c| std::array::from_fn(|r| m[(r, c)])).collect();
        columns[5] = columns[4];
        assert!(manipulability_from_jacobian(&columns) < 1e-7);
    }
}
