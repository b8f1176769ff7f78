//! Clearance tables for link pairs of one arm that sit one or two joints apart.
//!
//! Such links face each other across a joint: their sphere covers overlap in most poses although
//! the true geometry rarely touches, so sphere tests cannot clear them. Their relative pose
//! depends only on the (at most two) joints between them, so the true clearance is tabulated
//! once over those joints' ranges. A query takes the nearest grid node: the clearance there,
//! less the most the geometry can move within half a grid step (a Lipschitz bound: each joint k
//! moves the far link by at most its lever arm L_k per radian), is a certified lower bound on the
//! clearance at the query. Where that bound is positive the pair is free. Cells in the band
//! where it is not, but the pair may still be apart, are refined into sub-cells with a smaller
//! slack; where neither decides, the exact test does.
//!
//! Motion sweeps ask more: that the pair is apart over a whole box of joint values around the
//! query. The nearest node's clearance, stored rounded down, answers that with the same
//! Lipschitz bound over half a step plus the box.

// Lane loops index several arrays in step on purpose: that is the form LLVM vectorises.
#![allow(clippy::needless_range_loop)]

use parry3d_f64::shape::SharedShape;
use rayon::prelude::*;

use super::bodies::{lever, Extent, MovingBody};
use super::contact::bounded_distance;
use super::shapes::parry_pose;
use crate::kinematics::{forward_kinematics, ChainData};
use crate::model::Robot;
use crate::vector::{lane_indices, LaneMask, Lanes, LANES};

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
    /// A bit per node (row-major over `joints`): whether the node's half-step neighbourhood is
    /// certified clear. Bits, so that a two-joint table stays 32 KiB and in cache.
    certified: Vec<u32>,
    /// Per node, the exact clearance at the node rounded down to a multiple of [`CLEARANCE_UNIT`]
    /// of the slack (saturating), for sweeps, which certify a wider neighbourhood.
    clearance: Vec<u32>,
    /// Per joint: the most the link moves per grid step of that joint (lever × step), in metres.
    step_motion: Vec<f32>,
    /// Per node, for nodes whose cell is neither certified nor surely in contact: a bit per
    /// sub-cell of a grid `REFINE` times finer along each joint (row-major), whose slack is
    /// `REFINE` times smaller. Empty for a table over no joints.
    refined: Vec<u16>,
    pub slack: f64,
}

/// Clearances are stored in units of this share of the slack.
const CLEARANCE_UNIT: f64 = 1.0 / 8.0;

/// Sub-cells per joint in a refined cell: the band of clearances that no lookup decides shrinks
/// by this factor. 3 settles 4% of free configurations of the default robot in f64 (2: 6%,
/// 4: 3.4%, none: 10%) and builds its tables in 0.4 s (2: 0.3 s, 4: 0.7 s).
const REFINE: usize = 3;

impl PairTable {
    /// Whether the table proves the pair apart at the arm configuration `q_arm`.
    #[inline]
    pub fn certifies(&self, q_arm: &[f64]) -> bool {
        let (mut index, mut sub) = (0, 0);
        for (k, &joint) in self.joints.iter().enumerate() {
            let t = (q_arm[joint] - self.lower[k]) * self.inverse_step[k];
            let node = t.round();
            if !(node >= 0.0 && node < self.counts[k] as f64) {
                return false;
            }
            index = index * self.counts[k] + node as usize;
            sub = sub * REFINE + sub_cell((t - node) as f32);
        }
        self.certified[index / 32] >> (index % 32) & 1 == 1 || self.refined.get(index).is_some_and(|bits| bits >> sub & 1 == 1)
    }

