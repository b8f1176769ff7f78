//! Building the map: random joint samples per arm, binned by TCP voxel.
//!
//! Samples come in fixed-size chunks, each with its own seeded generator, and
//! voxels accumulate integers (counts, fixed-point manipulability sums, direction
//! bits). The map therefore depends only on the seed, not on the thread count or
//! on how the work was split into calls.

use std::sync::Arc;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use super::directions::DirectionBins;
use super::grid::VoxelGrid;
use super::map::{ArmReach, ReachMap};
use crate::kinematics::{manipulability, ChainData};
use crate::model::ArmChain;
use crate::model::Robot;
use crate::{Error, Result};

/// Samples per seeded chunk.
pub const CHUNK_SAMPLES: usize = 4096;

/// Fixed-point scale of the manipulability sums: 2^32 units per unit of manipulability.
const FIXED_POINT: f64 = 4_294_967_296.0;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReachSettings {
    /// Voxel edge in metres.
    pub resolution: f64,
    pub samples_per_arm: usize,
    pub seed: u64,
}

impl Default for ReachSettings {
    fn default() -> Self {
        Self { resolution: 0.03, samples_per_arm: 4_000_000, seed: 0 }
    }
}

/// Decides which sampled configurations count, e.g. leaving out self-collisions.
pub trait SampleFilter: Send + Sync {
    /// Per-thread scratch space, handed back to every `keep` call of that thread.
    fn workspace(&self) -> Box<dyn std::any::Any + Send> {
        Box::new(())
    }
    /// `keep[i]` = row i of `configurations` (`keep.len()` rows of arm `arm`'s joint values,
    /// within its sampling limits) counts. Called with whole chunks, so that a filter can check
    /// them in batches.
    fn keep(&self, workspace: &mut dyn std::any::Any, arm: usize, configurations: &[f64], keep: &mut [bool]);
    /// Short description for reports and the map's metadata.
    fn describe(&self) -> String;
}

/// Keeps every sample.
pub struct KeepAll;

impl SampleFilter for KeepAll {
    fn keep(&self, _: &mut dyn std::any::Any, _: usize, _: &[f64], keep: &mut [bool]) {
        keep.fill(true);
    }
    fn describe(&self) -> String {
        "none".into()
    }
}

/// One voxel's running totals, kept together so that a sample touches one cache line.
#[derive(Clone, Copy, Default)]
struct VoxelTotals {
    sum: u64,
    directions: u64,
    count: u32,
}

struct Accumulator {
    voxels: Vec<VoxelTotals>,
    rejected: u64,
}

impl Accumulator {
    fn new(voxels: usize) -> Self {
        Self { voxels: vec![VoxelTotals::default(); voxels], rejected: 0 }
    }
}

/// The seeded sample stream of one chunk: uniform joint values within the sampling limits.
struct ChunkSampler {
    rng: ChaCha8Rng,
    samples: usize,
}

impl ChunkSampler {
    fn new(settings: &ReachSettings, arm: usize, chunk: usize) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(mix(settings.seed, arm, chunk)),
            samples: CHUNK_SAMPLES.min(settings.samples_per_arm.saturating_sub(chunk * CHUNK_SAMPLES)),
        }
    }

    /// The chunk's samples, row-major (`dof` values per row), into `out[..samples × dof]`.
    fn fill<'a>(&mut self, chain: &ArmChain, out: &'a mut [f64]) -> &'a [f64] {
        let rows = &mut out[..self.samples * chain.dof()];
        for row in rows.chunks_exact_mut(chain.dof()) {
            for (j, value) in row.iter_mut().enumerate() {
                *value = chain.sample_lower[j] + (chain.sample_upper[j] - chain.sample_lower[j]) * self.rng.random::<f64>();
            }
        }
        rows
    }
}

pub struct ReachBuilder {
    robot: Arc<Robot>,
    settings: ReachSettings,
    grid: VoxelGrid,
    bins: DirectionBins,
    filter: Arc<dyn SampleFilter>,
    /// Per arm, one accumulator per worker.
    accumulators: [Vec<Accumulator>; 2],
    chunks_done: [usize; 2],
}

/// A conservative bound of the TCP's distance from the first joint, and that joint's world position.
fn reach_sphere(chain: &ArmChain) -> (nalgebra::Vector3<f64>, f64) {
    let first = chain.base_pose.compose(&chain.joints[0].pre).translation;
    let mut radius: f64 = chain.joints.iter().skip(1).map(|j| j.pre.translation.norm()).sum();
    radius += chain.tcp_offset.translation.norm();
    for (i, joint) in chain.joints.iter().enumerate() {
        if joint.prismatic {
            radius += chain.sample_lower[i].abs().max(chain.sample_upper[i].abs());
        }
    }
    (first, radius)
}

