//! IK over N target poses, in parallel, with results independent of the thread count.

use rayon::prelude::*;

use super::{IkSolver, IkWorkspace};
use crate::math::Frame;
use crate::parallel::{pool, Threads};
use crate::{Error, Result};

/// Targets per rayon task: an IK solve takes microseconds, so small tasks balance well.
const ROWS_PER_TASK: usize = 32;

/// Seed configurations of a batch.
#[derive(Clone, Copy, Debug)]
pub enum Seeds<'a> {
    /// The same seed (dof values) for every target.
    One(&'a [f64]),
    /// One seed per target, row-major (N × dof).
    PerTarget(&'a [f64]),
}

/// Solves every target of `targets` (row-major N × 16: 4×4 homogeneous matrices, world frame).
///
/// Writes N × dof joint values into `solutions` and N flags into `success`; the rows of failed
/// targets are NaN. Target i draws its random restarts from the stream (settings.random_seed, i), so the
/// results are the same for any `threads`. `accept(i, q)` may reject a solution of target i.
/// Malformed targets or seeds are an error naming the first offending row; unreachable targets are not.
pub fn ik_batch<A>(
    solver: &dyn IkSolver,
    targets: &[f64],
    seeds: Seeds<'_>,
    solutions: &mut [f64],
    success: &mut [bool],
    threads: Threads,
    accept: A,
) -> Result<()>
where
    A: Fn(usize, &[f64]) -> bool + Sync + Send,
{
    let chain = solver.chain();
    let dof = chain.dof();
    if !targets.len().is_multiple_of(16) {
        return Err(Error::shape("targets", "N × 16 values (N 4×4 matrices)", format!("{} values", targets.len())));
    }
    let rows = targets.len() / 16;
    if solutions.len() != rows * dof || success.len() != rows {
        return Err(Error::shape(
            "solutions",
            format!("{rows} × {dof} values and {rows} flags"),
            format!("{} values and {} flags", solutions.len(), success.len()),
        ));
    }
    for (i, target) in targets.chunks_exact(16).enumerate() {
        Frame::from_matrix_row_major(&format!("targets[{i}]"), target)?;
    }
    match seeds {
        Seeds::One(seed) => {
            if seed.len() != dof {
                return Err(Error::shape("seed", format!("{dof} joint values {:?}", chain.joint_names), format!("{} values", seed.len())));
            }
            crate::error::check_finite("seed", seed)?;
        }
        Seeds::PerTarget(all) => {
            if all.len() != rows * dof {
                return Err(Error::shape("seeds", format!("({rows}, {dof}): one seed per target"), format!("{} values", all.len())));
            }
            if let Some(i) = all.iter().position(|v| !v.is_finite()) {
                return Err(Error::invalid(format!("seeds[{}, {}]", i / dof, i % dof), format!("must be finite, got {}", all[i])));
            }
        }
    }
    let solve_rows = |first: usize, targets: &[f64], out: &mut [f64]| {
        let mut workspace: IkWorkspace = solver.workspace();
        for (k, (target, out)) in targets.chunks_exact(16).zip(out.chunks_exact_mut(dof)).enumerate() {
            let index = first + k;
            let seed = match seeds {
                Seeds::One(seed) => seed,
                Seeds::PerTarget(all) => &all[index * dof..(index + 1) * dof],
            };
            let frame = Frame::from_matrix_row_major("target", target).expect("checked above");
            let mut accept_row = |q: &[f64]| accept(index, q);
            if solver.solve_into(&mut workspace, &frame, seed, index as u64, &mut accept_row, out).is_err() {
                out.fill(f64::NAN);
            }
        }
    };
    let parallel = |out: &mut [f64]| {
        targets
            .par_chunks(ROWS_PER_TASK * 16)
            .zip(out.par_chunks_mut(ROWS_PER_TASK * dof))
            .enumerate()
            .for_each(|(task, (t, o))| solve_rows(task * ROWS_PER_TASK, t, o));
    };
    match threads {
        _ if rows <= ROWS_PER_TASK => solve_rows(0, targets, solutions),
        Threads::Count(1) => solve_rows(0, targets, solutions),
        Threads::All => parallel(solutions),
        Threads::Count(n) => pool(n).install(|| parallel(solutions)),
    }
    for (flag, row) in success.iter_mut().zip(solutions.chunks_exact(dof)) {
        *flag = !row[0].is_nan();
    }
    Ok(())
}
