//! Collision primitives: their signed distance (for sphere fitting), bounds, and exact parry shapes.

use std::collections::HashMap;
use std::sync::Arc;

use nalgebra::{Matrix3, Vector3};
use parry3d_f64::math::{Matrix as PMatrix, Pose as PPose, Rotation as PRotation, Vector as PVector};
use parry3d_f64::query::PointQuery;
use parry3d_f64::shape::{SharedShape, TriMesh, TriMeshFlags};

use crate::math::Frame;
use crate::{Error, Result};

/// A triangle mesh in its own frame.
#[derive(Clone, Debug)]
pub struct TriangleMesh {
    vertices: Vec<[f64; 3]>,
    triangles: Vec<[u32; 3]>,
    /// The vertices' axis-aligned bounds, kept because a mesh's signed distance is its box's.
    bounds: (Vector3<f64>, Vector3<f64>),
}

impl TriangleMesh {
    pub fn new(vertices: Vec<[f64; 3]>, triangles: Vec<[u32; 3]>) -> TriangleMesh {
        let mut lower = Vector3::repeat(f64::INFINITY);
        let mut upper = Vector3::repeat(f64::NEG_INFINITY);
        for v in &vertices {
            let v = Vector3::from(*v);
            lower = lower.inf(&v);
            upper = upper.sup(&v);
        }
        TriangleMesh { vertices, triangles, bounds: (lower, upper) }
    }

    pub fn vertices(&self) -> &[[f64; 3]] {
        &self.vertices
    }

    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// Axis-aligned bounds of the vertices, in the mesh's frame.
    pub fn bounds(&self) -> (Vector3<f64>, Vector3<f64>) {
        self.bounds
    }

    /// The mesh scaled per axis (factors nonzero). A scale of negative determinant mirrors the
    /// mesh, which turns each triangle's winding inside out: it is reversed, so that the normals
    /// of a closed mesh still point out.
    pub fn scaled(&self, scale: [f64; 3]) -> TriangleMesh {
        let mirrored = scale[0] * scale[1] * scale[2] < 0.0;
        TriangleMesh::new(
            self.vertices().iter().map(|v| [v[0] * scale[0], v[1] * scale[1], v[2] * scale[2]]).collect(),
            if mirrored { self.triangles().iter().map(|&[a, b, c]| [a, c, b]).collect() } else { self.triangles().to_vec() },
        )
    }

    /// The mesh as a solid, when it is closed: its vertices merged where they coincide, every
    /// edge shared by exactly two triangles that run it in opposite directions (watertight and
    /// consistently wound), wound so that the normals point out (positive volume). `None` for
    /// an open mesh, which is then a surface.
    pub fn as_solid(&self) -> Option<TriangleMesh> {
        let mut index_of: HashMap<[u64; 3], u32> = HashMap::new();
        let mut vertices = Vec::new();
        // Adding 0.0 turns -0.0 into 0.0, so that the two merge.
        let remap: Vec<u32> = self
            .vertices()
            .iter()
            .map(|v| {
                *index_of.entry(v.map(|x| (x + 0.0).to_bits())).or_insert_with(|| {
                    vertices.push(*v);
                    vertices.len() as u32 - 1
                })
            })
            .collect();
        let triangles: Vec<[u32; 3]> = self.triangles().iter().map(|t| t.map(|i| remap[i as usize])).collect();
        // Per undirected edge: how often it is run low → high, and high → low.
        let mut runs: HashMap<(u32, u32), (u32, u32)> = HashMap::with_capacity(triangles.len() * 3 / 2);
        for t in &triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                if a == b {
                    return None;
                }
                let entry = runs.entry((a.min(b), a.max(b))).or_default();
                if a < b {
                    entry.0 += 1;
                } else {
                    entry.1 += 1;
                }
            }
        }
        if runs.values().any(|&r| r != (1, 1)) {
            return None;
        }
        let volume = signed_volume(&vertices, &triangles);
        if !(volume.is_finite() && volume != 0.0) {
            return None;
        }
        let triangles = if volume > 0.0 { triangles } else { triangles.into_iter().map(|[a, b, c]| [a, c, b]).collect() };
        Some(TriangleMesh::new(vertices, triangles))
    }
}

