//! The finished map and its queries.

use nalgebra::Vector3;

use super::directions::DirectionBins;
use super::grid::VoxelGrid;
use crate::{Error, Result};

/// One arm's layer of the map, indexed like the grid.
#[derive(Clone, Debug)]
pub struct ArmReach {
    pub counts: Vec<u32>,
    /// Mean manipulability of the samples in the voxel; 0 where none landed.
    pub manipulability: Vec<f64>,
    /// Bit i set: some sample reached the voxel with its TCP z axis in direction bin i.
    pub directions: Vec<u64>,
    pub rejected_samples: u64,
}

#[derive(Clone, Debug)]
pub struct ReachMap {
    pub grid: VoxelGrid,
    pub arms: [ArmReach; 2],
    pub arm_names: [String; 2],
    pub samples_per_arm: usize,
    pub seed: u64,
    /// Which samples were left out (the sample filter's description).
    pub filter: String,
    pub bins: DirectionBins,
}

impl ReachMap {
    /// Reassembles a map from stored arrays, checking that they fit the grid.
    pub fn from_parts(grid: VoxelGrid, arms: [ArmReach; 2], arm_names: [String; 2], samples_per_arm: usize, seed: u64, filter: String) -> Result<ReachMap> {
        for (arm, name) in arms.iter().zip(&arm_names) {
            for (field, len) in [("counts", arm.counts.len()), ("manipulability", arm.manipulability.len()), ("directions", arm.directions.len())] {
                if len != grid.len() {
                    return Err(Error::shape(format!("{name}.{field}"), format!("{} voxels ({:?})", grid.len(), grid.dims), len.to_string()));
                }
            }
        }
        Ok(ReachMap { grid, arms, arm_names, samples_per_arm, seed, filter, bins: DirectionBins::new() })
    }

    pub fn arm_index(&self, name: &str) -> Result<usize> {
        self.arm_names.iter().position(|n| n == name).ok_or_else(|| Error::Unknown {
            what: "arm",
            name: name.to_string(),
            hint: format!(" (the map's arms are {:?})", self.arm_names),
        })
    }

    pub fn count_at(&self, arm: usize, point: &Vector3<f64>) -> u32 {
        self.grid.index_of(point).map_or(0, |i| self.arms[arm].counts[i])
    }

    pub fn manipulability_at(&self, arm: usize, point: &Vector3<f64>) -> f64 {
        self.grid.index_of(point).map_or(0.0, |i| self.arms[arm].manipulability[i])
    }

    pub fn directions_at(&self, arm: usize, point: &Vector3<f64>) -> u64 {
        self.grid.index_of(point).map_or(0, |i| self.arms[arm].directions[i])
    }

    pub fn reachable(&self, arm: usize, point: &Vector3<f64>) -> bool {
        self.count_at(arm, point) > 0
    }

    pub fn reachable_voxels(&self, arm: usize) -> usize {
        self.arms[arm].counts.iter().filter(|&&c| c > 0).count()
    }

    pub fn both_reachable_voxels(&self) -> usize {
        self.arms[0].counts.iter().zip(&self.arms[1].counts).filter(|(a, b)| **a > 0 && **b > 0).count()
    }

    /// Fraction of the voxels reachable in either map whose reachability differs between the two.
    pub fn reachability_change(&self, other: &ReachMap, arm: usize) -> Result<f64> {
        if self.grid != other.grid {
            return Err(Error::invalid("other", "maps with different grids cannot be compared"));
        }
        let (a, b) = (&self.arms[arm].counts, &other.arms[arm].counts);
        let union = a.iter().zip(b).filter(|(x, y)| **x > 0 || **y > 0).count();
        let changed = a.iter().zip(b).filter(|(x, y)| (**x > 0) != (**y > 0)).count();
        Ok(if union == 0 { 0.0 } else { changed as f64 / union as f64 })
    }
}
