//! PROVISIONAL (replaced by the reshape's version at merge): a box of joint values with one metric.

use rand::{Rng, RngExt};

#[derive(Clone, Debug)]
pub struct JointSpace {
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
}

impl JointSpace {
    pub fn dof(&self) -> usize {
        self.lower.len()
    }

    pub fn sample(&self, rng: &mut impl Rng, out: &mut [f64]) {
        for ((o, l), u) in out.iter_mut().zip(&self.lower).zip(&self.upper) {
            *o = l + (u - l) * rng.random::<f64>();
        }
    }

    pub fn distance(&self, a: &[f64], b: &[f64]) -> f64 {
        a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>().sqrt()
    }

    pub fn interpolate(&self, a: &[f64], b: &[f64], t: f64, out: &mut [f64]) {
        for ((o, x), y) in out.iter_mut().zip(a).zip(b) {
            *o = x + (y - x) * t;
        }
    }
}
