//! A timed trajectory: a path and the time law `s(t)` along it, piecewise of constant path
//! acceleration, so position, velocity and acceleration are exact at any time.

use super::path::BlendedPath;
use crate::error::{Error, Result};

/// Uniform sampling refuses to produce more samples than this (it would exhaust memory).
pub const MAX_SAMPLES: usize = 100_000_000;

/// One piece of the time law: from `t`, `s(t + τ) = s + sd τ + sdd τ² / 2` on `segment`.
#[derive(Clone, Copy, Debug)]
struct Piece {
    t: f64,
    s: f64,
    sd: f64,
    sdd: f64,
    segment: usize,
}

/// Positions, velocities and accelerations at `times`, row-major `(times.len(), joints)`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Samples {
    pub times: Vec<f64>,
    pub positions: Vec<f64>,
    pub velocities: Vec<f64>,
    pub accelerations: Vec<f64>,
}

/// A trajectory that starts and ends at rest, timed along a [`BlendedPath`]; immutable.
#[derive(Clone, Debug)]
pub struct TimedTrajectory {
    path: BlendedPath,
    /// Pieces in time order; the last one is the end (at rest), of zero length.
    pieces: Vec<Piece>,
}

impl TimedTrajectory {
    /// The trajectory of a phase-plane profile: knots `(s, ṡ²)`, increasing in `s`, from rest to rest,
    /// with a constant path acceleration between consecutive knots.
    pub(crate) fn from_phase_profile(path: BlendedPath, knots: impl Iterator<Item = (f64, f64)>) -> Self {
        let mut pieces: Vec<Piece> = Vec::new();
        let mut t = 0.0;
        let mut previous: Option<(f64, f64)> = None;
        for (s, u) in knots {
            let sd = u.max(0.0).sqrt();
            if let Some((s0, sd0)) = previous {
                let ds = s - s0;
                if ds <= 0.0 {
                    continue;
                }
                let mean = 0.5 * (sd0 + sd);
                // Two knots at rest cannot be joined in finite time; they are only ever equal by rounding.
                let dt = if mean > 0.0 { ds / mean } else { 0.0 };
                let sdd = if dt > 0.0 { (sd - sd0) / dt } else { 0.0 };
                pieces.push(Piece { t, s: s0, sd: sd0, sdd, segment: path.segment_at(s0 + 0.5 * ds) });
                t += dt;
            }
            previous = Some((s, sd));
        }
        let (s, _) = previous.unwrap_or((0.0, 0.0));
        let segment = path.segments().len().saturating_sub(1);
        pieces.push(Piece { t, s, sd: 0.0, sdd: 0.0, segment });
        Self { path, pieces }
    }

    pub fn duration(&self) -> f64 {
        self.pieces[self.pieces.len() - 1].t
    }

    pub fn joints(&self) -> usize {
        self.path.joints()
    }

    pub fn path(&self) -> &BlendedPath {
        &self.path
    }

    /// The number of constant-acceleration pieces of the time law.
    pub fn pieces(&self) -> usize {
        self.pieces.len() - 1
    }

    /// Path position, speed and acceleration at `t` (clamped to [0, duration]: at rest outside),
    /// and the segment there.
    pub fn path_state_at(&self, t: f64) -> (f64, f64, f64, usize) {
        let index = self.pieces.partition_point(|p| p.t <= t).saturating_sub(1);
        let piece = &self.pieces[index];
        if index + 1 == self.pieces.len() || t < 0.0 {
            return (piece.s, 0.0, 0.0, piece.segment);
        }
        let next = &self.pieces[index + 1];
        let tau = (t - piece.t).clamp(0.0, next.t - piece.t);
        let s = (piece.s + piece.sd * tau + 0.5 * piece.sdd * tau * tau).clamp(piece.s, next.s);
        let sd = (piece.sd + piece.sdd * tau).max(0.0);
        (s, sd, piece.sdd, piece.segment)
    }

    /// Position, velocity and acceleration of every joint at `t` (clamped to [0, duration]).
    pub fn state_at(&self, t: f64, position: &mut [f64], velocity: &mut [f64], acceleration: &mut [f64]) {
        let (s, sd, sdd, segment) = self.path_state_at(t);
        self.path.position(segment, s, position);
        // The tangent and curvature go into the output buffers, then combine in place.
        self.path.derivatives(segment, s, velocity, acceleration);
        for j in 0..position.len() {
            let (tangent, curvature) = (velocity[j], acceleration[j]);
            velocity[j] = tangent * sd;
            acceleration[j] = tangent * sdd + curvature * sd * sd;
        }
    }