/// The volume a closed mesh encloses: positive when its normals point out.
fn signed_volume(vertices: &[[f64; 3]], triangles: &[[u32; 3]]) -> f64 {
    triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| Vector3::from(vertices[i as usize]));
            a.dot(&b.cross(&c)) / 6.0
        })
        .sum()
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
    /// A shape as scenes write it: `kind` with its parameters in full sizes, "box" [sx, sy, sz],
    /// "cylinder" or "capsule" [radius, length], "sphere" [radius], or "mesh" with `mesh` and
    /// its scale per axis as parameters (none: unscaled). Errors name `field`; the values
    /// themselves are checked by [`Primitive::validate`].
    pub fn from_spec(field: &str, kind: &str, params: &[f64], mesh: Option<TriangleMesh>) -> Result<Primitive> {
        let need = |n: usize| {
            if params.len() == n {
                Ok(())
            } else {
                Err(Error::invalid(field, format!("a {kind} takes {n} parameters, got {}", params.len())))
            }
        };
        Ok(match kind {
            "box" => {
                need(3)?;
                Primitive::Box { half: [params[0] / 2.0, params[1] / 2.0, params[2] / 2.0] }
            }
            "cylinder" | "capsule" => {
                need(2)?;
                let (radius, half_length) = (params[0], params[1] / 2.0);
                if kind == "cylinder" {
                    Primitive::Cylinder { radius, half_length }
                } else {
                    Primitive::Capsule { radius, half_length }
                }
            }
            "sphere" => {
                need(1)?;
                Primitive::Sphere { radius: params[0] }
            }
            "mesh" => {
                let mesh = mesh.ok_or_else(|| Error::invalid(field, "a mesh needs vertices and faces"))?;
                if params.is_empty() {
                    Primitive::Mesh(Arc::new(mesh))
                } else {
                    need(3)?;
                    let scale = [params[0], params[1], params[2]];
                    crate::model::check_mesh_scale(&format!("{field}.scale"), scale)?;
                    Primitive::Mesh(Arc::new(mesh.scaled(scale)))
                }
            }
            other => return Err(Error::invalid(field, format!("unknown shape type '{other}' (box, cylinder, capsule, sphere, mesh)"))),
        })
    }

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
                if mesh.triangles().is_empty() {
                    return Err(Error::invalid(field, "mesh has no triangles"));
                }
                let n = mesh.vertices().len() as u32;
                if let Some(t) = mesh.triangles().iter().find(|t| t.iter().any(|&i| i >= n)) {
                    return Err(Error::invalid(field, format!("triangle {t:?} indexes past the {n} vertices")));
                }
                if mesh.vertices().iter().flatten().any(|v| !v.is_finite()) {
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
                let (lower, upper) = mesh.bounds();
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
            Primitive::Mesh(mesh) => mesh.bounds(),
        }
    }

    /// Radius of a sphere about the frame origin that holds the shape.
    pub fn bounding_radius(&self) -> f64 {
        match self {
            Primitive::Mesh(mesh) => mesh.vertices().iter().map(|v| Vector3::from(*v).norm()).fold(0.0, f64::max),
            _ => {
                let (lower, upper) = self.local_bounds();
                lower.abs().sup(&upper.abs()).norm()
            }
        }
    }

    /// The shape grown by `margin` [m] on every side, holding its Minkowski sum with a ball (a
    /// box keeps its corners square); `None` for a mesh.
    pub fn grown_by(&self, margin: f64) -> Option<Primitive> {
        Some(match self {
            Primitive::Sphere { radius } => Primitive::Sphere { radius: radius + margin },
            Primitive::Box { half } => Primitive::Box { half: half.map(|h| h + margin) },
            Primitive::Cylinder { radius, half_length } => Primitive::Cylinder { radius: radius + margin, half_length: half_length + margin },
            Primitive::Capsule { radius, half_length } => Primitive::Capsule { radius: radius + margin, half_length: *half_length },
            Primitive::Mesh(_) => return None,
        })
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
            Primitive::Mesh(mesh) => (parry_trimesh(mesh)?, Frame::IDENTITY),
        })
    }
}

/// A mesh for parry: a closed mesh (see [`TriangleMesh::as_solid`]) as a solid, with the
/// pseudo-normals that tell inside from outside (`ORIENTED`); an open one as a surface. Each keeps
/// its connected components, so that a mesh lying inside a solid is found by one point of each.
fn parry_trimesh(mesh: &TriangleMesh) -> Result<SharedShape> {
    let solid = mesh.as_solid();
    let (source, flags) = match &solid {
        Some(solid) => (solid, TriMeshFlags::ORIENTED | TriMeshFlags::CONNECTED_COMPONENTS),
        None => (mesh, TriMeshFlags::MERGE_DUPLICATE_VERTICES | TriMeshFlags::CONNECTED_COMPONENTS),
    };
    let vertices = source.vertices().iter().map(|v| PVector::new(v[0], v[1], v[2])).collect();
    let trimesh = TriMesh::with_flags(vertices, source.triangles().to_vec(), flags)
        .map_err(|e| Error::invalid("mesh", format!("cannot build a triangle mesh: {e:?}")))?;
    Ok(SharedShape::new(trimesh))
}

