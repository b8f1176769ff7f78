//! Clearance tables for link pairs of one arm that sit one or two joints apart.
//!
//! Such links face each other across a joint: their sphere covers overlap in most poses although
//! the true geometry rarely touches, so sphere tests cannot clear them. Their relative pose
//! depends only on the (at most two) joints between them, so the true clearance is tabulated
//! once over those joints' ranges. A query takes the nearest grid node: the clearance there,
//! less the most the geometry can move within half a grid step (a Lipschitz bound: each joint k
//! moves the far link by at most its lever arm L_k per radian), is a certified lower bound on the
//! clearance at the query. Where that bound is positive the pair is free; elsewhere the exact
//! test decides.

// Lane loops index several arrays in step on purpose: that is the form LLVM vectorises.
#![allow(clippy::needless_range_loop)]

use rayon::prelude::*;

use super::checker::MovingBody;
use super::shapes::parry_pose;
use crate::kinematics::{forward_kinematics, ArmChain, ChainData};
use crate::model::Robot;
use crate::vector::{LaneMask, Lanes, LANES};

/// How tables are sized.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairTableSettings {
    /// Clearance given up to the grid (the Lipschitz bound over half a step), in metres.
    pub slack: f64,
    /// Most grid nodes per table; the slack grows when a pair would need more.
    pub max_nodes: usize,
}

impl Default for PairTableSettings {
    fn default() -> Self {
        Self { slack: 0.002, max_nodes: 262_144 }
    }
}

/// One pair's table over the joints between its links (none, one or two of them).
#[derive(Clone, Debug)]
pub struct PairTable {
    /// Indices of the two bodies among the checker's moving bodies.
    pub a: usize,
    pub b: usize,
    pub arm: usize,
    /// Chain joints of the arm that the pair depends on, and their grids.
    joints: Vec<usize>,
    lower: Vec<f64>,
    inverse_step: Vec<f64>,
    counts: Vec<usize>,
    /// Certified clearance of each node's half-step neighbourhood (row-major over `joints`).
    clearance: Vec<f32>,
    pub slack: f64,
}

impl PairTable {
    /// Whether the table proves the pair apart at the arm configuration `q_arm`.
    #[inline]
    pub fn certifies(&self, q_arm: &[f64]) -> bool {
        let mut index = 0;
        for (k, &joint) in self.joints.iter().enumerate() {
            let t = (q_arm[joint] - self.lower[k]) * self.inverse_step[k];
            let node = t.round();
            if !(node >= 0.0 && node < self.counts[k] as f64) {
                return false;
            }
            index = index * self.counts[k] + node as usize;
        }
        self.clearance[index] > 0.0
    }

    /// Lanes the table proves apart; `q_arm[j]` holds the arm's joint j of every lane.
    #[inline]
    pub fn certifies_lanes(&self, q_arm: &[Lanes]) -> LaneMask {
        let mut index = [0u32; LANES];
        let mut inside = [true; LANES];
        for (k, &joint) in self.joints.iter().enumerate() {
            let (lower, inverse_step, count) = (self.lower[k] as f32, self.inverse_step[k] as f32, self.counts[k] as f32);
            for l in 0..LANES {
                let node = ((q_arm[joint].0[l] - lower) * inverse_step).round_ties_even();
                inside[l] &= (node >= 0.0) & (node < count);
                // Clamped into [0, count − 1], so the cast is exact; out-of-grid lanes are not certified.
                let node = node.max(0.0).min(count - 1.0) as u32;
                index[l] = index[l] * self.counts[k] as u32 + node;
            }
        }
        let mut out = [0u32; LANES];
        for l in 0..LANES {
            out[l] = if inside[l] && self.clearance[index[l] as usize] > 0.0 { u32::MAX } else { 0 };
        }
        LaneMask(out)
    }
}

/// Exact distance between two moving bodies with the given anchor frames.
pub(super) fn body_distance(a: &MovingBody, frame_a: &crate::math::Frame, b: &MovingBody, frame_b: &crate::math::Frame) -> f64 {
    let mut best = f64::INFINITY;
    for (sa, la) in &a.parry_parts {
        let pose_a = parry_pose(&frame_a.compose(la));
        for (sb, lb) in &b.parry_parts {
            let d = parry3d_f64::query::distance(&pose_a, &**sa, &parry_pose(&frame_b.compose(lb)), &**sb).map(|d| d.distance).unwrap_or(0.0);
            best = best.min(d);
        }
    }
    best
}

/// How far a body reaches from its anchor frame: from the z axis (`radial`) and from the origin
/// (`full`), measured on its sphere cover, which holds the geometry.
#[derive(Clone, Copy, Debug)]
pub(super) struct Extent {
    pub radial: f64,
    pub full: f64,
}

/// Lever arm of joint `k` over the body on joint `jb`: a bound on how far any of its points
/// moves per radian of joint k. The body's own joint turns it about its z axis, so only the
/// radial extent counts; an earlier joint's axis passes through that joint's origin, which is at
/// most the links in between away.
fn lever(chain: &ArmChain, k: usize, jb: usize, extent: Extent) -> f64 {
    if chain.joints[k].prismatic {
        return 1.0;
    }
    if k == jb {
        return extent.radial;
    }
    let links: f64 = chain.joints[k + 1..=jb].iter().map(|j| j.pre.translation.norm()).sum();
    links + extent.full
}

