//! A fixed set of approach-direction bins on the unit sphere.

use nalgebra::Vector3;

/// Number of bins: one bit each in a u64 mask per voxel.
pub const DIRECTION_BINS: usize = 64;

/// Cells per cube-map face edge for the constant-time nearest-bin lookup.
const FACE_CELLS: usize = 24;

/// 64 near-uniform directions (a Fibonacci sphere), with a cube-map table that
/// maps any direction to the bin nearest the centre of its cube-map cell.
#[derive(Clone, Debug)]
pub struct DirectionBins {
    pub directions: [[f64; 3]; DIRECTION_BINS],
    lookup: Vec<u8>,
}

impl Default for DirectionBins {
    fn default() -> Self {
        Self::new()
    }
}

impl DirectionBins {
    pub fn new() -> Self {
        let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
        let directions = std::array::from_fn(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / DIRECTION_BINS as f64;
            let r = (1.0 - z * z).sqrt();
            let phi = golden * i as f64;
            [r * phi.cos(), r * phi.sin(), z]
        });
        let mut bins = DirectionBins { directions, lookup: vec![0; 6 * FACE_CELLS * FACE_CELLS] };
        for face in 0..6 {
            for u in 0..FACE_CELLS {
                for v in 0..FACE_CELLS {
                    let a = 2.0 * (u as f64 + 0.5) / FACE_CELLS as f64 - 1.0;
                    let b = 2.0 * (v as f64 + 0.5) / FACE_CELLS as f64 - 1.0;
                    let sign = if face % 2 == 0 { 1.0 } else { -1.0 };
                    let d = match face / 2 {
                        0 => Vector3::new(sign, a, b),
                        1 => Vector3::new(a, sign, b),
                        _ => Vector3::new(a, b, sign),
                    };
                    bins.lookup[(face * FACE_CELLS + u) * FACE_CELLS + v] = bins.nearest_exact(&d.normalize()) as u8;
                }
            }
        }
        bins
    }

    /// The bin whose direction has the largest dot product with `d` (exact, 64 dot products).
    pub fn nearest_exact(&self, d: &Vector3<f64>) -> usize {
        let mut best = (f64::NEG_INFINITY, 0);
        for (i, b) in self.directions.iter().enumerate() {
            let dot = b[0] * d[0] + b[1] * d[1] + b[2] * d[2];
            if dot > best.0 {
                best = (dot, i);
            }
        }
        best.1
    }

    /// Constant-time bin of a unit direction (the exact bin of its cube-map cell centre).
    #[inline(always)]
    pub fn bin(&self, d: &Vector3<f64>) -> usize {
        let (ax, ay, az) = (d[0].abs(), d[1].abs(), d[2].abs());
        let (face, major, a, b) = if ax >= ay && ax >= az {
            (if d[0] >= 0.0 { 0 } else { 1 }, ax, d[1], d[2])
        } else if ay >= az {
            (if d[1] >= 0.0 { 2 } else { 3 }, ay, d[0], d[2])
        } else {
            (if d[2] >= 0.0 { 4 } else { 5 }, az, d[0], d[1])
        };
        let cells = FACE_CELLS as f64;
        let u = (((a / major) + 1.0) * 0.5 * cells).clamp(0.0, cells - 1.0) as usize;
        let v = (((b / major) + 1.0) * 0.5 * cells).clamp(0.0, cells - 1.0) as usize;
        self.lookup[(face * FACE_CELLS + u) * FACE_CELLS + v] as usize
    }

    /// Bins within `angle` radians of `axis` (plus the axis' own bin, so a narrow cone is never empty).
    pub fn cone_mask(&self, axis: &Vector3<f64>, angle: f64) -> u64 {
        let axis = axis.normalize();
        let cos = angle.cos();
        let mut mask = 1u64 << self.nearest_exact(&axis);
        for (i, b) in self.directions.iter().enumerate() {
            if b[0] * axis[0] + b[1] * axis[1] + b[2] * axis[2] >= cos {
                mask |= 1 << i;
            }
        }
        mask
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lookup_is_close_to_exact() {
        let bins = DirectionBins::new();
        let mut seed = 7u64;
        let mut next = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let mut exact = 0;
        for _ in 0..10_000 {
            let d = Vector3::new(next(), next(), next()).normalize();
            let fast = bins.bin(&d);
            let best = bins.nearest_exact(&d);
            if fast == best {
                exact += 1;
            }
            // The fast bin is never much worse than the best one: same neighbourhood.
            let dot = |i: usize| Vector3::from(bins.directions[i]).dot(&d);
            assert!(dot(fast) > dot(best) - 0.08);
        }
        assert!(exact > 9_000, "{exact}");
        for i in 0..DIRECTION_BINS {
            assert_eq!(bins.nearest_exact(&Vector3::from(bins.directions[i])), i);
        }
    }

    #[test]
    fn cones() {
        let bins = DirectionBins::new();
        assert_eq!(bins.cone_mask(&Vector3::z(), std::f64::consts::PI).count_ones() as usize, DIRECTION_BINS);
        let up = bins.cone_mask(&Vector3::z(), 0.5);
        assert!(up.count_ones() >= 1 && up.count_ones() < 8);
        assert_eq!(up & bins.cone_mask(&-Vector3::z(), 0.5), 0);
    }
}
