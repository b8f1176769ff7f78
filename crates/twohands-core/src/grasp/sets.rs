//! Grasp sets in the object frame for each shape: the candidates that Algorithm 2 filters.
//!
//! Every grasp puts the TCP on the line between the two contacts, as deep into the jaws as the
//! palm allows (`Gripper::palm_depth` less `palm_clearance` behind the contact line), so the
//! palm never touches the object by construction; whether the arm reaches it, and whether the
//! rest of the hand clears the world, is the feasibility check's business.

use std::f64::consts::{PI, TAU};

use nalgebra::{Matrix3, Vector3};

use super::antipodal::antipodal_pairs;
use super::candidate::Grasp;
use crate::collision::Primitive;
use crate::math::Frame;
use crate::model::Gripper;
use crate::{Error, Result};

/// How densely each shape's grasps are sampled, and the hand's margins. Headings and rolls are
/// spread over a full turn: a parallel gripper turned by half a turn about its approach axis
/// takes the same contacts, but the arm reaches it with another wrist configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct GraspSetSettings {
    /// Side grasps of cylinders and capsules: approach headings around the axis.
    pub side_headings: usize,
    /// Side grasps: heights along the axis (and positions along a box's free axis).
    pub levels: usize,
    /// Grasps at a cylinder's or capsule's ends: rolls about the axis.
    pub end_rolls: usize,
    /// Spheres: approach directions (a Fibonacci sphere) and rolls about each.
    pub sphere_directions: usize,
    pub sphere_rolls: usize,
    /// Meshes: surface samples tried as a first contact, and rolls about each contact line.
    pub mesh_samples: usize,
    pub mesh_rolls: usize,
    /// Meshes: largest angle between a contact normal and the closing line [rad].
    pub friction_angle: f64,
    /// Opening beyond the object's width that a grasp needs [m].
    pub clearance: f64,
    /// Gap left between the object and the palm [m].
    pub palm_clearance: f64,
    /// The contact line stays this far from a face's edge or a cylinder's end [m].
    pub edge_margin: f64,
    pub pregrasp_distance: f64,
    pub retreat_distance: f64,
    /// Seeds the mesh surface sampling.
    pub seed: u64,
}

impl Default for GraspSetSettings {
    fn default() -> Self {
        Self {
            side_headings: 12,
            levels: 3,
            end_rolls: 8,
            sphere_directions: 24,
            sphere_rolls: 4,
            mesh_samples: 120,
            mesh_rolls: 6,
            friction_angle: 15f64.to_radians(),
            clearance: 0.01,
            palm_clearance: 0.005,
            edge_margin: 0.015,
            pregrasp_distance: 0.08,
            retreat_distance: 0.08,
            seed: 0,
        }
    }
}

impl GraspSetSettings {
    pub fn validate(&self) -> Result<()> {
        for (field, count) in [
            ("side_headings", self.side_headings),
            ("levels", self.levels),
            ("end_rolls", self.end_rolls),
            ("sphere_directions", self.sphere_directions),
            ("sphere_rolls", self.sphere_rolls),
            ("mesh_samples", self.mesh_samples),
            ("mesh_rolls", self.mesh_rolls),
        ] {
            if count == 0 {
                return Err(Error::invalid(format!("grasps.{field}"), "must be at least 1, got 0"));
            }
        }
        for (field, value) in [
            ("clearance", self.clearance),
            ("palm_clearance", self.palm_clearance),
            ("edge_margin", self.edge_margin),
            ("pregrasp_distance", self.pregrasp_distance),
            ("retreat_distance", self.retreat_distance),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(Error::invalid(format!("grasps.{field}"), format!("must be non-negative and finite, got {value}")));
            }
        }
        if !(self.friction_angle > 0.0 && self.friction_angle < PI / 2.0) {
            return Err(Error::invalid("grasps.friction_angle", format!("must be in (0, π/2) rad, got {}", self.friction_angle)));
        }
        Ok(())
    }
}

/// Builds grasps one after another, numbering them.
struct GraspSetBuilder<'a> {
    max_opening: f64,
    /// The jaws' gap when closed: a narrower object is not squeezed.
    closed_width: f64,
    settings: &'a GraspSetSettings,
    /// How far the object may reach behind the contact line before it would touch the palm.
    depth: f64,
    grasps: Vec<Grasp>,
}