type CacheKey = (String, Vec<(usize, usize)>, Vec<u64>, u64, usize);

/// Tables already built in this process, by robot, pairs, extents and settings: building one
/// takes a few hundred thousand exact distance queries.
static CACHE: std::sync::Mutex<Vec<(CacheKey, std::sync::Arc<Vec<PairTable>>)>> = std::sync::Mutex::new(Vec::new());

/// As [`build_pair_tables`], reusing the tables of an identical earlier call in this process.
pub(super) fn cached_pair_tables(robot: &Robot, moving: &[MovingBody], pairs: &[(usize, usize)], extents: &[Extent], settings: &PairTableSettings) -> std::sync::Arc<Vec<PairTable>> {
    let key: CacheKey = (
        robot.hash.clone(),
        pairs.to_vec(),
        extents.iter().flat_map(|e| [e.radial.to_bits(), e.full.to_bits()]).collect(),
        settings.slack.to_bits(),
        settings.max_nodes,
    );
    if let Ok(cache) = CACHE.lock() {
        if let Some((_, tables)) = cache.iter().find(|(k, _)| *k == key) {
            return tables.clone();
        }
    }
    let tables = std::sync::Arc::new(build_pair_tables(robot, moving, pairs, extents, settings));
    if let Ok(mut cache) = CACHE.lock() {
        // A handful of robots per process at most; keep the newest few.
        if cache.len() >= 8 {
            cache.remove(0);
        }
        cache.push((key, tables.clone()));
    }
    tables
}

/// Tables for the checked pairs of one arm whose links are at most two joints apart.
pub(super) fn build_pair_tables(robot: &Robot, moving: &[MovingBody], pairs: &[(usize, usize)], extents: &[Extent], settings: &PairTableSettings) -> Vec<PairTable> {
    let candidates: Vec<(usize, usize)> = pairs
        .iter()
        .copied()
        .filter(|&(a, b)| moving[a].arm == moving[b].arm && moving[a].joint.abs_diff(moving[b].joint) <= 2)
        .map(|(a, b)| if moving[a].joint <= moving[b].joint { (a, b) } else { (b, a) })
        .collect();
    candidates
        .par_iter()
        .map(|&(a, b)| {
            let arm = moving[a].arm;
            let chain = &robot.arms[arm].chain;
            let (ja, jb) = (moving[a].joint, moving[b].joint);
            let joints: Vec<usize> = (ja + 1..=jb).collect();
            let levers: Vec<f64> = joints.iter().map(|&k| lever(chain, k, jb, extents[b])).collect();
            let ranges: Vec<(f64, f64)> = joints.iter().map(|&k| (chain.sample_lower[k], chain.sample_upper[k])).collect();
            // Split the slack evenly over the joints: L_k · h_k / 2 = slack / dims.
            let dims = joints.len().max(1) as f64;
            let mut steps: Vec<f64> = levers.iter().map(|l| 2.0 * settings.slack / (dims * l)).collect();
            let count = |steps: &[f64]| ranges.iter().zip(steps).map(|((lo, hi), h)| ((hi - lo) / h).ceil() as usize + 1).product::<usize>();
            let total = count(&steps);
            if total > settings.max_nodes {
                let grow = (total as f64 / settings.max_nodes as f64).powf(1.0 / dims) * 1.01;
                steps.iter_mut().for_each(|h| *h *= grow);
            }
            let counts: Vec<usize> = ranges.iter().zip(&steps).map(|((lo, hi), h)| ((hi - lo) / h).ceil() as usize + 1).collect();
            let slack: f64 = levers.iter().zip(&steps).map(|(l, h)| l * h / 2.0).sum();
            let nodes: usize = counts.iter().product();
            let reference: Vec<f64> = (0..chain.dof()).map(|j| 0.0f64.clamp(chain.sample_lower[j], chain.sample_upper[j])).collect();
            let clearance: Vec<f32> = (0..nodes)
                .into_par_iter()
                .map_init(
                    || (ChainData::new(chain), reference.clone()),
                    |(data, q), node| {
                        let mut rest = node;
                        for k in (0..joints.len()).rev() {
                            q[joints[k]] = ranges[k].0 + (rest % counts[k]) as f64 * steps[k];
                            rest /= counts[k];
                        }
                        forward_kinematics(chain, data, q);
                        let d = body_distance(&moving[a], &data.joint_frames[ja], &moving[b], &data.joint_frames[jb]);
                        // Round down in f32, and keep clear of the f32 kernel's own round-off.
                        (d - slack - 2e-5) as f32
                    },
                )
                .collect();
            PairTable {
                a,
                b,
                arm,
                lower: ranges.iter().map(|r| r.0).collect(),
                inverse_step: steps.iter().map(|h| 1.0 / h).collect(),
                counts,
                joints,
                clearance,
                slack,
            }
        })
        .collect()
}
