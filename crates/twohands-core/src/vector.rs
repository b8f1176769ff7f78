//! A bundle of `LANES` f32 values, one robot configuration per lane, after VAMP's vector types.
//!
//! The batch collision kernel runs the same arithmetic for many configurations at once; written
//! as fixed-size array loops, LLVM turns each operation into a few SIMD instructions (AVX2 or
//! AVX-512 with `target-cpu=native`), with no intrinsics and no nightly `std::simd`.
//! Comparisons give a [`LaneMask`] (all bits set in a lane where the comparison holds), which
//! stays in vector registers; [`LaneMask::bits`] packs it into a [`Mask`], a bit per lane.

// Lane loops index several arrays in step on purpose: that is the form LLVM vectorises.
#![allow(clippy::needless_range_loop)]

use std::ops::{Add, Mul, Sub};

/// Lanes per bundle: 8 f32 fill one AVX2 register. 16 lanes (one AVX-512 register) measured no
/// faster per configuration on batches, and doubled the cost of a single check.
pub const LANES: usize = 8;

/// A bit per lane, bit `l` for lane `l`.
pub type Mask = u32;

#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
pub struct Lanes(pub [f32; LANES]);

macro_rules! lanewise {
    ($a:expr, $b:expr, $op:tt) => {{
        let mut out = [0.0f32; LANES];
        for l in 0..LANES {
            out[l] = $a.0[l] $op $b.0[l];
        }
        Lanes(out)
    }};
}

impl Lanes {
    pub const ZERO: Lanes = Lanes([0.0; LANES]);

    #[inline(always)]
    pub fn splat(value: f32) -> Lanes {
        Lanes([value; LANES])
    }

    /// `self · a + b`, fused where the CPU has FMA.
    #[inline(always)]
    pub fn mul_add(self, a: Lanes, b: Lanes) -> Lanes {
        let mut out = [0.0f32; LANES];
        for l in 0..LANES {
            out[l] = self.0[l].mul_add(a.0[l], b.0[l]);
        }
        Lanes(out)
    }

    /// Lane minimum (NaN-oblivious: compiles to one `vminps`).
    #[inline(always)]
    pub fn min(self, other: Lanes) -> Lanes {
        let mut out = [0.0f32; LANES];
        for l in 0..LANES {
            out[l] = if self.0[l] < other.0[l] { self.0[l] } else { other.0[l] };
        }
        Lanes(out)
    }

    #[inline(always)]
    pub fn max(self, other: Lanes) -> Lanes {
        let mut out = [0.0f32; LANES];
        for l in 0..LANES {
            out[l] = if self.0[l] > other.0[l] { self.0[l] } else { other.0[l] };
        }
        Lanes(out)
    }

    /// Lanes where `self <= other`.
    #[inline(always)]
    pub fn le(self, other: Lanes) -> LaneMask {
        let mut out = [0u32; LANES];
        for l in 0..LANES {
            out[l] = if self.0[l] <= other.0[l] { u32::MAX } else { 0 };
        }
        LaneMask(out)
    }

    /// Sine and cosine of each lane: Cody–Waite reduction by π/2 and the Cephes `sinf`/`cosf`
    /// polynomials, within 2e-7 of libm for |x| below 1e3 (joint angles are far smaller).
    #[inline(always)]
    #[allow(clippy::excessive_precision)] // the published coefficients, digit for digit
    pub fn sin_cos(self) -> (Lanes, Lanes) {
        const PIO2_1: f32 = 1.570_312_5;
        const PIO2_2: f32 = 4.837_512_969_970_703_125e-4;
        const PIO2_3: f32 = 7.549_789_954_891_882_16e-8;
        let mut sin = [0.0f32; LANES];
        let mut cos = [0.0f32; LANES];
        for l in 0..LANES {
            let x = self.0[l];
            let quadrant = (x * std::f32::consts::FRAC_2_PI).round_ties_even();
            let y = ((x - quadrant * PIO2_1) - quadrant * PIO2_2) - quadrant * PIO2_3;
            let z = y * y;
            let s = y + y * z * ((-1.951_529_589_1e-4f32).mul_add(z, 8.332_160_873_6e-3).mul_add(z, -1.666_665_461_1e-1));
            let c = 1.0 - 0.5 * z + z * z * (2.443_315_711_809_948e-5f32.mul_add(z, -1.388_731_625_493_765e-3).mul_add(z, 4.166_664_568_298_827e-2));
            // The quadrant mod 4 in float arithmetic: a float-to-int cast would not vectorise.
            let m = quadrant - 4.0 * (quadrant * 0.25).floor();
            let swap = (m == 1.0) | (m == 3.0);
            let (s, c) = if swap { (c, s) } else { (s, c) };
            sin[l] = if m >= 2.0 { -s } else { s };
            cos[l] = if (m == 1.0) | (m == 2.0) { -c } else { c };
        }
        (Lanes(sin), Lanes(cos))
    }
}

