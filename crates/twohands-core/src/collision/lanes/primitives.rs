//! The world in f32 for the kernel: primitives in their own frames (meshes by their boxes, with
//! their distance grids), and the lane geometry tests shared by every stage.

// Lane loops index several arrays in step on purpose: that is the form LLVM vectorises.
#![allow(clippy::needless_range_loop)]

use super::{Point, LANE_MARGIN};
use crate::collision::distance_grid::DistanceGrid;
use crate::collision::environment::Obstacle;
use crate::collision::shapes::Primitive;
use crate::kinematics::LaneFrame;
use crate::vector::{lane_indices, larger, smaller, LaneMask, Lanes, LANES};

/// A primitive in its own frame, in f32. Meshes are replaced by their bounding box, so a hit on
/// one must be settled by the f64 checker.
#[derive(Clone, Debug)]
pub(super) enum LaneShape {
    Sphere { radius: f32 },
    Box { half: [f32; 3] },
    Cylinder { radius: f32, half_length: f32 },
    Capsule { radius: f32, half_length: f32 },
}

impl LaneShape {
    /// The shape, and the offset of its frame from the primitive's (non-zero for a mesh's box).
    pub(super) fn new(primitive: &Primitive) -> (LaneShape, [f64; 3]) {
        let f = |x: f64| x as f32;
        match primitive {
            Primitive::Sphere { radius } => (LaneShape::Sphere { radius: f(*radius) }, [0.0; 3]),
            Primitive::Box { half } => (LaneShape::Box { half: half.map(f) }, [0.0; 3]),
            Primitive::Cylinder { radius, half_length } => (LaneShape::Cylinder { radius: f(*radius), half_length: f(*half_length) }, [0.0; 3]),
            Primitive::Capsule { radius, half_length } => (LaneShape::Capsule { radius: f(*radius), half_length: f(*half_length) }, [0.0; 3]),
            Primitive::Mesh(_) => {
                let (lower, upper) = primitive.local_bounds();
                let centre = (lower + upper) * 0.5;
                (LaneShape::Box { half: std::array::from_fn(|i| f((upper[i] - lower[i]) * 0.5)) }, [centre.x, centre.y, centre.z])
            }
        }
    }

    /// Signed distance from `local` (in the shape's frame) to the shape, lane by lane.
    #[inline(always)]
    pub(super) fn distance(&self, local: &Point) -> Lanes {
        let (px, py, pz) = (&local[0].0, &local[1].0, &local[2].0);
        let mut out = [0f32; LANES];
        match self {
            LaneShape::Sphere { radius } => {
                for (l, slot) in out.iter_mut().enumerate() {
                    *slot = px[l].mul_add(px[l], py[l].mul_add(py[l], pz[l] * pz[l])).sqrt() - radius;
                }
            }
            LaneShape::Box { half } => {
                for (l, slot) in out.iter_mut().enumerate() {
                    let (qx, qy, qz) = (px[l].abs() - half[0], py[l].abs() - half[1], pz[l].abs() - half[2]);
                    let (ox, oy, oz) = (larger(qx, 0.0), larger(qy, 0.0), larger(qz, 0.0));
                    *slot = ox.mul_add(ox, oy.mul_add(oy, oz * oz)).sqrt() + smaller(larger(larger(qx, qy), qz), 0.0);
                }
            }
            LaneShape::Cylinder { radius, half_length } => {
                for (l, slot) in out.iter_mut().enumerate() {
                    let radial = px[l].mul_add(px[l], py[l] * py[l]).sqrt() - radius;
                    let axial = pz[l].abs() - half_length;
                    let (ra, ax) = (larger(radial, 0.0), larger(axial, 0.0));
                    *slot = ra.mul_add(ra, ax * ax).sqrt() + smaller(larger(radial, axial), 0.0);
                }
            }
            LaneShape::Capsule { radius, half_length } => {
                for (l, slot) in out.iter_mut().enumerate() {
                    let dz = pz[l] - smaller(larger(pz[l], -half_length), *half_length);
                    *slot = px[l].mul_add(px[l], py[l].mul_add(py[l], dz * dz)).sqrt() - radius;
                }
            }
        }
        Lanes(out)
    }

    /// Lanes where the sphere at `local` (in the shape's frame) of radius `r` touches the shape.
    #[inline(always)]
    pub(super) fn hits(&self, local: &Point, r: Lanes) -> LaneMask {
        self.distance(local).le(r)
    }
}

/// A mesh's distance grid in f32, placed in the primitive's lane frame (see
/// [`super::distance_grid`]): it proves spheres clear of the mesh.
#[derive(Clone, Debug)]
pub(super) struct LaneGrid {
    origin: [f32; 3],
    inverse_spacing: f32,
    counts: [f32; 3],
    strides: [f32; 3],
    words: Vec<u32>,
    unit: f32,
    slack: f32,
}