    /// Lanes the table proves apart; `q_arm[j]` holds the arm's joint j of every lane. With a
    /// `sweep` (per-lane half-widths h and the arm's joint rates), lane l is proven apart over every
    /// configuration within h_l · rate_j of `q_arm` in each joint j: the clearance at the nearest
    /// node must exceed the most the link can move from there, half a step plus that range.
    #[inline]
    pub fn certifies_lanes(&self, q_arm: &[Lanes], sweep: Option<(&Lanes, &[f32])>) -> LaneMask {
        // The node index is built in f32, exact below 2^24 nodes, and converted once.
        let mut position = [0f32; LANES];
        let mut inside = [true; LANES];
        let mut reach = [0f32; LANES];
        for (k, &joint) in self.joints.iter().enumerate() {
            let (lower, inverse_step, count) = (self.lower[k] as f32, self.inverse_step[k] as f32, self.counts[k] as f32);
            for l in 0..LANES {
                let node = ((q_arm[joint].0[l] - lower) * inverse_step).round_ties_even();
                inside[l] &= (node >= 0.0) & (node < count);
                // Clamped into [0, count − 1] (plain compares: one instruction each); out-of-grid
                // lanes are not certified.
                let node = if node < 0.0 { 0.0 } else { node };
                let node = if node > count - 1.0 { count - 1.0 } else { node };
                position[l] = position[l].mul_add(count, node);
            }
            if let Some((half_width, rates)) = sweep {
                let per_radian = self.step_motion[k] * inverse_step * rates[joint];
                for l in 0..LANES {
                    reach[l] += half_width.0[l] * per_radian;
                }
            }
        }
        let index = lane_indices(position);
        // Gathers, written so that they vectorise: indices are clamped into the tables, which
        // lets LLVM drop the bounds checks.
        // Where every lane asks for the same node (a single configuration), one load replaces
        // the gather, which costs a few times more.
        let uniform = LaneMask::from_flags(std::array::from_fn(|l| if index[l] == index[0] { u32::MAX } else { 0 })) == LaneMask::ALL;
        let gather = |table: &[u32], shift: u32| -> [u32; LANES] {
            let last_word = table.len() - 1;
            if uniform {
                [table[((index[0] >> shift) as usize).min(last_word)]; LANES]
            } else {
                std::array::from_fn(|l| table[((index[l] >> shift) as usize).min(last_word)])
            }
        };
        let words = gather(&self.certified, 5);
        let mut out = [0u32; LANES];
        for l in 0..LANES {
            out[l] = if inside[l] & (reach[l] <= 0.0) & ((words[l] >> (index[l] & 31)) & 1 == 1) { u32::MAX } else { 0 };
        }
        if sweep.is_some() {
            let (unit, slack) = ((self.slack * CLEARANCE_UNIT) as f32, self.slack as f32);
            let words = gather(&self.clearance, 2);
            for l in 0..LANES {
                let byte = (words[l] >> ((index[l] & 3) * 8)) & 0xff;
                if inside[l] & (reach[l] > 0.0) & (byte as f32 * unit > slack + reach[l]) {
                    out[l] = u32::MAX;
                }
            }
        }
        // Single configurations that the coarse cell leaves open fall back on its refinement
        // (rarely: the sub-cell is found only then).
        let refine: [bool; LANES] = std::array::from_fn(|l| out[l] == 0 && inside[l] && reach[l] <= 0.0);
        if !self.refined.is_empty() && refine != [false; LANES] {
            for l in 0..LANES {
                if refine[l] {
                    let mut sub = 0;
                    for (k, &joint) in self.joints.iter().enumerate() {
                        let t = (q_arm[joint].0[l] - self.lower[k] as f32) * self.inverse_step[k] as f32;
                        sub = sub * REFINE + sub_cell(t - t.round_ties_even());
                    }
                    if self.refined[index[l] as usize] >> sub & 1 == 1 {
                        out[l] = u32::MAX;
                    }
                }
            }
        }
        LaneMask::from_flags(out)
    }
}

/// The sub-cell, 0..REFINE, of an offset in [−½, ½] from the nearest node (in grid steps).
#[inline(always)]
fn sub_cell(offset: f32) -> usize {
    (((offset + 0.5) * REFINE as f32) as usize).min(REFINE - 1)
}

fn pack_bits(flags: &[bool]) -> Vec<u32> {
    let mut words = vec![0u32; flags.len().div_ceil(32)];
    for (i, _) in flags.iter().enumerate().filter(|(_, &f)| f) {
        words[i / 32] |= 1 << (i % 32);
    }
    words
}

fn pack_bytes(bytes: &[u8]) -> Vec<u32> {
    bytes.chunks(4).map(|chunk| chunk.iter().rev().fold(0, |word, &b| word << 8 | b as u32)).collect()
}

/// Exact distance between two moving bodies with the given anchor frames.
pub(super) fn body_distance(a: &MovingBody, frame_a: &crate::math::Frame, b: &MovingBody, frame_b: &crate::math::Frame) -> f64 {
    parts_distance(&a.parry_parts, frame_a, &b.parry_parts, frame_b)
}

/// A lower bound of the distance between two moving bodies: that of their parts' convex hulls.
fn hull_distance(a: &MovingBody, frame_a: &crate::math::Frame, b: &MovingBody, frame_b: &crate::math::Frame) -> f64 {
    parts_distance(&a.hull_parts, frame_a, &b.hull_parts, frame_b)
}

fn parts_distance(
    a: &[(SharedShape, crate::math::Frame)],
    frame_a: &crate::math::Frame,
    b: &[(SharedShape, crate::math::Frame)],
    frame_b: &crate::math::Frame,
) -> f64 {
    let mut best = f64::INFINITY;
    for (sa, la) in a {
        let pose_a = parry_pose(&frame_a.compose(la));
        for (sb, lb) in b {
            let d = bounded_distance(&pose_a, sa, &parry_pose(&frame_b.compose(lb)), sb, f64::INFINITY);
            best = best.min(d);
        }
    }
    best
}