impl GraspSetBuilder<'_> {
    fn fits(&self, width: f64) -> bool {
        width > self.closed_width && width + self.settings.clearance <= self.max_opening
    }

    /// A grasp with the TCP at `position`, approaching along `approach` and closing along
    /// `closing` (unit vectors, perpendicular), and its half-turn twin.
    fn push_pair(&mut self, position: Vector3<f64>, approach: Vector3<f64>, closing: Vector3<f64>, width: f64) {
        for closing in [closing, -closing] {
            let rotation = Matrix3::from_columns(&[closing.cross(&approach), closing, approach]);
            self.grasps.push(Grasp {
                id: self.grasps.len(),
                tcp_in_object: Frame::new(rotation, position),
                width,
                pregrasp_distance: self.settings.pregrasp_distance,
                retreat_distance: self.settings.retreat_distance,
            });
        }
    }

    /// Positions `levels` along `[-half, half]` shrunk by the edge margin (the middle alone when
    /// nothing is left).
    fn levels(&self, half: f64) -> Vec<f64> {
        let usable = half - self.settings.edge_margin;
        let n = self.settings.levels;
        if usable <= 0.0 || n == 1 {
            return vec![0.0];
        }
        (0..n).map(|i| -usable + 2.0 * usable * i as f64 / (n - 1) as f64).collect()
    }

    /// Side grasps around a z-aligned round body of `radius` whose side spans `[-half, half]`.
    fn round_sides(&mut self, radius: f64, half: f64) {
        if !self.fits(2.0 * radius) || radius > self.depth {
            return;
        }
        for z in self.levels(half) {
            for k in 0..self.settings.side_headings {
                let heading = TAU * k as f64 / self.settings.side_headings as f64;
                let outward = Vector3::new(heading.cos(), heading.sin(), 0.0);
                self.push_pair(Vector3::new(0.0, 0.0, z), -outward, Vector3::new(-heading.sin(), heading.cos(), 0.0), 2.0 * radius);
            }
        }
    }

    /// Grasps at both ends of a z-aligned body: the hand comes along the axis and closes across a
    /// section of `width`, the contact line `reach` in from the end's tip.
    fn round_ends(&mut self, end: f64, width: f64, reach: f64) {
        if !self.fits(width) {
            return;
        }
        let inset = reach.min(self.depth);
        for sign in [1.0, -1.0] {
            for k in 0..self.settings.end_rolls {
                let roll = PI * k as f64 / self.settings.end_rolls as f64;
                let closing = Vector3::new(roll.cos(), roll.sin(), 0.0);
                let approach = Vector3::new(0.0, 0.0, -sign);
                // push_pair adds the half-turn twin, so rolls cover half a turn.
                self.push_pair(Vector3::new(0.0, 0.0, sign * (end - inset)), approach, closing, width);
            }
        }
    }

    fn cuboid(&mut self, half: [f64; 3]) {
        let axis = |i: usize| Vector3::ith(i, 1.0);
        for closing in 0..3 {
            let width = 2.0 * half[closing];
            if !self.fits(width) {
                continue;
            }
            for along in (0..3).filter(|&a| a != closing) {
                let free = 3 - closing - along;
                let inset = half[along].min(self.depth);
                for sign in [1.0, -1.0] {
                    for level in self.levels(half[free]) {
                        let position = axis(along) * (sign * (half[along] - inset)) + axis(free) * level;
                        self.push_pair(position, axis(along) * -sign, axis(closing), width);
                    }
                }
            }
        }
    }

    fn sphere(&mut self, radius: f64) {
        if !self.fits(2.0 * radius) || radius > self.depth {
            return;
        }
        let n = self.settings.sphere_directions;
        for i in 0..n {
            // A Fibonacci sphere: near-uniform directions, deterministic.
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let angle = i as f64 * PI * (3.0 - 5f64.sqrt());
            let outward = Vector3::new((1.0 - z * z).sqrt() * angle.cos(), (1.0 - z * z).sqrt() * angle.sin(), z);
            let (u, v) = perpendiculars(&outward);
            for k in 0..self.settings.sphere_rolls {
                let roll = PI * k as f64 / self.settings.sphere_rolls as f64;
                self.push_pair(Vector3::zeros(), -outward, u * roll.cos() + v * roll.sin(), 2.0 * radius);
            }
        }
    }
}

/// Two unit vectors perpendicular to `axis` and to each other.
pub(super) fn perpendiculars(axis: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let helper = if axis.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
    let u = axis.cross(&helper).normalize();
    (u, axis.cross(&u))
}

