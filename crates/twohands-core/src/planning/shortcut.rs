//! Shortening a path: random shortcuts (two states joined directly where the motion between them
//! is valid), then a pass that drops each waypoint its neighbours can do without.

use std::time::Instant;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::space::JointSpace;
use super::validity::MotionValidity;

#[derive(Clone, Debug, PartialEq)]
pub struct ShortcutSettings {
    /// Random shortcut attempts.
    pub attempts: usize,
    pub seed: u64,
    /// When to stop shortening, if any: the path is valid throughout, so a shortcut pass that a
    /// plan's time limit cuts short leaves it longer, not wrong.
    pub deadline: Option<Instant>,
}

impl Default for ShortcutSettings {
    fn default() -> Self {
        Self { attempts: 100, seed: 0, deadline: None }
    }
}

/// The path's length in the space's metric.
pub fn path_length(space: &JointSpace, path: &[Vec<f64>]) -> f64 {
    path.windows(2).map(|w| space.distance(&w[0], &w[1])).sum()
}

/// Shortens `path` in place, keeping its two ends; every motion left in it is valid.
pub fn shortcut<V: MotionValidity>(validity: &V, workspace: &mut V::Workspace, path: &mut Vec<Vec<f64>>, settings: &ShortcutSettings) {
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
    let out_of_time = || settings.deadline.is_some_and(|deadline| Instant::now() >= deadline);
    for _ in 0..settings.attempts {
        if path.len() < 3 || out_of_time() {
            break;
        }
        let i = rng.random_range(0..path.len() - 2);
        let j = rng.random_range(i + 2..path.len());
        if validity.is_motion_valid(workspace, &path[i], &path[j]) {
            path.drain(i + 1..j);
        }
    }
    let mut i = 0;
    while i + 2 < path.len() && !out_of_time() {
        if validity.is_motion_valid(workspace, &path[i], &path[i + 2]) {
            path.remove(i + 1);
        } else {
            i += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Free everywhere but a disc of radius 0.2 at (0.5, 0.5).
    struct Disc;

    impl MotionValidity for Disc {
        type Workspace = ();
        fn workspace(&self) {}
        fn is_valid(&self, _: &mut (), q: &[f64]) -> bool {
            (q[0] - 0.5).hypot(q[1] - 0.5) > 0.2
        }
        fn is_motion_valid(&self, ws: &mut (), a: &[f64], b: &[f64]) -> bool {
            (0..=200).all(|i| {
                let t = i as f64 / 200.0;
                self.is_valid(ws, &[a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t])
            })
        }
    }

    #[test]
    fn shortcuts_keep_the_ends_and_the_validity_and_never_lengthen() {
        let space = JointSpace::from_bounds(vec![0.0; 2], vec![1.0; 2]);
        // A zigzag around the disc, from (0.1, 0.5) to (0.9, 0.5) over the top.
        let mut path: Vec<Vec<f64>> =
            (0..=20).map(|i| i as f64 / 20.0).map(|t| vec![0.1 + 0.8 * t, 0.5 + 0.4 * (std::f64::consts::PI * t).sin() + 0.02 * (i_sign(t))]).collect();
        assert!(path.windows(2).all(|w| Disc.is_motion_valid(&mut (), &w[0], &w[1])));
        let before = path_length(&space, &path);
        let (first, last) = (path[0].clone(), path.last().unwrap().clone());
        shortcut(&Disc, &mut (), &mut path, &ShortcutSettings::default());
        assert_eq!((path[0].clone(), path.last().unwrap().clone()), (first, last));
        assert!(path.windows(2).all(|w| Disc.is_motion_valid(&mut (), &w[0], &w[1])));
        assert!(path_length(&space, &path) < before && path.len() < 21, "{} waypoints", path.len());
        // Over free space, a path shrinks to its two ends.
        let mut free: Vec<Vec<f64>> = vec![vec![0.0, 0.0], vec![0.1, 0.05], vec![0.1, 0.2], vec![0.0, 0.3]];
        shortcut(&Disc, &mut (), &mut free, &ShortcutSettings::default());
        assert_eq!(free, vec![vec![0.0, 0.0], vec![0.0, 0.3]]);
    }

    fn i_sign(t: f64) -> f64 {
        if (t * 20.0).round() as i64 % 2 == 0 {
            1.0
        } else {
            -1.0
        }
    }
}