    /// The states at `times` (each finite; clamped to [0, duration]).
    pub fn sample(&self, times: &[f64]) -> Result<Samples> {
        if let Some(i) = times.iter().position(|t| !t.is_finite()) {
            return Err(Error::invalid(format!("times[{i}]"), format!("must be finite, got {}", times[i])));
        }
        let n = self.joints();
        let mut samples = Samples {
            times: times.to_vec(),
            positions: vec![0.0; times.len() * n],
            velocities: vec![0.0; times.len() * n],
            accelerations: vec![0.0; times.len() * n],
        };
        for (i, &t) in times.iter().enumerate() {
            let rows = i * n..(i + 1) * n;
            self.state_at(t, &mut samples.positions[rows.clone()], &mut samples.velocities[rows.clone()], &mut samples.accelerations[rows]);
        }
        Ok(samples)
    }

    /// The states every `dt` from 0, and at the end: times 0, dt, 2 dt, …, duration.
    pub fn sample_uniform(&self, dt: f64) -> Result<Samples> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::invalid("dt", format!("must be positive and finite, got {dt}")));
        }
        let duration = self.duration();
        let intervals = (duration / dt).ceil();
        if intervals + 1.0 > MAX_SAMPLES as f64 {
            return Err(Error::invalid("dt", format!("{dt} s gives {} samples over {duration} s, more than {MAX_SAMPLES}", intervals + 1.0)));
        }
        let intervals = intervals as usize;
        // The last regular time closer to the end than a thousandth of dt is the end itself.
        let mut times: Vec<f64> = (0..intervals).map(|i| i as f64 * dt).filter(|&t| duration - t > 1e-3 * dt).collect();
        times.push(duration);
        self.sample(&times)
    }
}

#[cfg(test)]
mod tests {
    use super::super::{time_parameterize, JointLimits, TimeOptimalSettings};
    use super::*;

    fn line() -> TimedTrajectory {
        time_parameterize(&[0.0, 1.0], &JointLimits::new(vec![0.5], vec![2.0]).unwrap(), &TimeOptimalSettings::default()).unwrap()
    }

    #[test]
    fn a_trapezoid_is_exact_at_any_time() {
        let t = line();
        // Accelerate for 0.25 s to 0.5, cruise 1.75 s, brake 0.25 s.
        let (mut q, mut qd, mut qdd) = (vec![0.0], vec![0.0], vec![0.0]);
        t.state_at(0.1, &mut q, &mut qd, &mut qdd);
        assert!((q[0] - 0.01).abs() < 1e-12 && (qd[0] - 0.2).abs() < 1e-12 && (qdd[0] - 2.0).abs() < 1e-12, "{q:?} {qd:?} {qdd:?}");
        t.state_at(1.0, &mut q, &mut qd, &mut qdd);
        assert!((q[0] - (0.0625 + 0.375)).abs() < 1e-12 && (qd[0] - 0.5).abs() < 1e-12 && qdd[0].abs() < 1e-12);
        t.state_at(2.2, &mut q, &mut qd, &mut qdd);
        assert!((qd[0] - 0.1).abs() < 1e-12 && (qdd[0] + 2.0).abs() < 1e-12, "{qd:?} {qdd:?}");
        t.state_at(-1.0, &mut q, &mut qd, &mut qdd);
        assert_eq!((q[0], qd[0], qdd[0]), (0.0, 0.0, 0.0));
    }

    #[test]
    fn uniform_samples_end_at_the_duration() {
        let t = line();
        let samples = t.sample_uniform(0.1).unwrap();
        assert_eq!(samples.times.len(), 24);
        assert_eq!(*samples.times.last().unwrap(), t.duration());
        assert_eq!(*samples.positions.last().unwrap(), 1.0);
        assert!(samples.times.windows(2).all(|w| w[1] > w[0]));
        assert!(t.sample_uniform(0.0).unwrap_err().to_string().contains("dt: must be positive and finite, got 0"));
        assert!(t.sample_uniform(1e-12).unwrap_err().to_string().contains("more than"));
        assert!(t.sample(&[0.0, f64::NAN]).unwrap_err().to_string().contains("times[1]: must be finite, got NaN"));
    }
}
