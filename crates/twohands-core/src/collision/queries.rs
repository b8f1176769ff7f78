//! Batched queries: many configurations, and motion segments checked at a bounded joint step.

use rayon::prelude::*;

use super::checker::{CheckMode, CheckerData, CollisionChecker};
use crate::kinematics::{pool, Threads};
use crate::{Error, Result};

fn rows(checker: &CollisionChecker, values: &[f64], field: &str) -> Result<usize> {
    let n = checker.dof();
    if !values.len().is_multiple_of(n) {
        return Err(Error::shape(field, format!("(N, {n}) values"), format!("{} values", values.len())));
    }
    if let Some(i) = values.iter().position(|v| !v.is_finite()) {
        return Err(Error::invalid(format!("{field}[{}, {}]", i / n, i % n), format!("must be finite, got {}", values[i])));
    }
    Ok(values.len() / n)
}

/// Calls `f(workspace, scratch state, row)` for every row of `out`, one workspace per task.
fn run<F>(threads: Threads, out: &mut [bool], checker: &CollisionChecker, f: F)
where
    F: Fn(&mut CheckerData, &mut Vec<f64>, usize) -> bool + Sync + Send,
{
    let chunk = 64;
    let body = |out: &mut [bool]| {
        out.par_chunks_mut(chunk).enumerate().for_each_init(
            || (checker.data(), Vec::with_capacity(checker.dof())),
            |(data, state), (c, slots)| {
                for (k, slot) in slots.iter_mut().enumerate() {
                    *slot = f(data, state, c * chunk + k);
                }
            },
        )
    };
    match threads {
        Threads::Count(1) => {
            let (mut data, mut state) = (checker.data(), Vec::with_capacity(checker.dof()));
            for (i, slot) in out.iter_mut().enumerate() {
                *slot = f(&mut data, &mut state, i);
            }
        }
        Threads::All => body(out),
        Threads::Count(n) => pool(n).install(|| body(out)),
    }
}

/// `out[i]` = configuration row i is in collision.
pub fn check_batch(checker: &CollisionChecker, configurations: &[f64], mode: CheckMode, threads: Threads, out: &mut [bool]) -> Result<()> {
    let count = rows(checker, configurations, "configurations")?;
    if out.len() != count {
        return Err(Error::shape("out", format!("{count} flags"), out.len().to_string()));
    }
    let n = checker.dof();
    run(threads, out, checker, |data, _, i| checker.first_collision(data, &configurations[i * n..(i + 1) * n], mode).is_some());
    Ok(())
}

/// Interpolation indices 0..=steps in bisection order (ends first, then midpoints),
/// so that a collision anywhere on the segment tends to be found early.
pub fn bisection_order(steps: usize) -> impl Iterator<Item = usize> {
    let ends = [0, steps].into_iter().take(if steps == 0 { 1 } else { 2 });
    let mut middle = Vec::new();
    let mut stride = steps.next_power_of_two();
    while stride > 1 {
        let half = stride / 2;
        let mut k = half;
        while k < steps {
            middle.push(k);
            k += stride;
        }
        stride = half;
    }
    ends.chain(middle)
}

/// Whether any of the interpolated states `start + (end − start)·k/steps`, k = 0..=steps, collides.
/// Returns (configurations checked, collides).
/// States are checked in bisection order (ends, then midpoints), so a collision anywhere on the
/// segment tends to be found after a few checks.
pub fn check_motion(checker: &CollisionChecker, data: &mut CheckerData, start: &[f64], end: &[f64], max_step: f64, mode: CheckMode, scratch: &mut Vec<f64>) -> (usize, bool) {
    let span = start.iter().zip(end).map(|(a, b)| (b - a).abs()).fold(0.0, f64::max);
    let steps = (span / max_step).ceil().max(1.0) as usize;
    scratch.resize(start.len(), 0.0);
    let mut checked = 0;
    for k in bisection_order(steps) {
        let t = k as f64 / steps as f64;
        for ((q, a), b) in scratch.iter_mut().zip(start).zip(end) {
            *q = a + (b - a) * t;
        }
        checked += 1;
        if checker.first_collision(data, scratch, mode).is_some() {
            return (checked, true);
        }
    }
    (checked, false)
}

/// `out[i]` = the segment from `starts` row i to `ends` row i collides somewhere, with states
/// every `max_step` radians (or metres) of the largest joint motion. Returns the states checked
/// (fewer than the segments hold when early exits cut a colliding segment short).
pub fn check_motions(checker: &CollisionChecker, starts: &[f64], ends: &[f64], max_step: f64, mode: CheckMode, threads: Threads, out: &mut [bool]) -> Result<usize> {
    let count = rows(checker, starts, "starts")?;
    if rows(checker, ends, "ends")? != count {
        return Err(Error::shape("ends", format!("{count} rows like starts"), (ends.len() / checker.dof()).to_string()));
    }
    if !(max_step.is_finite() && max_step > 0.0) {
        return Err(Error::invalid("max_step", format!("must be positive, got {max_step}")));
    }
    if out.len() != count {
        return Err(Error::shape("out", format!("{count} flags"), out.len().to_string()));
    }
    let n = checker.dof();
    let states = std::sync::atomic::AtomicUsize::new(0);
    run(threads, out, checker, |data, state, i| {
        let (checked, hit) = check_motion(checker, data, &starts[i * n..(i + 1) * n], &ends[i * n..(i + 1) * n], max_step, mode, state);
        states.fetch_add(checked, std::sync::atomic::Ordering::Relaxed);
        hit
    });
    Ok(states.into_inner())
}

#[cfg(test)]
mod tests {
    use super::bisection_order;

    #[test]
    fn bisection_visits_every_state_once() {
        for steps in [0usize, 1, 2, 3, 7, 8, 100] {
            let mut seen: Vec<usize> = bisection_order(steps).collect();
            assert_eq!(seen[0], 0);
            seen.sort();
            assert_eq!(seen, (0..=steps).collect::<Vec<_>>(), "steps {steps}");
        }
    }
}