/// The shape as a solid mesh, if it is one.
fn solid_trimesh(shape: &SharedShape) -> Option<&TriMesh> {
    shape.as_trimesh().filter(|mesh| mesh.pseudo_normals_if_oriented().is_some())
}

/// Whether a world point lies inside `shape` at `pose`, where that is a solid (closed) mesh;
/// false for every other shape, whose insides the surface queries see already.
pub fn inside_solid_mesh(pose: &PPose, shape: &SharedShape, point: PVector) -> bool {
    let Some(mesh) = solid_trimesh(shape) else { return false };
    let local = pose.inverse_transform_point(point);
    mesh.local_aabb().contains_local_point(local) && mesh.contains_local_point(local)
}

/// For two shapes whose surfaces do not meet: whether one lies inside the other, a solid mesh.
/// Each is connected (a mesh: per connected component), so one point of each piece decides:
/// a primitive's centre, a vertex of each component of a mesh.
pub fn one_inside_other(pa: &PPose, a: &SharedShape, pb: &PPose, b: &SharedShape) -> bool {
    let inside = |p_solid: &PPose, solid: &SharedShape, p_other: &PPose, other: &SharedShape| {
        if solid_trimesh(solid).is_none() {
            return false;
        }
        match other.as_trimesh() {
            Some(mesh) => match mesh.connected_components() {
                Some(components) => components.ranges.windows(2).any(|range| {
                    let face = components.grouped_faces[range[0]] as usize;
                    let vertex = mesh.vertices()[mesh.indices()[face][0] as usize];
                    inside_solid_mesh(p_solid, solid, p_other.transform_point(vertex))
                }),
                None => mesh.vertices().iter().any(|&v| inside_solid_mesh(p_solid, solid, p_other.transform_point(v))),
            },
            None => inside_solid_mesh(p_solid, solid, p_other.translation),
        }
    };
    inside(pa, a, pb, b) || inside(pb, b, pa, a)
}

fn box_sdf(p: &Vector3<f64>, half: &[f64; 3]) -> f64 {
    let q = Vector3::new(p.x.abs() - half[0], p.y.abs() - half[1], p.z.abs() - half[2]);
    q.sup(&Vector3::zeros()).norm() + q.max().min(0.0)
}

