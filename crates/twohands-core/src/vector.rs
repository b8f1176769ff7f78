//! A bundle of `LANES` f32 values, one robot configuration per lane, after VAMP's vector types.
//!
//! The batch collision kernel runs the same arithmetic for many configurations at once; written
//! as fixed-size array loops, LLVM turns each operation into a few SIMD instructions (AVX2 or
//! AVX-512 with `target-cpu=native`), with no nightly `std::simd`. Comparisons give a
//! [`LaneMask`], a bit per lane, packed by the one intrinsic here (`vmovmskps`, with a portable
//! fallback): the kernel's culling tests whether any lane is set after almost every comparison,
//! and with bits that is a scalar test (a vector of flags made it 12% slower per single check).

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
        LaneMask::from_flags(out)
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

/// Lane indices from f32 values in [0, 2^31), truncated, as one `vcvttps2dq` (Rust's saturating
/// casts are converted one lane at a time). Values outside that range give some index, never
/// undefined behaviour: callers clamp indices into their tables.
#[inline(always)]
pub fn lane_indices(values: [f32; LANES]) -> [u32; LANES] {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx"))]
    {
        // SAFETY: AVX is enabled for this build (the cfg); the load and store cover the 32
        // bytes of each array.
        unsafe {
            use std::arch::x86_64::{_mm256_cvttps_epi32, _mm256_loadu_ps, _mm256_storeu_si256};
            let mut out = [0u32; LANES];
            _mm256_storeu_si256(out.as_mut_ptr().cast(), _mm256_cvttps_epi32(_mm256_loadu_ps(values.as_ptr())));
            out
        }
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx")))]
    {
        values.map(|v| v as u32)
    }
}

/// The larger of two finite values: one `vmaxps` in a lane loop, where `f32::max`'s handling of
/// NaN adds a compare and a blend.
#[inline(always)]
pub fn larger(a: f32, b: f32) -> f32 {
    if a > b {
        a
    } else {
        b
    }
}

/// The smaller of two finite values (see [`larger`]).
#[inline(always)]
pub fn smaller(a: f32, b: f32) -> f32 {
    if a < b {
        a
    } else {
        b
    }
}

/// A lane mask: a bit per lane, as [`Mask`]. Bits, not a vector of flags: a comparison packs into
/// them in one instruction (`vmovmskps`, or a mask register with AVX-512), and testing them is a
/// scalar test, where a vector of flags took a round trip through memory on every `any`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LaneMask(Mask);

/// The bits of all lanes.
const ALL_BITS: Mask = (1 << LANES) - 1;

impl LaneMask {
    pub const NONE: LaneMask = LaneMask(0);
    pub const ALL: LaneMask = LaneMask(ALL_BITS);

    /// The mask of lanes whose flag is set: each flag is 0 or `u32::MAX` (only the top bit is read).
    #[inline(always)]
    pub fn from_flags(flags: [u32; LANES]) -> LaneMask {
        #[cfg(all(target_arch = "x86_64", target_feature = "avx"))]
        {
            // SAFETY: AVX is enabled for this build (the cfg), and the load reads the 32 bytes of
            // `flags`.
            unsafe {
                use std::arch::x86_64::{_mm256_loadu_ps, _mm256_movemask_ps};
                LaneMask(_mm256_movemask_ps(_mm256_loadu_ps(flags.as_ptr().cast())) as Mask)
            }
        }
        #[cfg(not(all(target_arch = "x86_64", target_feature = "avx")))]
        {
            LaneMask(flags.iter().enumerate().fold(0, |bits, (l, &flag)| bits | (flag >> 31) << l))
        }
    }

    #[inline(always)]
    pub fn any(self) -> bool {
        self.0 != 0
    }

    /// Whether every lane set in `self` is set in `other`.
    #[inline(always)]
    pub fn within(self, other: LaneMask) -> bool {
        self.0 & !other.0 == 0
    }

    #[inline(always)]
    pub fn bits(self) -> Mask {
        self.0
    }
}

impl std::ops::BitAnd for LaneMask {
    type Output = LaneMask;
    #[inline(always)]
    fn bitand(self, other: LaneMask) -> LaneMask {
        LaneMask(self.0 & other.0)
    }
}

impl std::ops::BitOr for LaneMask {
    type Output = LaneMask;
    #[inline(always)]
    fn bitor(self, other: LaneMask) -> LaneMask {
        LaneMask(self.0 | other.0)
    }
}

impl std::ops::BitOrAssign for LaneMask {
    #[inline(always)]
    fn bitor_assign(&mut self, other: LaneMask) {
        self.0 |= other.0;
    }
}

impl std::ops::BitAndAssign for LaneMask {
    #[inline(always)]
    fn bitand_assign(&mut self, other: LaneMask) {
        self.0 &= other.0;
    }
}

impl std::ops::Not for LaneMask {
    type Output = LaneMask;
    #[inline(always)]
    fn not(self) -> LaneMask {
        LaneMask(!self.0 & ALL_BITS)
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
