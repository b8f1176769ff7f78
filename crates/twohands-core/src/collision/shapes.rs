//! Collision primitives: their signed distance (for sphere fitting), bounds, and exact parry shapes.

use std::sync::Arc;

use nalgebra::{Matrix3, Vector3};
use parry3d_f64::math::{Matrix as PMatrix, Pose as PPose, Rotation as PRotation, Vector as PVector};
use parry3d_f64::shape::SharedShape;

use crate::math::Frame;
use crate::{Error, Result};

/// A triangle mesh in its own frame.
#[derive(Clone, Debug)]
pub struct TriangleMesh {
    pub vertices: Vec<[f64; 3]>,
    pub triangles: Vec<[u32; 3]>,
}

#[derive(Clone, Debug)]
pub enum Primitive {
    Sphere {
        radius: f64,
    },
    /// Half extents along x, y, z.
    Box {
        half: [f64; 3],
    },
    /// Along z, centred.
    Cylinder {
        radius: f64,
        half_length: f64,
    },
    /// Along z, centred; `half_length` is the half length of the core segment.
    Capsule {
        radius: f64,
        half_length: f64,
    },
    Mesh(Arc<TriangleMesh>),
}

impl Primitive {
    pub fn validate(&self, field: &str) -> Result<()> {
        let positive = |what: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(Error::invalid(format!("{field}.{what}"), format!("must be positive and finite, got {v}")))
            }
        };
        match self {
            Primitive::Sphere { radius } => positive("radius", *radius),
            Primitive::Box { half } => half.iter().try_for_each(|h| positive("size", *h)),
            Primitive::Cylinder { radius, half_length } | Primitive::Capsule { radius, half_length } => {
                positive("radius", *radius)?;
                positive("length", *half_length)
            }
            Primitive::Mesh(mesh) => {
                if mesh.triangles.is_empty() {
                    return Err(Error::invalid(field, "mesh has no triangles"));
                }
                let n = mesh.vertices.len() as u32;
                if let Some(t) = mesh.triangles.iter().find(|t| t.iter().any(|&i| i >= n)) {
                    return Err(Error::invalid(field, format!("triangle {t:?} indexes past the {n} vertices")));
                }
                if mesh.vertices.iter().flatten().any(|v| !v.is_finite()) {
                    return Err(Error::invalid(field, "mesh vertices must be finite"));
                }
                Ok(())
            }
        }
    }

    /// Signed distance from a point in the shape's frame: negative inside. Meshes use their bounding box.
    pub fn signed_distance(&self, p: &Vector3<f64>) -> f64 {
        match self {
            Primitive::Sphere { radius } => p.norm() - radius,
            Primitive::Box { half } => box_sdf(p, half),
            Primitive::Cylinder { radius, half_length } => {
                let radial = (p.x * p.x + p.y * p.y).sqrt() - radius;
                let axial = p.z.abs() - half_length;
                let outside = (radial.max(0.0).powi(2) + axial.max(0.0).powi(2)).sqrt();
                outside + radial.max(axial).min(0.0)
            }
            Primitive::Capsule { radius, half_length } => {
                let z = p.z.clamp(-half_length, *half_length);
                (p - Vector3::new(0.0, 0.0, z)).norm() - radius
            }
            Primitive::Mesh(mesh) => {
                let (lower, upper) = mesh_bounds(mesh);
                let centre = (lower + upper) * 0.5;
                let half = (upper - lower) * 0.5;
                box_sdf(&(p - centre), &[half.x.max(1e-6), half.y.max(1e-6), half.z.max(1e-6)])
            }
        }
    }

    /// Axis-aligned bounds in the shape's frame.
    pub fn local_bounds(&self) -> (Vector3<f64>, Vector3<f64>) {
        match self {
            Primitive::Sphere { radius } => (Vector3::repeat(-radius), Vector3::repeat(*radius)),
            Primitive::Box { half } => (-Vector3::from(*half), Vector3::from(*half)),
            Primitive::Cylinder { radius, half_length } => (Vector3::new(-radius, -radius, -half_length), Vector3::new(*radius, *radius, *half_length)),
            Primitive::Capsule { radius, half_length } => {
                let h = half_length + radius;
                (Vector3::new(-radius, -radius, -h), Vector3::new(*radius, *radius, h))
            }
            Primitive::Mesh(mesh) => mesh_bounds(mesh),
        }
    }

    /// Radius of a sphere about the frame origin that holds the shape.
    pub fn bounding_radius(&self) -> f64 {
        match self {
            Primitive::Mesh(mesh) => mesh.vertices.iter().map(|v| Vector3::from(*v).norm()).fold(0.0, f64::max),
            _ => {
                let (lower, upper) = self.local_bounds();
                lower.abs().sup(&upper.abs()).norm()
            }
        }
    }

    /// The exact shape for parry, with the transform from this primitive's frame to parry's convention.
    pub fn to_parry(&self) -> Result<(SharedShape, Frame)> {
        Ok(match self {
            Primitive::Sphere { radius } => (SharedShape::ball(*radius), Frame::IDENTITY),
            Primitive::Box { half } => (SharedShape::cuboid(half[0], half[1], half[2]), Frame::IDENTITY),
            // parry's cylinders run along y; URDF's along z.
            Primitive::Cylinder { radius, half_length } => {
                let y_to_z = Frame::from_xyz_rpy([0.0; 3], [std::f64::consts::FRAC_PI_2, 0.0, 0.0]);
                (SharedShape::cylinder(*half_length, *radius), y_to_z)
            }
            Primitive::Capsule { radius, half_length } => (SharedShape::capsule_z(*half_length, *radius), Frame::IDENTITY),
            Primitive::Mesh(mesh) => {
                let vertices = mesh.vertices.iter().map(|v| PVector::new(v[0], v[1], v[2])).collect();
                let shape = SharedShape::trimesh(vertices, mesh.triangles.clone())
                    .map_err(|e| Error::invalid("mesh", format!("cannot build a triangle mesh: {e:?}")))?;
                (shape, Frame::IDENTITY)
            }
        })
    }
}