impl Add for Lanes {
    type Output = Lanes;
    #[inline(always)]
    fn add(self, other: Lanes) -> Lanes {
        lanewise!(self, other, +)
    }
}

impl Mul for Lanes {
    type Output = Lanes;
    #[inline(always)]
    fn mul(self, other: Lanes) -> Lanes {
        lanewise!(self, other, *)
    }
}

impl Sub for Lanes {
    type Output = Lanes;
    #[inline(always)]
    fn sub(self, other: Lanes) -> Lanes {
        lanewise!(self, other, -)
    }
}

/// A lane mask: `u32::MAX` in lanes that are set, 0 elsewhere.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(C, align(32))]
pub struct LaneMask(pub [u32; LANES]);

impl LaneMask {
    pub const NONE: LaneMask = LaneMask([0; LANES]);
    pub const ALL: LaneMask = LaneMask([u32::MAX; LANES]);

    /// Whether any lane is set: a whole-array compare, which compiles to one vector test
    /// (`vptest`) where an OR reduction would take a chain of shuffles.
    #[inline(always)]
    pub fn any(self) -> bool {
        self.0 != [0; LANES]
    }

    /// Whether every lane set in `self` is set in `other`.
    #[inline(always)]
    pub fn within(self, other: LaneMask) -> bool {
        !(self & !other).any()
    }

    #[inline(always)]
    pub fn bits(self) -> Mask {
        let mut bits = 0;
        for l in 0..LANES {
            bits |= (self.0[l] & 1) << l;
        }
        bits
    }
}

impl std::ops::BitAnd for LaneMask {
    type Output = LaneMask;
    #[inline(always)]
    fn bitand(self, other: LaneMask) -> LaneMask {
        let mut out = [0u32; LANES];
        for l in 0..LANES {
            out[l] = self.0[l] & other.0[l];
        }
        LaneMask(out)
    }
}

impl std::ops::BitOr for LaneMask {
    type Output = LaneMask;
    #[inline(always)]
    fn bitor(self, other: LaneMask) -> LaneMask {
        let mut out = [0u32; LANES];
        for l in 0..LANES {
            out[l] = self.0[l] | other.0[l];
        }
        LaneMask(out)
    }
}

impl std::ops::BitOrAssign for LaneMask {
    #[inline(always)]
    fn bitor_assign(&mut self, other: LaneMask) {
        *self = *self | other;
    }
}

impl std::ops::BitAndAssign for LaneMask {
    #[inline(always)]
    fn bitand_assign(&mut self, other: LaneMask) {
        *self = *self & other;
    }
}

impl std::ops::Not for LaneMask {
    type Output = LaneMask;
    #[inline(always)]
    fn not(self) -> LaneMask {
        let mut out = [0u32; LANES];
        for l in 0..LANES {
            out[l] = !self.0[l];
        }
        LaneMask(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sin_cos_matches_libm() {
        let mut worst = 0.0f64;
        for i in 0..200_000 {
            let start = -50.0 + 100.0 * i as f32 / 200_000.0;
            let x = Lanes(std::array::from_fn(|l| start + l as f32 * 1e-4));
            let (s, c) = x.sin_cos();
            for l in 0..LANES {
                let (es, ec) = (x.0[l] as f64).sin_cos();
                worst = worst.max((s.0[l] as f64 - es).abs()).max((c.0[l] as f64 - ec).abs());
            }
        }
        assert!(worst < 3e-7, "worst error {worst:e}");
    }

    #[test]
    fn masks_and_minmax() {
        let a = Lanes(std::array::from_fn(|l| l as f32));
        let b = Lanes::splat(3.0);
        let (up_to_3, up_to_2) = (a.le(b), a.le(Lanes::splat(2.0)));
        assert_eq!(up_to_3.bits(), 0b1111);
        assert!(up_to_3.any() && !a.le(Lanes::splat(-1.0)).any());
        assert!(up_to_2.within(up_to_3) && !up_to_3.within(up_to_2));
        assert_eq!((up_to_3 & !up_to_2).bits(), 0b1000);
        assert_eq!(a.min(b).0[5], 3.0);
        assert_eq!(a.max(b).0[1], 3.0);
    }
}