/// The grasp set of `shape` (in its own frame, as collision shapes are: cylinders and capsules
/// along z, centred) for `gripper`. Empty when no section of the object fits the jaws; the
/// caller reports that with the object's and the gripper's widths.
pub fn grasp_set(shape: &Primitive, gripper: &Gripper, settings: &GraspSetSettings) -> Result<Vec<Grasp>> {
    settings.validate()?;
    shape.validate("object")?;
    let palm_depth = gripper.palm_depth.ok_or_else(|| {
        Error::invalid(
            "gripper.palm_depth",
            "unknown: the palm's geometry is a mesh, so give palm_depth (TCP to palm along the approach axis, in metres) in the robot config",
        )
    })?;
    let mut builder = GraspSetBuilder {
        max_opening: gripper.opening()?,
        closed_width: gripper.closed_width,
        settings,
        depth: palm_depth - settings.palm_clearance,
        grasps: Vec::new(),
    };
    if builder.depth <= 0.0 {
        return Err(Error::invalid(
            "grasps.palm_clearance",
            format!("{} m leaves no room in front of a palm {palm_depth} m behind the TCP", settings.palm_clearance),
        ));
    }
    match shape {
        Primitive::Cylinder { radius, half_length } => {
            builder.round_sides(*radius, *half_length);
            builder.round_ends(*half_length, 2.0 * radius, *half_length);
        }
        Primitive::Capsule { radius, half_length } => {
            builder.round_sides(*radius, *half_length);
            // Across the hemispherical cap, the contact line one radius in from the tip.
            builder.round_ends(half_length + radius, 2.0 * radius, *radius);
        }
        Primitive::Box { half } => builder.cuboid(*half),
        Primitive::Sphere { radius } => builder.sphere(*radius),
        Primitive::Mesh(mesh) => {
            for pair in antipodal_pairs(mesh, settings)? {
                if !builder.fits(pair.width) {
                    continue;
                }
                let (u, v) = perpendiculars(&pair.closing);
                for k in 0..settings.mesh_rolls {
                    let roll = TAU * k as f64 / settings.mesh_rolls as f64;
                    let approach = u * roll.cos() + v * roll.sin();
                    // The object behind the contact line, along −approach, must clear the palm.
                    let behind = mesh.vertices().iter().map(|p| -(Vector3::from(*p) - pair.centre).dot(&approach)).fold(f64::NEG_INFINITY, f64::max);
                    if behind <= builder.depth {
                        let rotation = Matrix3::from_columns(&[pair.closing.cross(&approach), pair.closing, approach]);
                        builder.grasps.push(Grasp {
                            id: builder.grasps.len(),
                            tcp_in_object: Frame::new(rotation, pair.centre),
                            width: pair.width,
                            pregrasp_distance: settings.pregrasp_distance,
                            retreat_distance: settings.retreat_distance,
                        });
                    }
                }
            }
        }
    }
    Ok(builder.grasps)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gripper() -> Gripper {
        Gripper { finger_joints: vec![0, 1], closed: vec![0.0; 2], open: vec![0.05; 2], max_opening: Some(0.10), closed_width: 0.0, palm_depth: Some(0.05) }
    }

    /// The two contact points of a grasp: along the closing axis, half the width from the TCP.
    fn contacts(grasp: &Grasp) -> [Vector3<f64>; 2] {
        let y = grasp.tcp_in_object.rotation.column(1).into_owned();
        let c = grasp.tcp_in_object.translation;
        [c + y * grasp.width / 2.0, c - y * grasp.width / 2.0]
    }

    #[test]
    fn cylinder_grasps_touch_the_surface_and_clear_the_palm() {
        let shape = Primitive::Cylinder { radius: 0.035, half_length: 0.14 };
        let grasps = grasp_set(&shape, &gripper(), &GraspSetSettings::default()).unwrap();
        let settings = GraspSetSettings::default();
        assert_eq!(grasps.len(), 2 * settings.side_headings * settings.levels + 2 * 2 * settings.end_rolls);
        for grasp in &grasps {
            let rotation = grasp.tcp_in_object.rotation;
            assert!((rotation.transpose() * rotation - Matrix3::identity()).abs().max() < 1e-12 && rotation.determinant() > 0.0);
            for contact in contacts(grasp) {
                assert!(shape.signed_distance(&contact).abs() < 1e-9, "contact {contact:?} off the surface");
            }
            // The palm face, palm_depth behind the TCP, is outside the object.
            let palm = grasp.tcp_in_object.translation - grasp.approach() * 0.05;
            assert!(shape.signed_distance(&palm) >= 0.005 - 1e-9);
        }
        assert!(grasps.iter().enumerate().all(|(i, g)| g.id == i));
    }

    #[test]
    fn box_faces_wider_than_the_stroke_get_no_grasps() {
        let shape = Primitive::Box { half: [0.03, 0.2, 0.04] };
        let grasps = grasp_set(&shape, &gripper(), &GraspSetSettings::default()).unwrap();
        assert!(!grasps.is_empty());
        for grasp in &grasps {
            assert!(grasp.width <= 0.09 + 1e-12);
            let closing = grasp.tcp_in_object.rotation.column(1).into_owned();
            assert!(closing.y.abs() < 1e-12, "closing across the 0.4 m faces: {closing:?}");
            for contact in contacts(grasp) {
                assert!(shape.signed_distance(&contact).abs() < 1e-9);
            }
        }
        assert!(grasp_set(&Primitive::Box { half: [0.3; 3] }, &gripper(), &GraspSetSettings::default()).unwrap().is_empty());
    }

    #[test]
    fn faces_narrower_than_the_closed_jaws_get_no_grasps() {
        // A 3 x 6 x 8 cm box in jaws that stop 4 cm apart: only the 6 and 8 cm faces are taken.
        let jaws = Gripper { closed_width: 0.04, ..gripper() };
        let grasps = grasp_set(&Primitive::Box { half: [0.015, 0.03, 0.04] }, &jaws, &GraspSetSettings::default()).unwrap();
        assert!(!grasps.is_empty());
        assert!(grasps.iter().all(|g| g.width > 0.04), "{:?}", grasps.iter().map(|g| g.width).collect::<Vec<_>>());
        assert!(grasp_set(&Primitive::Sphere { radius: 0.015 }, &jaws, &GraspSetSettings::default()).unwrap().is_empty());
    }

    #[test]
    fn sphere_grasps_point_at_the_centre() {
        let grasps = grasp_set(&Primitive::Sphere { radius: 0.04 }, &gripper(), &GraspSetSettings::default()).unwrap();
        assert_eq!(grasps.len(), 24 * 4 * 2);
        assert!(grasps.iter().all(|g| g.tcp_in_object.translation.norm() < 1e-12 && (g.width - 0.08).abs() < 1e-12));
    }

    /// A closed box mesh of half extents `half`, triangles wound outward.
    fn box_mesh(half: [f64; 3]) -> crate::collision::TriangleMesh {
        let vertices = (0..8)
            .map(|i| [(i & 1) as f64 * 2.0 - 1.0, (i >> 1 & 1) as f64 * 2.0 - 1.0, (i >> 2 & 1) as f64 * 2.0 - 1.0])
            .map(|v| [v[0] * half[0], v[1] * half[1], v[2] * half[2]])
            .collect();
        let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
        let triangles = quads.iter().flat_map(|q: &[u32; 4]| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect();
        crate::collision::TriangleMesh::new(vertices, triangles)
    }

    #[test]
    fn mesh_grasps_are_antipodal_across_the_narrow_faces() {
        let half = [0.03, 0.2, 0.04];
        let mesh = std::sync::Arc::new(box_mesh(half));
        let grasps = grasp_set(&Primitive::Mesh(mesh), &gripper(), &GraspSetSettings::default()).unwrap();
        assert!(grasps.len() > 50, "{} grasps", grasps.len());
        let solid = Primitive::Box { half };
        for grasp in &grasps {
            assert!((grasp.width - 0.06).abs() < 1e-6 || (grasp.width - 0.08).abs() < 1e-6, "width {}", grasp.width);
            for contact in contacts(grasp) {
                assert!(solid.signed_distance(&contact).abs() < 1e-6);
            }
            // The object stays in front of the palm.
            let palm = grasp.tcp_in_object.translation - grasp.approach() * 0.05;
            assert!(solid.signed_distance(&palm) >= 0.005 - 1e-9);
        }
        let again = grasp_set(&Primitive::Mesh(std::sync::Arc::new(box_mesh(half))), &gripper(), &GraspSetSettings::default()).unwrap();
        assert_eq!(grasps, again, "the same seed gives the same grasps");
    }

    #[test]
    fn bad_settings_name_the_field() {
        let settings = GraspSetSettings { levels: 0, ..Default::default() };
        let error = grasp_set(&Primitive::Sphere { radius: 0.04 }, &gripper(), &settings).unwrap_err().to_string();
        assert!(error.contains("grasps.levels"), "{error}");
        let unknown_palm = Gripper { palm_depth: None, ..gripper() };
        let error = grasp_set(&Primitive::Sphere { radius: 0.04 }, &unknown_palm, &GraspSetSettings::default()).unwrap_err().to_string();
        assert!(error.contains("palm_depth"), "{error}");
        let unknown_opening = Gripper { max_opening: None, ..gripper() };
        let error = grasp_set(&Primitive::Sphere { radius: 0.04 }, &unknown_opening, &GraspSetSettings::default()).unwrap_err().to_string();
        assert!(error.contains("gripper.max_opening"), "{error}");
    }
}