fn box_sdf(p: &Vector3<f64>, half: &[f64; 3]) -> f64 {
    let q = Vector3::new(p.x.abs() - half[0], p.y.abs() - half[1], p.z.abs() - half[2]);
    q.sup(&Vector3::zeros()).norm() + q.max().min(0.0)
}

fn mesh_bounds(mesh: &TriangleMesh) -> (Vector3<f64>, Vector3<f64>) {
    let mut lower = Vector3::repeat(f64::INFINITY);
    let mut upper = Vector3::repeat(f64::NEG_INFINITY);
    for v in &mesh.vertices {
        let v = Vector3::from(*v);
        lower = lower.inf(&v);
        upper = upper.sup(&v);
    }
    (lower, upper)
}

/// A frame as a parry pose.
pub fn parry_pose(frame: &Frame) -> PPose {
    let r: &Matrix3<f64> = &frame.rotation;
    let matrix = PMatrix::from_cols(
        PVector::new(r[(0, 0)], r[(1, 0)], r[(2, 0)]),
        PVector::new(r[(0, 1)], r[(1, 1)], r[(2, 1)]),
        PVector::new(r[(0, 2)], r[(1, 2)], r[(2, 2)]),
    );
    let rotation = PRotation::from_mat3(&matrix).normalize();
    PPose::from_parts(PVector::new(frame.translation.x, frame.translation.y, frame.translation.z), rotation)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signed_distances() {
        let b = Primitive::Box { half: [1.0, 2.0, 3.0] };
        assert!((b.signed_distance(&Vector3::new(2.0, 0.0, 0.0)) - 1.0).abs() < 1e-12);
        assert!((b.signed_distance(&Vector3::zeros()) + 1.0).abs() < 1e-12);
        let c = Primitive::Cylinder { radius: 1.0, half_length: 2.0 };
        assert!((c.signed_distance(&Vector3::new(2.0, 0.0, 3.0)) - 2f64.sqrt()).abs() < 1e-12);
        assert!((c.signed_distance(&Vector3::new(0.0, 0.0, 1.5)) + 0.5).abs() < 1e-12);
        let s = Primitive::Capsule { radius: 0.5, half_length: 1.0 };
        assert!((s.signed_distance(&Vector3::new(0.0, 0.0, 2.0)) - 0.5).abs() < 1e-12);
    }
}