fn mix(seed: u64, arm: usize, chunk: usize) -> u64 {
    // splitmix64 over the three inputs: decorrelates neighbouring chunks.
    let mut z = seed ^ ((arm as u64) << 56) ^ (chunk as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl ReachBuilder {
    pub fn new(robot: Arc<Robot>, settings: ReachSettings, filter: Arc<dyn SampleFilter>) -> Result<Self> {
        if settings.samples_per_arm == 0 {
            return Err(Error::invalid("samples", "must be at least 1"));
        }
        let mut lower = [f64::INFINITY; 3];
        let mut upper = [f64::NEG_INFINITY; 3];
        for arm in &robot.arms {
            let (centre, radius) = reach_sphere(&arm.chain);
            for a in 0..3 {
                lower[a] = lower[a].min(centre[a] - radius - settings.resolution);
                upper[a] = upper[a].max(centre[a] + radius + settings.resolution);
            }
        }
        let grid = VoxelGrid::covering(lower, upper, settings.resolution)?;
        let workers = rayon::current_num_threads().max(1);
        let accumulators = [(); 2].map(|_| (0..workers).map(|_| Accumulator::new(grid.len())).collect());
        Ok(Self { robot, settings, grid, bins: DirectionBins::new(), filter, accumulators, chunks_done: [0; 2] })
    }

    pub fn grid(&self) -> &VoxelGrid {
        &self.grid
    }

    pub fn total_chunks(&self) -> usize {
        self.settings.samples_per_arm.div_ceil(CHUNK_SAMPLES)
    }

    pub fn dof(&self, arm: usize) -> usize {
        self.robot.arms[arm].chain.dof()
    }

    pub fn chunks_done(&self, arm: usize) -> usize {
        self.chunks_done[arm]
    }

    /// The configurations that chunk `chunk` of `arm` samples (row-major, dof per row), for
    /// checking the map against an independent binning of the very same samples.
    pub fn chunk_configurations(&self, arm: usize, chunk: usize) -> Vec<f64> {
        let chain = &self.robot.arms[arm].chain;
        let mut sampler = ChunkSampler::new(&self.settings, arm, chunk);
        let mut out = vec![0.0; sampler.samples * chain.dof()];
        sampler.fill(chain, &mut out);
        out
    }

    /// Samples the next `chunks` chunks of `arm` (fewer at the end); returns how many it did.
    pub fn add_chunks(&mut self, arm: usize, chunks: usize) -> usize {
        let start = self.chunks_done[arm];
        let end = (start + chunks).min(self.total_chunks());
        if end <= start {
            return 0;
        }
        let workers = self.accumulators[arm].len();
        let chain = &self.robot.arms[arm].chain;
        let (grid, bins, filter, settings) = (&self.grid, &self.bins, &*self.filter, self.settings);
        self.accumulators[arm].par_iter_mut().enumerate().for_each(|(worker, acc)| {
            let mut data = ChainData::new(chain);
            let mut scratch = filter.workspace();
            let mut configurations = vec![0.0; CHUNK_SAMPLES * chain.dof()];
            let mut keep = vec![false; CHUNK_SAMPLES];
            for chunk in (start + worker..end).step_by(workers) {
                let mut sampler = ChunkSampler::new(&settings, arm, chunk);
                let keep = &mut keep[..sampler.samples];
                let rows = sampler.fill(chain, &mut configurations);
                filter.keep(&mut *scratch, arm, rows, keep);
                for (q, &kept) in rows.chunks_exact(chain.dof()).zip(keep.iter()) {
                    if !kept {
                        acc.rejected += 1;
                        continue;
                    }
                    let m = manipulability(chain, &mut data, q);
                    let Some(index) = grid.index_of(&data.tcp.translation) else {
                        continue;
                    };
                    let approach = data.tcp.rotation.column(2).into_owned();
                    let totals = &mut acc.voxels[index];
                    totals.count = totals.count.saturating_add(1);
                    totals.sum = totals.sum.saturating_add((m * FIXED_POINT) as u64);
                    totals.directions |= 1u64 << bins.bin(&approach);
                }
            }
        });
        self.chunks_done[arm] = end;
        end - start
    }

    /// Samples whatever is left and merges the workers' voxels into the map.
    pub fn finish(mut self) -> ReachMap {
        for arm in 0..2 {
            while self.add_chunks(arm, usize::MAX) > 0 {}
        }
        let voxels = self.grid.len();
        let arms = self.accumulators.map(|workers| {
            let mut counts = vec![0u32; voxels];
            let mut sums = vec![0u64; voxels];
            let mut directions = vec![0u64; voxels];
            let mut rejected = 0;
            for acc in &workers {
                rejected += acc.rejected;
                for (v, totals) in acc.voxels.iter().enumerate() {
                    counts[v] = counts[v].saturating_add(totals.count);
                    sums[v] = sums[v].saturating_add(totals.sum);
                    directions[v] |= totals.directions;
                }
            }
            let manipulability = counts.iter().zip(&sums).map(|(&c, &s)| if c == 0 { 0.0 } else { s as f64 / FIXED_POINT / c as f64 }).collect();
            ArmReach { counts, manipulability, directions, rejected_samples: rejected }
        });
        ReachMap {
            grid: self.grid,
            arms,
            arm_names: [self.robot.arms[0].name.clone(), self.robot.arms[1].name.clone()],
            samples_per_arm: self.settings.samples_per_arm,
            seed: self.settings.seed,
            filter: self.filter.describe(),
            bins: self.bins,
        }
    }
}

/// Builds the whole map in one call.
pub fn build(robot: Arc<Robot>, settings: ReachSettings, filter: Arc<dyn SampleFilter>) -> Result<ReachMap> {
    Ok(ReachBuilder::new(robot, settings, filter)?.finish())
}
