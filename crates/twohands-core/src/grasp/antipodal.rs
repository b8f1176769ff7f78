//! Antipodal contact pairs on a mesh: surface points whose inward normal line leaves the mesh
//! through a face whose normal lies within the friction cone of that line.

use nalgebra::Vector3;
use parry3d_f64::math::Vector as PVector;
use parry3d_f64::query::{Ray, RayCast};
use parry3d_f64::shape::TriMesh;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::sets::GraspSetSettings;
use crate::collision::TriangleMesh;
use crate::{Error, Result};

/// Two contacts facing each other across the object.
pub(super) struct ContactPair {
    /// Midway between the contacts.
    pub centre: Vector3<f64>,
    /// Unit direction from the first contact to the second.
    pub closing: Vector3<f64>,
    pub width: f64,
}

fn vertex(mesh: &TriangleMesh, index: u32) -> Vector3<f64> {
    Vector3::from(mesh.vertices()[index as usize])
}

/// Samples `settings.mesh_samples` points over the surface (by area, seeded) and keeps those
/// whose line along the inward normal meets the far side within the friction cone.
pub(super) fn antipodal_pairs(mesh: &TriangleMesh, settings: &GraspSetSettings) -> Result<Vec<ContactPair>> {
    let vertices = mesh.vertices().iter().map(|v| PVector::new(v[0], v[1], v[2])).collect();
    let trimesh =
        TriMesh::new(vertices, mesh.triangles().to_vec()).map_err(|e| Error::invalid("object mesh", format!("cannot build a triangle mesh: {e:?}")))?;
    let areas: Vec<f64> =
        mesh.triangles().iter().map(|t| (vertex(mesh, t[1]) - vertex(mesh, t[0])).cross(&(vertex(mesh, t[2]) - vertex(mesh, t[0]))).norm() / 2.0).collect();
    let total: f64 = areas.iter().sum();
    if total <= 0.0 || !total.is_finite() {
        return Err(Error::invalid("object mesh", "has no surface area"));
    }
    let cumulative: Vec<f64> = areas.iter().scan(0.0, |sum, a| Some(*sum + a)).map(|a| a / total).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
    let cos_friction = settings.friction_angle.cos();
    let mut pairs = Vec::new();
    for _ in 0..settings.mesh_samples {
        let pick = rng.random::<f64>();
        let index = cumulative.partition_point(|&c| c < pick).min(mesh.triangles().len() - 1);
        let [a, b, c] = mesh.triangles()[index].map(|i| vertex(mesh, i));
        let normal = (b - a).cross(&(c - a));
        if normal.norm() == 0.0 {
            continue;
        }
        let outward = normal.normalize();
        let (mut u, mut v) = (rng.random::<f64>(), rng.random::<f64>());
        if u + v > 1.0 {
            (u, v) = (1.0 - u, 1.0 - v);
        }
        let point = a + (b - a) * u + (c - a) * v;
        let inward = -outward;
        // Start just inside, so that the ray does not hit the face it starts on.
        let start = point + inward * 1e-7;
        let ray = Ray::new(PVector::new(start.x, start.y, start.z), PVector::new(inward.x, inward.y, inward.z));
        let Some(hit) = trimesh.cast_local_ray_and_get_normal(&ray, f64::MAX, false) else { continue };
        let exit_normal = Vector3::new(hit.normal.x, hit.normal.y, hit.normal.z);
        if exit_normal.dot(&inward).abs() < cos_friction * exit_normal.norm() {
            continue;
        }
        let width = hit.time_of_impact + 1e-7;
        pairs.push(ContactPair { centre: point + inward * (width / 2.0), closing: inward, width });
    }
    Ok(pairs)
}
