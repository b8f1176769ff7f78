//! Obstacles: exact primitives in the world, shared by the fast and the exact checks.

use nalgebra::Vector3;
use parry3d_f64::shape::SharedShape;

use super::distance_grid::{cached_grid, DistanceGrid, DistanceGridSettings, PlacedMesh};
use super::shapes::{parry_pose, Primitive};
use crate::math::Frame;
use crate::model::ArmId;
use crate::Result;

#[derive(Clone)]
pub struct Obstacle {
    pub name: String,
    pub shape: Primitive,
    pub pose: Frame,
    pub inverse: Frame,
    /// World-frame bounding sphere, for a quick reject.
    pub centre: Vector3<f64>,
    pub radius: f64,
    pub parry: SharedShape,
    pub parry_pose: parry3d_f64::math::Pose,
    /// World-frame axis-aligned bounds.
    pub lower: Vector3<f64>,
    pub upper: Vector3<f64>,
    /// For a mesh: a distance grid that proves most spheres clear without a mesh query.
    pub grid: Option<std::sync::Arc<DistanceGrid>>,
    /// The arm whose gripper may touch this obstacle: the object resting while that gripper
    /// closes on it or lets it go.
    pub touchable_by: Option<ArmId>,
}

impl std::fmt::Debug for Obstacle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Obstacle")
            .field("name", &self.name)
            .field("shape", &self.shape)
            .field("pose", &self.pose)
            .field("touchable_by", &self.touchable_by)
            .finish()
    }
}

impl Obstacle {
    pub fn new(name: &str, shape: Primitive, pose: Frame) -> Result<Obstacle> {
        shape.validate(&format!("obstacle '{name}'"))?;
        crate::error::check_finite(&format!("obstacle '{name}' pose"), pose.translation.as_slice())?;
        let (parry, convention) = shape.to_parry()?;
        let (lower, upper) = shape.local_bounds();
        let local_centre = (lower + upper) * 0.5;
        let radius = match &shape {
            Primitive::Mesh(mesh) => mesh.vertices().iter().map(|v| (Vector3::from(*v) - local_centre).norm()).fold(0.0, f64::max),
            _ => ((upper - lower) * 0.5).norm(),
        };
        let mut world_lower = Vector3::repeat(f64::INFINITY);
        let mut world_upper = Vector3::repeat(f64::NEG_INFINITY);
        for corner in 0..8 {
            let c = Vector3::new(
                if corner & 1 == 0 { lower.x } else { upper.x },
                if corner & 2 == 0 { lower.y } else { upper.y },
                if corner & 4 == 0 { lower.z } else { upper.z },
            );
            let w = pose.transform_point(&c);
            world_lower = world_lower.inf(&w);
            world_upper = world_upper.sup(&w);
        }
        Ok(Obstacle {
            lower: world_lower,
            upper: world_upper,
            name: name.to_string(),
            centre: pose.transform_point(&local_centre),
            radius,
            inverse: pose.inverse(),
            parry_pose: parry_pose(&pose.compose(&convention)),
            parry,
            shape,
            pose,
            grid: None,
            touchable_by: None,
        })
    }

    /// The obstacle, with `arm`'s gripper allowed to touch it.
    pub fn touchable_by_gripper(mut self, arm: ArmId) -> Obstacle {
        self.touchable_by = Some(arm);
        self
    }

    /// The obstacle with a distance grid where it is a mesh (built once per mesh and settings in
    /// a process: a grid lies in the mesh's frame, so it holds at any pose).
    pub fn with_grid(mut self, settings: &DistanceGridSettings) -> Obstacle {
        let placed = PlacedMesh { shape: &self.shape, pose: &self.pose, parry: &self.parry, parry_pose: &self.parry_pose };
        self.grid = cached_grid(placed, settings);
        self
    }

    /// Whether this obstacle and `other` touch (exactly, a shape inside a solid mesh included).
    pub fn touches(&self, other: &Obstacle) -> bool {
        let apart = (0..3).any(|k| self.lower[k] > other.upper[k] || other.lower[k] > self.upper[k]);
        !apart && super::contact::shapes_touch(&self.parry_pose, &self.parry, &other.parry_pose, &other.parry)
    }

    /// Whether the world box [lower, upper] overlaps this obstacle's bounds.
    #[inline(always)]
    pub fn bounds_overlap(&self, lower: &Vector3<f64>, upper: &Vector3<f64>) -> bool {
        self.lower.x <= upper.x
            && lower.x <= self.upper.x
            && self.lower.y <= upper.y
            && lower.y <= self.upper.y
            && self.lower.z <= upper.z
            && lower.z <= self.upper.z
    }

    /// The quick rejects: the sphere misses the obstacle's bounding sphere or its world bounds.
    #[inline(always)]
    fn far_from(&self, centre: &Vector3<f64>, radius: f64) -> bool {
        (centre - self.centre).norm_squared() > (radius + self.radius) * (radius + self.radius)
            || centre.x + radius < self.lower.x
            || centre.x - radius > self.upper.x
            || centre.y + radius < self.lower.y
            || centre.y - radius > self.upper.y
            || centre.z + radius < self.lower.z
            || centre.z - radius > self.upper.z
    }

    /// How deep a touching world-frame sphere sinks into the obstacle (radius less signed
    /// distance, ≥ 0), or `None` where it does not touch. A mesh reports 0 for any touch.
    #[inline]
    pub fn sphere_depth(&self, centre: &Vector3<f64>, radius: f64) -> Option<f64> {
        match &self.shape {
            Primitive::Mesh(_) => self.touches_sphere(centre, radius).then_some(0.0),
            _ if self.far_from(centre, radius) => None,
            shape => {
                let depth = radius - shape.signed_distance(&self.inverse.transform_point(centre));
                (depth >= 0.0).then_some(depth)
            }
        }
    }

    /// Whether a world-frame sphere touches the obstacle (exact for every primitive).
    #[inline]
    pub fn touches_sphere(&self, centre: &Vector3<f64>, radius: f64) -> bool {
        if self.far_from(centre, radius) {
            return false;
        }
        match &self.shape {
            Primitive::Mesh(_) => {
                if let Some(clearance) = self.grid.as_ref().and_then(|grid| grid.clearance(&self.inverse.transform_point(centre))) {
                    if clearance > radius {
                        return false;
                    }
                }
                let ball = parry3d_f64::shape::Ball::new(radius);
                let pose = parry3d_f64::math::Pose::from_translation(parry3d_f64::math::Vector::new(centre.x, centre.y, centre.z));
                parry3d_f64::query::intersection_test(&pose, &ball, &self.parry_pose, &*self.parry).map(|r| r.intersecting).unwrap_or(true)
                    || super::shapes::inside_solid_mesh(&self.parry_pose, &self.parry, pose.translation)
            }
            shape => shape.signed_distance(&self.inverse.transform_point(centre)) <= radius,
        }
    }
}
