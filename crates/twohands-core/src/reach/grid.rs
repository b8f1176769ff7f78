//! A regular voxel grid, aligned to multiples of its resolution.

use nalgebra::Vector3;

use crate::{Error, Result};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VoxelGrid {
    /// Corner of voxel (0, 0, 0).
    pub origin: [f64; 3],
    pub resolution: f64,
    pub dims: [usize; 3],
}

impl VoxelGrid {
    /// The smallest grid aligned to multiples of `resolution` that covers the box.
    /// Alignment makes the grid of a mirror-symmetric robot mirror-symmetric too.
    pub fn covering(lower: [f64; 3], upper: [f64; 3], resolution: f64) -> Result<VoxelGrid> {
        if !(resolution.is_finite() && resolution > 0.0) {
            return Err(Error::invalid("resolution", format!("must be positive and finite, got {resolution}")));
        }
        let mut origin = [0.0; 3];
        let mut dims = [0usize; 3];
        for a in 0..3 {
            let start = (lower[a] / resolution).floor();
            let end = (upper[a] / resolution).ceil().max(start + 1.0);
            origin[a] = start * resolution;
            dims[a] = (end - start) as usize;
        }
        let voxels = dims.iter().product::<usize>();
        if voxels > 200_000_000 {
            return Err(Error::invalid("resolution", format!("{resolution} m gives {voxels} voxels ({dims:?}); use a coarser resolution")));
        }
        Ok(VoxelGrid { origin, resolution, dims })
    }

    pub fn len(&self) -> usize {
        self.dims.iter().product()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    #[inline(always)]
    pub fn cell(&self, point: &Vector3<f64>) -> Option<[usize; 3]> {
        let inverse = 1.0 / self.resolution;
        let mut cell = [0usize; 3];
        for a in 0..3 {
            let f = ((point[a] - self.origin[a]) * inverse).floor();
            if !(f >= 0.0 && f < self.dims[a] as f64) {
                return None;
            }
            cell[a] = f as usize;
        }
        Some(cell)
    }

    /// Flat index (x slowest, z fastest), or `None` outside the grid.
    #[inline(always)]
    pub fn index_of(&self, point: &Vector3<f64>) -> Option<usize> {
        self.cell(point).map(|c| self.flat(c))
    }

    #[inline(always)]
    pub fn flat(&self, cell: [usize; 3]) -> usize {
        (cell[0] * self.dims[1] + cell[1]) * self.dims[2] + cell[2]
    }

    pub fn unflat(&self, index: usize) -> [usize; 3] {
        let z = index % self.dims[2];
        let rest = index / self.dims[2];
        [rest / self.dims[1], rest % self.dims[1], z]
    }

    pub fn centre(&self, cell: [usize; 3]) -> Vector3<f64> {
        Vector3::new(
            self.origin[0] + (cell[0] as f64 + 0.5) * self.resolution,
            self.origin[1] + (cell[1] as f64 + 0.5) * self.resolution,
            self.origin[2] + (cell[2] as f64 + 0.5) * self.resolution,
        )
    }

    pub fn upper(&self) -> [f64; 3] {
        std::array::from_fn(|a| self.origin[a] + self.dims[a] as f64 * self.resolution)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn index_round_trips() {
        let grid = VoxelGrid::covering([-1.01, -0.5, 0.0], [1.0, 0.52, 2.0], 0.03).unwrap();
        for index in [0, 1, 17, 999, grid.len() - 1] {
            let cell = grid.unflat(index);
            assert_eq!(grid.flat(cell), index);
            assert_eq!(grid.index_of(&grid.centre(cell)), Some(index));
        }
        assert_eq!(grid.index_of(&Vector3::new(5.0, 0.0, 0.0)), None);
        assert_eq!(grid.index_of(&Vector3::new(f64::NAN, 0.0, 0.0)), None);
    }

    #[test]
    fn aligned_grid_is_mirror_symmetric() {
        let grid = VoxelGrid::covering([-1.0, -1.2345, 0.0], [1.0, 1.2345, 2.0], 0.03).unwrap();
        assert!((grid.origin[1] + grid.upper()[1]).abs() < 1e-12);
    }
}