impl LaneGrid {
    /// The grid in f32, its clearances lowered by `round_off` as well (see [`LanePrimitive::new`]).
    fn new(grid: &DistanceGrid, centre: [f64; 3], round_off: f32) -> LaneGrid {
        let f = |x: f64| x as f32;
        let [nx, ny, nz] = grid.counts;
        LaneGrid {
            origin: std::array::from_fn(|i| f(grid.origin[i] - centre[i])),
            inverse_spacing: f(1.0 / grid.spacing),
            counts: [nx as f32, ny as f32, nz as f32],
            strides: [1.0, nx as f32, (nx * ny) as f32],
            words: grid.packed(),
            unit: f(grid.unit),
            slack: f(grid.slack) + LANE_MARGIN + round_off,
        }
    }

    /// Lanes where the grid proves a sphere at `local` of radius `r` clear of the mesh.
    #[inline(always)]
    fn clears(&self, local: &Point, r: Lanes) -> LaneMask {
        // The node index is built in f32 (exact below 2^24 nodes) and converted once.
        let mut position = [0f32; LANES];
        let mut inside = [true; LANES];
        for axis in 0..3 {
            let (origin, count, stride) = (self.origin[axis], self.counts[axis], self.strides[axis]);
            for l in 0..LANES {
                let node = ((local[axis].0[l] - origin) * self.inverse_spacing).round_ties_even();
                inside[l] &= (node >= 0.0) & (node < count);
                let node = if node < 0.0 { 0.0 } else { node };
                let node = if node > count - 1.0 { count - 1.0 } else { node };
                position[l] = node.mul_add(stride, position[l]);
            }
        }
        let last = self.words.len() - 1;
        let indices = lane_indices(position);
        let mut out = [0u32; LANES];
        for l in 0..LANES {
            let index = indices[l];
            let byte = (self.words[((index >> 2) as usize).min(last)] >> ((index & 3) * 8)) & 0xff;
            out[l] = if inside[l] & ((byte as f32).mul_add(self.unit, -self.slack) > r.0[l]) { u32::MAX } else { 0 };
        }
        LaneMask::from_flags(out)
    }
}

/// An obstacle or a torso part in f32: the world-to-local transform, the shape, and world bounds.
#[derive(Clone, Debug)]
pub(super) struct LanePrimitive {
    /// Rows of the world-to-local rotation, and its translation.
    pub(super) rows: [[f32; 3]; 3],
    pub(super) shift: [f32; 3],
    pub(super) shape: LaneShape,
    pub(super) lower: [f32; 3],
    pub(super) upper: [f32; 3],
    /// Only bounded here (a mesh, by its box): the f64 test of the body against it settles any hit.
    pub(super) confirm: bool,
    /// A mesh's distance grid, which clears most box hits.
    pub(super) grid: Option<LaneGrid>,
    /// How much deeper a sphere must sink than its body's cover error to prove a contact: the
    /// f32 round-off at this primitive's scale (see [`LanePrimitive::new`]).
    pub(super) deep_slack: f32,
}

impl LanePrimitive {
    /// The obstacle in f32, for a robot whose points stay within `reach` of the world origin.
    ///
    /// [`LANE_MARGIN`] covers the f32 round-off of the robot's chain, but a point's coordinates in
    /// the primitive's frame, and its distance to the shape, round in proportion to their size:
    /// at a 100 m floor that is already the margin, and a box kilometres across would clear
    /// spheres that touch it. So the shape is grown by a few ulps of that size (a few µm for a
    /// table, 2 mm for a floor 1 km wide), which moves its surface out by at least as much.
    pub(super) fn new(obstacle: &Obstacle, reach: f64) -> LanePrimitive {
        let (shape, centre) = LaneShape::new(&obstacle.shape);
        let inverse = &obstacle.inverse;
        let f = |x: f64| x as f32;
        let shift: [f64; 3] = std::array::from_fn(|i| inverse.translation[i] - centre[i]);
        let (lower, upper) = obstacle.shape.local_bounds();
        let size = shift.iter().map(|s| s.abs()).sum::<f64>() + (upper - lower).norm() + 3.0 * reach;
        let slack = 8.0 * f32::EPSILON * f(size);
        let shape = match shape {
            LaneShape::Sphere { radius } => LaneShape::Sphere { radius: radius + slack },
            LaneShape::Box { half } => LaneShape::Box { half: half.map(|h| h + slack) },
            LaneShape::Cylinder { radius, half_length } => LaneShape::Cylinder { radius: radius + slack, half_length: half_length + slack },
            LaneShape::Capsule { radius, half_length } => LaneShape::Capsule { radius: radius + slack, half_length },
        };
        LanePrimitive {
            rows: std::array::from_fn(|i| std::array::from_fn(|k| f(inverse.rotation[(i, k)]))),
            shift: shift.map(f),
            shape,
            lower: std::array::from_fn(|i| f(obstacle.lower[i]) - LANE_MARGIN - slack),
            upper: std::array::from_fn(|i| f(obstacle.upper[i]) + LANE_MARGIN + slack),
            confirm: matches!(obstacle.shape, Primitive::Mesh(_)),
            grid: obstacle.grid.as_ref().map(|grid| LaneGrid::new(grid, centre, slack)),
            // Growing the shape by s moves a distance by s to s·√3, and round-off by s more.
            deep_slack: 3.0 * slack,
        }
    }

