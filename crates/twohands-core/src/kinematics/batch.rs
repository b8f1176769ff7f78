//! Batched kinematics over (N, dof) row-major configuration arrays.

use super::chain::{forward_kinematics, jacobian, ChainData};
use super::manipulability::manipulability;
use crate::model::ArmChain;
use crate::parallel::{for_each_row, Threads};
use crate::{Error, Result};

fn check_batch(chain: &ArmChain, configurations: &[f64], output: &[f64], per_row: usize, name: &str) -> Result<usize> {
    let n = chain.dof();
    if !configurations.len().is_multiple_of(n) {
        return Err(Error::shape("configurations", format!("(N, {n}) values"), format!("{} values", configurations.len())));
    }
    let rows = configurations.len() / n;
    if output.len() != rows * per_row {
        return Err(Error::shape(name, format!("{} values for {rows} configurations", rows * per_row), output.len().to_string()));
    }
    crate::error::check_finite("configurations", configurations).map_err(|_| {
        let i = configurations.iter().position(|v| !v.is_finite()).unwrap_or(0);
        Error::invalid(format!("configurations[{}, {}]", i / n, i % n), format!("must be finite, got {}", configurations[i]))
    })?;
    Ok(rows)
}

/// TCP poses as row-major 4x4 matrices, 16 values per configuration.
pub fn fk_batch(chain: &ArmChain, configurations: &[f64], poses: &mut [f64], threads: Threads) -> Result<()> {
    check_batch(chain, configurations, poses, 16, "poses")?;
    for_each_row(
        configurations,
        chain.dof(),
        poses,
        16,
        threads,
        || ChainData::new(chain),
        |data, q, out| {
            forward_kinematics(chain, data, q);
            data.tcp.to_matrix_row_major(out);
        },
    );
    Ok(())
}

/// Geometric Jacobians, 6 x dof row-major per configuration.
pub fn jacobian_batch(chain: &ArmChain, configurations: &[f64], jacobians: &mut [f64], threads: Threads) -> Result<()> {
    let n = chain.dof();
    check_batch(chain, configurations, jacobians, 6 * n, "jacobians")?;
    for_each_row(
        configurations,
        n,
        jacobians,
        6 * n,
        threads,
        || ChainData::new(chain),
        |data, q, out| {
            forward_kinematics(chain, data, q);
            jacobian(chain, data);
            for (c, column) in data.jacobian.iter().enumerate() {
                for r in 0..6 {
                    out[r * n + c] = column[r];
                }
            }
        },
    );
    Ok(())
}

/// Manipulability per configuration (FK, Jacobian and determinant each).
pub fn manipulability_batch(chain: &ArmChain, configurations: &[f64], values: &mut [f64], threads: Threads) -> Result<()> {
    check_batch(chain, configurations, values, 1, "values")?;
    for_each_row(
        configurations,
        chain.dof(),
        values,
        1,
        threads,
        || ChainData::new(chain),
        |data, q, out| {
            out[0] = manipulability(chain, data, q);
        },
    );
    Ok(())
}
