//! Forward kinematics of one chain for `LANES` configurations at once, in f32.
//!
//! The batch collision kernel needs every joint frame of both arms for each configuration of a
//! block. The chain is the same [`ArmChain`] as the f64 code (joint frames rotated so that each
//! joint moves about its local z), cast to f32. Fixed transforms whose rotation is a signed
//! permutation (URDF joints at multiples of 90°, the usual case) cost no multiplications.

// Lane loops index several arrays in step on purpose: that is the form LLVM vectorises.
#![allow(clippy::needless_range_loop)]

use crate::math::Frame;
use crate::model::ArmChain;
use crate::vector::{Lanes, LANES};

/// A frame per lane: rotation columns `x`, `y`, `z` and translation `t`, each (x, y, z).
#[derive(Clone, Copy, Debug)]
pub struct LaneFrame {
    pub axes: [[Lanes; 3]; 3],
    pub t: [Lanes; 3],
}

impl LaneFrame {
    pub const ZERO: LaneFrame = LaneFrame { axes: [[Lanes::ZERO; 3]; 3], t: [Lanes::ZERO; 3] };

    /// The same frame in every lane.
    pub fn constant(frame: &Frame) -> LaneFrame {
        let r = &frame.rotation;
        LaneFrame {
            axes: std::array::from_fn(|c| std::array::from_fn(|i| Lanes::splat(r[(i, c)] as f32))),
            t: std::array::from_fn(|i| Lanes::splat(frame.translation[i] as f32)),
        }
    }

    /// The world point of `local` (a point fixed in this frame), lane by lane.
    #[inline(always)]
    pub fn transform_point(&self, local: [f32; 3]) -> [Lanes; 3] {
        let mut out = [Lanes::ZERO; 3];
        for (i, axis) in out.iter_mut().enumerate() {
            let (x, y, z, t) = (&self.axes[0][i].0, &self.axes[1][i].0, &self.axes[2][i].0, &self.t[i].0);
            for l in 0..LANES {
                axis.0[l] = x[l].mul_add(local[0], y[l].mul_add(local[1], z[l].mul_add(local[2], t[l])));
            }
        }
        out
    }

    /// Composes with a fixed transform on the right.
    #[inline(always)]
    pub fn then(&self, fixed: &FixedTransform) -> LaneFrame {
        let mut out = LaneFrame::ZERO;
        self.then_into(fixed, &mut out);
        out
    }

    /// `out = self · fixed`, written in place (frames are 768 bytes: copies cost).
    #[inline(always)]
    pub fn then_into(&self, fixed: &FixedTransform, out: &mut LaneFrame) {
        // URDF offsets are mostly along one axis: skip the zero components (the branches depend
        // on the constant only, so they predict perfectly).
        let p = fixed.translation;
        out.t = self.t;
        for (k, &offset) in p.iter().enumerate() {
            if offset != 0.0 {
                for i in 0..3 {
                    let axis = &self.axes[k][i].0;
                    for l in 0..LANES {
                        out.t[i].0[l] = axis[l].mul_add(offset, out.t[i].0[l]);
                    }
                }
            }
        }
        match &fixed.rotation {
            FixedRotation::Identity => out.axes = self.axes,
            FixedRotation::SignedPermutation(columns) => {
                // A multiplication by the stored sign, even where it is 1: had LLVM known that, it
                // would copy the column with unaligned moves that straddle the lanes just written,
                // and stall store forwarding (a fifth of the forward kinematics went there).
                for (c, &(from, sign)) in columns.iter().enumerate() {
                    for i in 0..3 {
                        for l in 0..LANES {
                            out.axes[c][i].0[l] = sign * self.axes[from][i].0[l];
                        }
                    }
                }
            }
            FixedRotation::General(r) => {
                for c in 0..3 {
                    for i in 0..3 {
                        let (x, y, z) = (&self.axes[0][i].0, &self.axes[1][i].0, &self.axes[2][i].0);
                        for l in 0..LANES {
                            out.axes[c][i].0[l] = x[l].mul_add(r[c][0], y[l].mul_add(r[c][1], z[l] * r[c][2]));
                        }
                    }
                }
            }
        }
    }
}

#[derive(Clone, Debug)]
enum FixedRotation {
    Identity,
    /// Column c of the product is column `from` of the left frame times the sign (±1).
    SignedPermutation([(usize, f32); 3]),
    /// Columns of the rotation.
    General([[f32; 3]; 3]),
}

/// A constant transform, with its rotation's structure found once so that composing with it
/// skips the multiplications by 0 and ±1.
#[derive(Clone, Debug)]
pub struct FixedTransform {
    rotation: FixedRotation,
    translation: [f32; 3],
}

impl FixedTransform {
    pub fn new(frame: &Frame) -> Self {
        let r = &frame.rotation;
        let near = |a: f64, b: f64| (a - b).abs() < 1e-12;
        let mut columns = [(0usize, false); 3];
        let mut permutation = true;
        for (c, column) in columns.iter_mut().enumerate() {
            let hit = (0..3).find(|&k| near(r[(k, c)].abs(), 1.0));
            match hit {
                Some(k) if (0..3).all(|i| i == k || near(r[(i, c)], 0.0)) => *column = (k, r[(k, c)] < 0.0),
                _ => permutation = false,
            }
        }
        let rotation = if !permutation {
            FixedRotation::General(std::array::from_fn(|c| std::array::from_fn(|i| r[(i, c)] as f32)))
        } else if columns == [(0, false), (1, false), (2, false)] {
            FixedRotation::Identity
        } else {
            FixedRotation::SignedPermutation(columns.map(|(from, negate)| (from, if negate { -1.0 } else { 1.0 })))
        };
        Self { rotation, translation: std::array::from_fn(|i| frame.translation[i] as f32) }
    }
}