type CacheKey = (String, Vec<(usize, usize)>, Vec<u64>, u64, usize);

/// Tables already built in this process, by robot, pairs, extents and settings: building one
/// takes a few hundred thousand exact distance queries.
static CACHE: std::sync::Mutex<Vec<(CacheKey, std::sync::Arc<Vec<PairTable>>)>> = std::sync::Mutex::new(Vec::new());

/// As [`build_pair_tables`], reusing the tables of an identical earlier call in this process.
pub(super) fn cached_pair_tables(
    robot: &Robot,
    moving: &[MovingBody],
    pairs: &[(usize, usize)],
    extents: &[Extent],
    settings: &PairTableSettings,
) -> std::sync::Arc<Vec<PairTable>> {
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
pub(super) fn build_pair_tables(
    robot: &Robot,
    moving: &[MovingBody],
    pairs: &[(usize, usize)],
    extents: &[Extent],
    settings: &PairTableSettings,
) -> Vec<PairTable> {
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
            // Lane lookups index nodes in f32, exact below 2^24.
            let max_nodes = settings.max_nodes.min(1 << 24);
            if total > max_nodes {
                let grow = (total as f64 / max_nodes as f64).powf(1.0 / dims) * 1.01;
                steps.iter_mut().for_each(|h| *h *= grow);
            }
            let counts: Vec<usize> = ranges.iter().zip(&steps).map(|((lo, hi), h)| ((hi - lo) / h).ceil() as usize + 1).collect();
            let slack: f64 = levers.iter().zip(&steps).map(|(l, h)| l * h / 2.0).sum();
            let nodes: usize = counts.iter().product();
            let reference: Vec<f64> = (0..chain.dof()).map(|j| 0.0f64.clamp(chain.sample_lower[j], chain.sample_upper[j])).collect();
            // The exact clearance at `offsets` (in grid steps, per joint) from a node.
            let clearance_at = |data: &mut ChainData, q: &mut Vec<f64>, node: usize, offsets: &[f64]| {
                let mut rest = node;
                for k in (0..joints.len()).rev() {
                    q[joints[k]] = ranges[k].0 + ((rest % counts[k]) as f64 + offsets[k]) * steps[k];
                    rest /= counts[k];
                }
                forward_kinematics(chain, data, q);
                hull_distance(&moving[a], &data.joint_frames[ja], &moving[b], &data.joint_frames[jb])
            };
            let zero = vec![0.0; joints.len()];
            let sub_cells = REFINE.pow(joints.len() as u32);
            let unit = slack * CLEARANCE_UNIT;
            let cells: Vec<(bool, u8, u16)> = (0..nodes)
                .into_par_iter()
                .map_init(
                    || (ChainData::new(chain), reference.clone(), vec![0.0; joints.len()]),
                    |(data, q, offsets), node| {
                        // Kept clear of the f32 kernel's own round-off.
                        let d = clearance_at(data, q, node, &zero) - 2e-5;
                        let stored = (d / unit).floor().clamp(0.0, 255.0) as u8;
                        if d - slack > 0.0 {
                            return (true, stored, 0);
                        }
                        if joints.is_empty() || d + slack <= 0.0 {
                            return (false, stored, 0);
                        }
                        let mut bits = 0u16;
                        for cell in 0..sub_cells {
                            let mut rest = cell;
                            for k in (0..joints.len()).rev() {
                                offsets[k] = ((rest % REFINE) as f64 + 0.5) / REFINE as f64 - 0.5;
                                rest /= REFINE;
                            }
                            if clearance_at(data, q, node, offsets) - slack / REFINE as f64 - 2e-5 > 0.0 {
                                bits |= 1 << cell;
                            }
                        }
                        (false, stored, bits)
                    },
                )
                .collect();
            let certified: Vec<bool> = cells.iter().map(|c| c.0).collect();
            let clearance = pack_bytes(&cells.iter().map(|c| c.1).collect::<Vec<u8>>());
            let refined = if joints.is_empty() { Vec::new() } else { cells.iter().map(|c| c.2).collect() };
            PairTable {
                a,
                b,
                arm,
                lower: ranges.iter().map(|r| r.0).collect(),
                inverse_step: steps.iter().map(|h| 1.0 / h).collect(),
                counts,
                joints,
                certified: pack_bits(&certified),
                clearance,
                step_motion: levers.iter().zip(&steps).map(|(l, h)| (l * h * (1.0 + 1e-6)) as f32).collect(),
                refined,
                slack,
            }
        })
        .collect()
}
