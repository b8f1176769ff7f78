//! Distance grids for triangle-mesh obstacles, so that most sphere tests against a mesh (a robot's
//! torso or pedestal, usually) are decided by a lookup instead of a point-to-mesh query.
//!
//! The grid holds, at each node of a regular lattice around the mesh (in the mesh's frame), the
//! exact distance from the node to the triangles, rounded down. Distance is 1-Lipschitz, so at a
//! point p whose nearest node is n, d(p) ≥ d(n) − |p − n| ≥ d(n) − h·√3/2 for spacing h: a sphere
//! of radius r is clear of the mesh wherever that bound exceeds r. Lookups only ever prove
//! clearance; everything else goes to the exact test, so a grid never changes a verdict. Meshes
//! are solids where closed (0 inside), surfaces where open (docs/collision.md).

use rayon::prelude::*;
use std::sync::Arc;

use nalgebra::Vector3;

use parry3d_f64::math::Pose;
use parry3d_f64::shape::SharedShape;

use super::shapes::{inside_solid_mesh, Primitive};
use crate::math::Frame;

/// A mesh placed in the world, as a grid is built from it: its primitive, its pose, and its parry
/// shape with that shape's pose.
#[derive(Clone, Copy)]
pub struct PlacedMesh<'a> {
    pub shape: &'a Primitive,
    pub pose: &'a Frame,
    pub parry: &'a SharedShape,
    pub parry_pose: &'a Pose,
}

/// How grids are sized.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DistanceGridSettings {
    /// Node spacing in metres; the bound gives up h·√3/2 of clearance to it.
    pub spacing: f64,
    /// How far beyond the mesh's bounds the grid reaches, in metres. Spheres (widened by motion
    /// sweeps) larger than this are left to the exact test when their centre is off the grid.
    pub padding: f64,
    /// Most nodes per grid; the spacing grows when a mesh would need more.
    pub max_nodes: usize,
}

impl Default for DistanceGridSettings {
    fn default() -> Self {
        Self { spacing: 0.01, padding: 0.15, max_nodes: 1 << 20 }
    }
}

impl DistanceGridSettings {
    /// For the world's mesh obstacles: coarser, so that a scene's meshes are ready within a
    /// fraction of a second (a quarter of the nodes), since scenes change more often than robots.
    pub fn world() -> Self {
        Self { spacing: 0.02, padding: 0.15, max_nodes: 1 << 18 }
    }
}

/// Stored distances are multiples of this share of the spacing, saturating at 255 units.
const UNIT: f64 = 1.0 / 8.0;

/// A mesh obstacle's distance grid, in the obstacle's frame.
#[derive(Clone, Debug)]
pub struct DistanceGrid {
    /// The first node, the spacing and the node counts per axis.
    pub origin: Vector3<f64>,
    pub spacing: f64,
    pub counts: [usize; 3],
    /// Per node (x fastest, then y, then z): the distance in units of `unit`, rounded down.
    values: Vec<u8>,
    pub unit: f64,
    /// What the nearest-node bound gives up: half the cell diagonal.
    pub slack: f64,
}

impl DistanceGrid {
    /// The grid of a mesh obstacle (`None` for other shapes).
    pub fn build(obstacle: PlacedMesh<'_>, settings: &DistanceGridSettings) -> Option<DistanceGrid> {
        if !matches!(obstacle.shape, Primitive::Mesh(_)) {
            return None;
        }
        let (lower, upper) = obstacle.shape.local_bounds();
        let (lower, upper) = (lower - Vector3::repeat(settings.padding), upper + Vector3::repeat(settings.padding));
        let extent = upper - lower;
        let mut spacing = settings.spacing;
        let count = |spacing: f64| extent.map(|e| (e / spacing).ceil() as usize + 1);
        let total = |c: Vector3<usize>| c.x * c.y * c.z;
        if total(count(spacing)) > settings.max_nodes {
            spacing *= (total(count(spacing)) as f64 / settings.max_nodes as f64).cbrt() * 1.01;
        }
        let counts = count(spacing);
        let unit = spacing * UNIT;
        let values = (0..total(counts))
            .into_par_iter()
            .map(|node| {
                let local =
                    lower + Vector3::new((node % counts.x) as f64, (node / counts.x % counts.y) as f64, (node / (counts.x * counts.y)) as f64) * spacing;
                let world = obstacle.pose.transform_point(&local);
                let point = parry3d_f64::math::Vector::new(world.x, world.y, world.z);
                // A solid (closed) mesh is at distance 0 from the points inside it.
                let distance = if inside_solid_mesh(obstacle.parry_pose, obstacle.parry, point) {
                    0.0
                } else {
                    (obstacle.parry.project_point(obstacle.parry_pose, point, false).point - point).length()
                };
                // Rounded down, less a hair for the round-off of the query and of f32 lookups.
                ((distance - 1e-6) / unit).floor().clamp(0.0, 255.0) as u8
            })
            .collect();
        Some(DistanceGrid { origin: lower, spacing, counts: [counts.x, counts.y, counts.z], values, unit, slack: spacing * 3f64.sqrt() / 2.0 })
    }