#[derive(Clone, Debug)]
struct LaneJoint {
    pre: FixedTransform,
    prismatic: bool,
}

/// An [`ArmChain`] compiled for lane evaluation.
#[derive(Clone, Debug)]
pub struct LaneChain {
    /// Base pose composed with the first joint's fixed transform: constant for every lane.
    first: LaneFrame,
    first_prismatic: bool,
    rest: Vec<LaneJoint>,
    tcp_offset: FixedTransform,
}

impl LaneChain {
    pub fn new(chain: &ArmChain) -> Self {
        let first = chain.joints.first().map_or(chain.base_pose, |j| chain.base_pose.compose(&j.pre));
        Self {
            first: LaneFrame::constant(&first),
            first_prismatic: chain.joints.first().is_some_and(|j| j.prismatic),
            rest: chain.joints.iter().skip(1).map(|j| LaneJoint { pre: FixedTransform::new(&j.pre), prismatic: j.prismatic }).collect(),
            tcp_offset: FixedTransform::new(&chain.tcp_offset),
        }
    }

    pub fn dof(&self) -> usize {
        self.rest.len() + 1
    }

    /// Fills `frames[j]` with the world frame of joint j after its motion, for the lanes of `q`
    /// (`q[j]` holds joint j of every lane). A chain without joints is not compiled.
    #[inline]
    pub fn forward_kinematics(&self, q: &[Lanes], frames: &mut [LaneFrame]) {
        debug_assert!(q.len() == self.dof() && frames.len() == self.dof());
        frames[0] = self.first;
        move_in_place(&mut frames[0], self.first_prismatic, &q[0]);
        for j in 1..self.dof() {
            let (done, rest) = frames.split_at_mut(j);
            let joint = &self.rest[j - 1];
            done[j - 1].then_into(&joint.pre, &mut rest[0]);
            move_in_place(&mut rest[0], joint.prismatic, &q[j]);
        }
    }

    /// The TCP frame, from the last joint's frame.
    #[inline]
    pub fn tcp(&self, last: &LaneFrame) -> LaneFrame {
        last.then(&self.tcp_offset)
    }
}

/// Moves `frame` by the joint value `value` about (or along) its z axis.
#[inline(always)]
fn move_in_place(frame: &mut LaneFrame, prismatic: bool, value: &Lanes) {
    if prismatic {
        for i in 0..3 {
            frame.t[i] = frame.axes[2][i].mul_add(*value, frame.t[i]);
        }
    } else {
        let (sin, cos) = value.sin_cos();
        for i in 0..3 {
            let (x, y) = (frame.axes[0][i].0, frame.axes[1][i].0);
            for l in 0..LANES {
                frame.axes[0][i].0[l] = x[l].mul_add(cos.0[l], y[l] * sin.0[l]);
                frame.axes[1][i].0[l] = y[l].mul_add(cos.0[l], -(x[l] * sin.0[l]));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{forward_kinematics, ChainData};
    use crate::model::Robot;
    use rand::{RngExt, SeedableRng};
    use std::path::PathBuf;

    #[test]
    fn lanes_match_f64_forward_kinematics() {
        let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../python/twohands/robots/dual_lwa4d");
        let robot = Robot::from_files(None, &dir.join("robot.yaml"), &[]).expect("shipped robot");
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for arm in &robot.arms {
            let chain = &arm.chain;
            let lanes = LaneChain::new(chain);
            let mut data = ChainData::new(chain);
            let mut frames = vec![LaneFrame::ZERO; chain.dof()];
            for _ in 0..200 {
                let q: Vec<Vec<f64>> = (0..LANES)
                    .map(|_| (0..chain.dof()).map(|j| chain.sample_lower[j] + (chain.sample_upper[j] - chain.sample_lower[j]) * rng.random::<f64>()).collect())
                    .collect();
                let q_lanes: Vec<Lanes> = (0..chain.dof()).map(|j| Lanes(std::array::from_fn(|l| q[l][j] as f32))).collect();
                lanes.forward_kinematics(&q_lanes, &mut frames);
                let tcp = lanes.tcp(&frames[chain.dof() - 1]);
                for (l, q_l) in q.iter().enumerate() {
                    forward_kinematics(chain, &mut data, q_l);
                    for (j, frame) in data.joint_frames.iter().enumerate() {
                        for i in 0..3 {
                            assert!((frames[j].t[i].0[l] as f64 - frame.translation[i]).abs() < 2e-6);
                            for c in 0..3 {
                                assert!((frames[j].axes[c][i].0[l] as f64 - frame.rotation[(i, c)]).abs() < 2e-6);
                            }
                        }
                    }
                    for i in 0..3 {
                        assert!((tcp.t[i].0[l] as f64 - data.tcp.translation[i]).abs() < 2e-6);
                    }
                }
            }
        }
    }
}
