//! Obstacles: exact primitives in the world, shared by the fast and the exact checks.

use nalgebra::Vector3;
use parry3d_f64::shape::SharedShape;

use super::shapes::{parry_pose, Primitive};
use crate::math::Frame;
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
}

impl std::fmt::Debug for Obstacle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Obstacle").field("name", &self.name).field("shape", &self.shape).field("pose", &self.pose).finish()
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
            Primitive::Mesh(mesh) => mesh.vertices.iter().map(|v| (Vector3::from(*v) - local_centre).norm()).fold(0.0, f64::max),
            _ => ((upper - lower) * 0.5).norm(),
        };
        Ok(Obstacle {
            name: name.to_string(),
            centre: pose.transform_point(&local_centre),
            radius,
            inverse: pose.inverse(),
            parry_pose: parry_pose(&pose.compose(&convention)),
            parry,
            shape,
            pose,
        })
    }

    /// Whether a world-frame sphere touches the obstacle (exact for every primitive).
    #[inline]
    pub fn touches_sphere(&self, centre: &Vector3<f64>, radius: f64) -> bool {
        if (centre - self.centre).norm_squared() > (radius + self.radius) * (radius + self.radius) {
            return false;
        }
        match &self.shape {
            Primitive::Mesh(_) => {
                let ball = parry3d_f64::shape::Ball::new(radius);
                let pose = parry3d_f64::math::Pose::from_translation(parry3d_f64::math::Vector::new(centre.x, centre.y, centre.z));
                parry3d_f64::query::intersection_test(&pose, &ball, &self.parry_pose, &*self.parry).map(|r| r.intersecting).unwrap_or(true)
            }
            shape => shape.signed_distance(&self.inverse.transform_point(centre)) <= radius,
        }
    }
}
