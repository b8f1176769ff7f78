//! The joint space of both arms: bounds, seeded sampling, one metric, and interpolation.
//!
//! The metric is the largest joint difference (L∞), in radians (metres for a prismatic joint):
//! it is what a motion check steps by (a segment's states lie `max_step` apart in it), so a
//! planner's distances, its steer length and the motion checks' step counts all agree, and
//! collision-free IK ranks solutions by it too.

use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::model::{ArmId, DualLayout, Robot};
use crate::{Error, Result};

#[derive(Clone, Debug)]
pub struct JointSpace {
    layout: DualLayout,
    /// Per joint (left arm, then right): the range samples are drawn from, the arm's joint
    /// limits (continuous joints: [−π, π]).
    lower: Vec<f64>,
    upper: Vec<f64>,
}

impl JointSpace {
    /// Both arms of `robot`, within their sampling ranges.
    pub fn new(robot: &Robot) -> JointSpace {
        let (lower, upper) = robot.arms.iter().flat_map(|arm| arm.chain.sample_lower.iter().copied().zip(arm.chain.sample_upper.iter().copied())).unzip();
        JointSpace { layout: robot.layout(), lower, upper }
    }

    /// One arm of `robot`, within its sampling ranges: the space of a planner that moves that arm
    /// alone (its layout holds that arm's joints only, as if it were the left one).
    pub fn of_arm(robot: &Robot, arm: ArmId) -> JointSpace {
        let chain = &robot.arm_by_id(arm).chain;
        JointSpace::from_bounds(chain.sample_lower.clone(), chain.sample_upper.clone())
    }

    /// A box of joint values (`lower[j] <= upper[j]`), laid out as one arm.
    pub fn from_bounds(lower: Vec<f64>, upper: Vec<f64>) -> JointSpace {
        debug_assert_eq!(lower.len(), upper.len());
        JointSpace { layout: DualLayout::new(lower.len(), 0), lower, upper }
    }

    pub fn layout(&self) -> DualLayout {
        self.layout
    }

    pub fn dof(&self) -> usize {
        self.layout.dof()
    }

    pub fn lower(&self) -> &[f64] {
        &self.lower
    }

    pub fn upper(&self) -> &[f64] {
        &self.upper
    }

    /// Whether every joint of `q` lies within the bounds.
    pub fn contains(&self, q: &[f64]) -> bool {
        q.len() == self.dof() && q.iter().zip(&self.lower).zip(&self.upper).all(|((v, lo), hi)| *v >= *lo && *v <= *hi)
    }

    /// An error naming `field` where `q` is not a configuration of this space.
    pub fn check(&self, field: &str, q: &[f64]) -> Result<()> {
        if q.len() != self.dof() {
            return Err(Error::shape(field, format!("{} values (left arm then right arm)", self.dof()), q.len().to_string()));
        }
        match q.iter().zip(&self.lower).zip(&self.upper).position(|((v, lo), hi)| !(*v >= *lo && *v <= *hi)) {
            None => Ok(()),
            Some(j) => Err(Error::invalid(format!("{field}[{j}]"), format!("{} is outside [{}, {}]", q[j], self.lower[j], self.upper[j]))),
        }
    }

    /// A random generator for [`JointSpace::sample`], from `seed` (the run's seed).
    pub fn rng(seed: u64) -> ChaCha8Rng {
        ChaCha8Rng::seed_from_u64(seed)
    }

    /// A configuration drawn uniformly within the bounds, into `out`.
    pub fn sample<R: Rng>(&self, rng: &mut R, out: &mut [f64]) {
        for ((value, lo), hi) in out.iter_mut().zip(&self.lower).zip(&self.upper) {
            *value = lo + (hi - lo) * rng.random::<f64>();
        }
    }

    /// The distance between `a` and `b`: their largest joint difference.
    pub fn distance(&self, a: &[f64], b: &[f64]) -> f64 {
        a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
    }

    /// The configuration a fraction `t` of the way from `a` to `b` (straight in joint space, as
    /// motion checks interpolate), into `out`.
    pub fn interpolate(&self, a: &[f64], b: &[f64], t: f64, out: &mut [f64]) {
        for ((value, x), y) in out.iter_mut().zip(a).zip(b) {
            *value = x + (y - x) * t;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn robot() -> Robot {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../python/twohands/robots/dual_lwa4d");
        Robot::from_files(None, &dir.join("robot.yaml"), &[]).unwrap()
    }

    #[test]
    fn samples_are_seeded_and_within_bounds() {
        let space = JointSpace::new(&robot());
        let (mut a, mut b) = (vec![0.0; space.dof()], vec![0.0; space.dof()]);
        let (mut first, mut second) = (JointSpace::rng(7), JointSpace::rng(7));
        for _ in 0..100 {
            space.sample(&mut first, &mut a);
            space.sample(&mut second, &mut b);
            assert_eq!(a, b);
            assert!(space.contains(&a));
        }
        space.sample(&mut JointSpace::rng(8), &mut b);
        assert_ne!(a, b);
        let mut outside = a.clone();
        outside[3] = space.upper()[3] + 0.1;
        assert!(!space.contains(&outside));
        assert!(space.check("q", &outside).unwrap_err().to_string().contains("q[3]"));
    }

    #[test]
    fn the_metric_is_the_largest_joint_difference_and_interpolation_follows_it() {
        let space = JointSpace::new(&robot());
        let a = vec![0.0; space.dof()];
        let mut b = a.clone();
        b[1] = 0.3;
        b[9] = -0.5;
        assert_eq!(space.distance(&a, &b), 0.5);
        let mut middle = vec![0.0; space.dof()];
        space.interpolate(&a, &b, 0.25, &mut middle);
        assert!((space.distance(&a, &middle) - 0.125).abs() < 1e-15);
        assert!((space.distance(&middle, &b) - 0.375).abs() < 1e-15);
        space.interpolate(&a, &b, 1.0, &mut middle);
        assert_eq!(middle, b);
    }
}