/// `shape` grown by `margin` on every side (its Minkowski sum with a ball): primitives stay
/// exact (round boxes and cylinders), a mesh or other shape becomes its rounded convex hull,
/// which holds it. A clearance kept from `shape` is contact with the grown one.
pub fn inflated(shape: &SharedShape, margin: f64) -> SharedShape {
    use parry3d_f64::shape::TypedShape;
    if margin <= 0.0 {
        return shape.clone();
    }
    let hull = |points: &[PVector]| SharedShape::round_convex_hull(points, margin);
    let grown = match shape.as_typed_shape() {
        TypedShape::Ball(ball) => Some(SharedShape::ball(ball.radius + margin)),
        TypedShape::Cuboid(cuboid) => {
            let half = cuboid.half_extents;
            Some(SharedShape::round_cuboid(half.x, half.y, half.z, margin))
        }
        TypedShape::Cylinder(cylinder) => Some(SharedShape::round_cylinder(cylinder.half_height, cylinder.radius, margin)),
        TypedShape::Capsule(capsule) => Some(SharedShape::capsule(capsule.segment.a, capsule.segment.b, capsule.radius + margin)),
        TypedShape::TriMesh(mesh) => hull(mesh.vertices()),
        TypedShape::ConvexPolyhedron(polyhedron) => hull(polyhedron.points()),
        _ => None,
    };
    grown.unwrap_or_else(|| SharedShape::round_convex_hull(&shape.compute_local_aabb().vertices(), margin).expect("a box's corners have a hull"))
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
    fn specs_give_half_sizes_and_errors_name_the_field() {
        let spec = |kind: &str, params: &[f64]| Primitive::from_spec("obstacles['a']", kind, params, None);
        assert!(matches!(spec("box", &[0.2, 0.4, 0.6]).unwrap(), Primitive::Box { half } if half == [0.1, 0.2, 0.3]));
        assert!(matches!(spec("cylinder", &[0.05, 0.3]).unwrap(), Primitive::Cylinder { radius, half_length } if radius == 0.05 && half_length == 0.15));
        assert!(matches!(spec("capsule", &[0.05, 0.3]).unwrap(), Primitive::Capsule { radius, half_length } if radius == 0.05 && half_length == 0.15));
        assert!(matches!(spec("sphere", &[0.1]).unwrap(), Primitive::Sphere { radius } if radius == 0.1));
        let message = |kind: &str, params: &[f64]| spec(kind, params).unwrap_err().to_string();
        assert!(message("box", &[1.0]).contains("obstacles['a']: a box takes 3 parameters, got 1"), "{}", message("box", &[1.0]));
        assert!(message("cone", &[]).contains("unknown shape type 'cone'"));
        assert!(message("mesh", &[]).contains("a mesh needs vertices and faces"));
        let mirrored = Primitive::from_spec("object", "mesh", &[1.0, 1.0, 0.0], Some(palm())).unwrap_err().to_string();
        assert!(mirrored.contains("object.scale z"), "{mirrored}");
        let scaled = Primitive::from_spec("object", "mesh", &[2.0, 1.0, 1.0], Some(palm())).unwrap();
        assert!(matches!(scaled, Primitive::Mesh(mesh) if mesh.vertices().iter().any(|v| v[0] == 0.6)));
    }

    /// A 0.6 x 0.6 x 0.06 box, outward wound, with vertices repeated per triangle (as STL has them).
    fn palm() -> TriangleMesh {
        let corner = |i: u32| [if i & 1 == 0 { -0.3 } else { 0.3 }, if i & 2 == 0 { -0.3 } else { 0.3 }, if i & 4 == 0 { -0.03 } else { 0.03 }];
        let quads: [[u32; 4]; 6] = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
        let mut vertices = Vec::new();
        let mut triangles = Vec::new();
        for [a, b, c, d] in quads {
            for t in [[a, b, c], [a, c, d]] {
                let first = vertices.len() as u32;
                vertices.extend(t.map(corner));
                triangles.push([first, first + 1, first + 2]);
            }
        }
        TriangleMesh::new(vertices, triangles)
    }

    const PALM_VOLUME: f64 = 0.6 * 0.6 * 0.06;

    #[test]
    fn mirroring_keeps_the_normals_out() {
        let mesh = palm();
        assert!((signed_volume(mesh.vertices(), mesh.triangles()) - PALM_VOLUME).abs() < 1e-12);
        for scale in [[1.0, -1.0, 1.0], [-0.001, 0.001, 0.001], [-1.0, -1.0, -1.0], [2.0, -1.0, -1.0]] {
            let scaled = mesh.scaled(scale);
            let expected = PALM_VOLUME * (scale[0] * scale[1] * scale[2]).abs();
            let volume = signed_volume(scaled.vertices(), scaled.triangles());
            assert!((volume - expected).abs() < 1e-9 * expected, "{scale:?}: volume {volume}, the scaled mesh turned inside out");
        }
    }

    #[test]
    fn closed_meshes_are_solids_open_ones_surfaces() {
        let mesh = palm();
        let solid = mesh.as_solid().expect("a closed box");
        assert_eq!(solid.vertices().len(), 8);
        // Wound inward, it is still the solid, wound outward.
        let inverted = TriangleMesh::new(mesh.vertices().to_vec(), mesh.triangles().iter().map(|&[a, b, c]| [a, c, b]).collect());
        let turned = inverted.as_solid().unwrap();
        assert!(signed_volume(turned.vertices(), turned.triangles()) > 0.0);
        let open = TriangleMesh::new(mesh.vertices().to_vec(), mesh.triangles()[2..].to_vec());
        assert!(open.as_solid().is_none());
        let (palm, _) = Primitive::Mesh(Arc::new(mesh.clone())).to_parry().unwrap();
        let (surface, _) = Primitive::Mesh(Arc::new(open)).to_parry().unwrap();
        let (ball, _) = Primitive::Sphere { radius: 0.01 }.to_parry().unwrap();
        let at = |x: f64, y: f64, z: f64| PPose::from_translation(PVector::new(x, y, z));
        let origin = at(0.0, 0.0, 0.0);
        assert!(one_inside_other(&origin, &palm, &at(0.1, -0.2, 0.005), &ball));
        assert!(one_inside_other(&at(0.1, -0.2, 0.005), &ball, &origin, &palm));
        assert!(!one_inside_other(&origin, &palm, &at(0.1, -0.2, 0.05), &ball));
        assert!(!one_inside_other(&origin, &surface, &at(0.1, -0.2, 0.005), &ball));
        assert!(inside_solid_mesh(&origin, &palm, PVector::new(0.29, 0.29, 0.029)));
        assert!(!inside_solid_mesh(&origin, &palm, PVector::new(0.29, 0.31, 0.0)));
        // A mesh inside the solid: the palm shrunk tenfold, and mirrored.
        let (small, _) = Primitive::Mesh(Arc::new(mesh.scaled([0.1, -0.1, 0.1]))).to_parry().unwrap();
        assert!(one_inside_other(&origin, &palm, &at(0.0, 0.1, 0.0), &small));
        assert!(!one_inside_other(&origin, &palm, &at(0.0, 0.5, 0.0), &small));
    }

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