    /// `p` in the primitive's frame.
    #[inline(always)]
    pub(super) fn local(&self, p: &Point) -> Point {
        let mut local = [Lanes::ZERO; 3];
        for (i, out) in local.iter_mut().enumerate() {
            let (row, shift) = (&self.rows[i], self.shift[i]);
            for l in 0..LANES {
                out.0[l] = row[0].mul_add(p[0].0[l], row[1].mul_add(p[1].0[l], row[2].mul_add(p[2].0[l], shift)));
            }
        }
        local
    }

    /// Lanes where the sphere (world centre `p`, radius `r` already inflated) may touch the
    /// primitive: touches the shape, or a mesh's box where its grid cannot clear it.
    #[inline(always)]
    pub(super) fn hits(&self, p: &Point, r: Lanes) -> LaneMask {
        let local = self.local(p);
        self.shape_hits(&local, self.shape.distance(&local), r)
    }

    #[inline(always)]
    pub(super) fn shape_hits(&self, local: &Point, distance: Lanes, r: Lanes) -> LaneMask {
        let hits = distance.le(r);
        match &self.grid {
            Some(grid) if hits.any() => hits & !grid.clears(local, r),
            _ => hits,
        }
    }
}

/// `p` in the frame `frame`: Rᵀ (p − t), lane by lane.
#[inline(always)]
pub(super) fn to_local(frame: &LaneFrame, p: &Point) -> Point {
    let mut local = [Lanes::ZERO; 3];
    for (i, out) in local.iter_mut().enumerate() {
        let axis = &frame.axes[i];
        for l in 0..LANES {
            let (dx, dy, dz) = (p[0].0[l] - frame.t[0].0[l], p[1].0[l] - frame.t[1].0[l], p[2].0[l] - frame.t[2].0[l]);
            out.0[l] = axis[0].0[l].mul_add(dx, axis[1].0[l].mul_add(dy, axis[2].0[l] * dz));
        }
    }
    local
}

/// Lanes where spheres centred at `a` and `b` touch, `reach` being the sum of their radii.
#[inline(always)]
pub(super) fn spheres_overlap(a: &Point, b: &Point, reach: Lanes) -> LaneMask {
    let mut out = [0u32; LANES];
    for (l, slot) in out.iter_mut().enumerate() {
        let (dx, dy, dz) = (a[0].0[l] - b[0].0[l], a[1].0[l] - b[1].0[l], a[2].0[l] - b[2].0[l]);
        *slot = if dx.mul_add(dx, dy.mul_add(dy, dz * dz)) <= reach.0[l] * reach.0[l] { u32::MAX } else { 0 };
    }
    LaneMask::from_flags(out)
}

/// Lanes where the lane box [lower, upper] overlaps the fixed box [p_lower, p_upper].
#[inline(always)]
pub(super) fn boxes_overlap(lower: &Point, upper: &Point, p_lower: &[f32; 3], p_upper: &[f32; 3]) -> LaneMask {
    let mut out = [0u32; LANES];
    for (l, slot) in out.iter_mut().enumerate() {
        // Bitwise, not short-circuit, so that the loop stays one vector compare per axis.
        let inside = (lower[0].0[l] <= p_upper[0])
            & (lower[1].0[l] <= p_upper[1])
            & (lower[2].0[l] <= p_upper[2])
            & (upper[0].0[l] >= p_lower[0])
            & (upper[1].0[l] >= p_lower[1])
            & (upper[2].0[l] >= p_lower[2]);
        *slot = if inside { u32::MAX } else { 0 };
    }
    LaneMask::from_flags(out)
}

#[inline(always)]
pub(super) fn lane_boxes_overlap(lower_a: &Point, upper_a: &Point, lower_b: &Point, upper_b: &Point) -> LaneMask {
    let mut out = [0u32; LANES];
    for (l, slot) in out.iter_mut().enumerate() {
        let overlap = |i: usize| (lower_a[i].0[l] <= upper_b[i].0[l]) & (lower_b[i].0[l] <= upper_a[i].0[l]);
        *slot = if overlap(0) & overlap(1) & overlap(2) { u32::MAX } else { 0 };
    }
    LaneMask::from_flags(out)
}