    /// The nearest node's index for a point in the obstacle's frame, if the point is on the grid.
    #[inline]
    fn node(&self, local: &Vector3<f64>) -> Option<usize> {
        let mut index = 0;
        for axis in (0..3).rev() {
            let t = ((local[axis] - self.origin[axis]) / self.spacing).round();
            if !(t >= 0.0 && t < self.counts[axis] as f64) {
                return None;
            }
            index = index * self.counts[axis] + t as usize;
        }
        Some(index)
    }

    /// A lower bound on the distance from `local` (in the obstacle's frame) to the mesh, or
    /// `None` off the grid.
    #[inline]
    pub fn clearance(&self, local: &Vector3<f64>) -> Option<f64> {
        self.node(local).map(|node| self.values[node] as f64 * self.unit - self.slack)
    }

    /// The stored values packed four to a word, for lane gathers.
    pub fn packed(&self) -> Vec<u32> {
        self.values.chunks(4).map(|chunk| chunk.iter().rev().fold(0, |word, &b| word << 8 | b as u32)).collect()
    }
}

type CacheKey = (u64, usize, usize, u64, u64, usize);

/// Grids already built in this process, by mesh and settings.
static CACHE: std::sync::Mutex<Vec<(CacheKey, Arc<DistanceGrid>)>> = std::sync::Mutex::new(Vec::new());

/// As [`DistanceGrid::build`], reusing the grid of an identical mesh built earlier in this process
/// with the same settings: the grid lies in the mesh's frame, so it holds at any pose.
pub(super) fn cached_grid(obstacle: PlacedMesh<'_>, settings: &DistanceGridSettings) -> Option<Arc<DistanceGrid>> {
    let Primitive::Mesh(mesh) = obstacle.shape else {
        return None;
    };
    use std::hash::{Hash, Hasher};
    let mut hasher = std::collections::hash_map::DefaultHasher::new();
    mesh.vertices().iter().flatten().for_each(|v| v.to_bits().hash(&mut hasher));
    mesh.triangles().hash(&mut hasher);
    let key: CacheKey =
        (hasher.finish(), mesh.vertices().len(), mesh.triangles().len(), settings.spacing.to_bits(), settings.padding.to_bits(), settings.max_nodes);
    if let Ok(cache) = CACHE.lock() {
        if let Some((_, grid)) = cache.iter().find(|(k, _)| *k == key) {
            return Some(grid.clone());
        }
    }
    let grid = Arc::new(DistanceGrid::build(obstacle, settings)?);
    if let Ok(mut cache) = CACHE.lock() {
        // A few robots' torsos and scenes' meshes per process at most; keep the newest.
        if cache.len() >= 32 {
            cache.remove(0);
        }
        cache.push((key, grid.clone()));
    }
    Some(grid)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::shapes::{parry_pose, TriangleMesh};
    use rand::{RngExt, SeedableRng};

    /// A closed box of 12 triangles with half extents `half`.
    fn box_mesh(half: [f64; 3]) -> TriangleMesh {
        let vertices = (0..8)
            .map(|c| [if c & 1 == 0 { -half[0] } else { half[0] }, if c & 2 == 0 { -half[1] } else { half[1] }, if c & 4 == 0 { -half[2] } else { half[2] }])
            .collect();
        let quads = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]];
        let triangles = quads.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect();
        TriangleMesh::new(vertices, triangles)
    }

    #[test]
    fn grid_bounds_the_distance_to_the_triangles_from_below() {
        let pose = Frame::from_xyz_rpy([0.3, -0.2, 0.5], [0.3, -0.4, 1.1]);
        let shape = Primitive::Mesh(Arc::new(box_mesh([0.2, 0.1, 0.3])));
        let (parry, convention) = shape.to_parry().unwrap();
        let placed = parry_pose(&pose.compose(&convention));
        let obstacle = PlacedMesh { shape: &shape, pose: &pose, parry: &parry, parry_pose: &placed };
        let grid = DistanceGrid::build(obstacle, &DistanceGridSettings::default()).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
        let (mut cleared, mut far) = (0, 0);
        for _ in 0..20_000 {
            let local = Vector3::new(rng.random_range(-0.4..0.4), rng.random_range(-0.3..0.3), rng.random_range(-0.5..0.5));
            let world = pose.transform_point(&local);
            let point = parry3d_f64::math::Vector::new(world.x, world.y, world.z);
            // The box is closed, so a solid: at distance 0 from the points inside it.
            let surface = (obstacle.parry.project_point(obstacle.parry_pose, point, false).point - point).length();
            let distance = if inside_solid_mesh(obstacle.parry_pose, obstacle.parry, point) { 0.0 } else { surface };
            let Some(bound) = grid.clearance(&local) else { continue };
            assert!(bound <= distance, "bound {bound} above the distance {distance} at {local:?}");
            if distance > 0.03 {
                far += 1;
                // The bound gives up at most twice the slack (the node's own offset, then the
                // bound's) and a unit of rounding.
                if bound > distance - 2.0 * grid.slack - grid.unit - 1e-9 {
                    cleared += 1;
                }
            }
        }
        assert!(far > 5000 && cleared == far, "{cleared} of {far} bounds within the slack");
        // Points off the grid have no bound; the box test decides there.
        assert!(grid.clearance(&Vector3::new(2.0, 0.0, 0.0)).is_none());
        let ball = Primitive::Sphere { radius: 0.1 };
        assert!(DistanceGrid::build(PlacedMesh { shape: &ball, ..obstacle }, &DistanceGridSettings::default()).is_none());
    }
}
