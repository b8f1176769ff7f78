//! Rigid transforms as a rotation matrix plus a translation.
//!
//! A matrix (not a quaternion) because the hot loops compose transforms and map
//! points far more often than they interpolate rotations.

use nalgebra::{Matrix3, Matrix4, Rotation3, UnitQuaternion, Vector3};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    pub rotation: Matrix3<f64>,
    pub translation: Vector3<f64>,
}

impl Default for Frame {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Frame {
    pub const IDENTITY: Frame = Frame {
        rotation: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        translation: Vector3::new(0.0, 0.0, 0.0),
    };

    pub fn new(rotation: Matrix3<f64>, translation: Vector3<f64>) -> Self {
        Self {
            rotation,
            translation,
        }
    }

    /// URDF convention: fixed-axis roll, pitch, yaw, i.e. R = Rz(yaw) Ry(pitch) Rx(roll).
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        let rotation = Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]).into_inner();
        Self::new(rotation, Vector3::from(xyz))
    }

    pub fn from_translation(xyz: [f64; 3]) -> Self {
        Self::new(Matrix3::identity(), Vector3::from(xyz))
    }

    #[inline(always)]
    pub fn compose(&self, other: &Frame) -> Frame {
        Frame {
            rotation: self.rotation * other.rotation,
            translation: self.rotation * other.translation + self.translation,
        }
    }

    #[inline(always)]
    pub fn transform_point(&self, point: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * point + self.translation
    }

    pub fn inverse(&self) -> Frame {
        let rt = self.rotation.transpose();
        Frame {
            rotation: rt,
            translation: -(rt * self.translation),
        }
    }

    /// Rotation about this frame's own z axis by `angle`, applied on the right.
    #[inline(always)]
    pub fn rotate_local_z(&mut self, sin: f64, cos: f64) {
        let x = self.rotation.column(0).into_owned();
        let y = self.rotation.column(1).into_owned();
        self.rotation.set_column(0, &(x * cos + y * sin));
        self.rotation.set_column(1, &(y * cos - x * sin));
    }

    /// Translation along this frame's own z axis, applied on the right.
    #[inline(always)]
    pub fn translate_local_z(&mut self, distance: f64) {
        self.translation += self.rotation.column(2) * distance;
    }

    /// Row-major 4x4 homogeneous matrix.
    pub fn to_matrix_row_major(&self, out: &mut [f64]) {
        debug_assert!(out.len() >= 16);
        for r in 0..3 {
            for c in 0..3 {
                out[r * 4 + c] = self.rotation[(r, c)];
            }
            out[r * 4 + 3] = self.translation[r];
        }
        out[12] = 0.0;
        out[13] = 0.0;
        out[14] = 0.0;
        out[15] = 1.0;
    }

    pub fn to_matrix4(&self) -> Matrix4<f64> {
        let mut m = Matrix4::identity();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rotation);
        m.fixed_view_mut::<3, 1>(0, 3).copy_from(&self.translation);
        m
    }

    /// Reads a row-major 4x4 matrix, checking that it is a rigid transform.
    pub fn from_matrix_row_major(field: &str, m: &[f64]) -> crate::Result<Frame> {
        if m.len() != 16 {
            return Err(crate::Error::shape(field, "16 values (a 4x4 matrix)", m.len().to_string()));
        }
        crate::error::check_finite(field, m)?;
        let rotation = Matrix3::new(m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]);
        let orthogonality_error = (rotation.transpose() * rotation - Matrix3::identity()).abs().max();
        if orthogonality_error > 1e-6 || rotation.determinant() < 0.0 {
            return Err(crate::Error::invalid(
                field,
                format!("rotation part is not a proper rotation (|RᵀR − I| = {orthogonality_error:.3e}, det = {:.6})", rotation.determinant()),
            ));
        }
        if m[12].abs() > 1e-9 || m[13].abs() > 1e-9 || m[14].abs() > 1e-9 || (m[15] - 1.0).abs() > 1e-9 {
            return Err(crate::Error::invalid(field, format!("last row must be [0, 0, 0, 1], got [{}, {}, {}, {}]", m[12], m[13], m[14], m[15])));
        }
        Ok(Frame::new(rotation, Vector3::new(m[3], m[7], m[11])))
    }

    pub fn quaternion(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::from_matrix(&self.rotation)
    }
}

/// A rotation that maps the z axis onto `axis` (a unit vector), the shortest such rotation.
pub fn rotation_z_to(axis: &Vector3<f64>) -> Matrix3<f64> {
    let z = Vector3::z();
    match Rotation3::rotation_between(&z, axis) {
        Some(r) => r.into_inner(),
        // Antiparallel: any half turn about an axis perpendicular to z.
        None => Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI).into_inner(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rpy_matches_urdf_convention() {
        // A pure yaw of 90° maps x onto y.
        let f = Frame::from_xyz_rpy([0.0; 3], [0.0, 0.0, std::f64::consts::FRAC_PI_2]);
        let x = f.rotation * Vector3::x();
        assert!((x - Vector3::y()).norm() < 1e-12);
        // Roll then pitch: R = Ry(p) Rx(r).
        let (r, p) = (0.3, -0.7);
        let f = Frame::from_xyz_rpy([0.0; 3], [r, p, 0.0]);
        let expected = Rotation3::from_axis_angle(&Vector3::y_axis(), p) * Rotation3::from_axis_angle(&Vector3::x_axis(), r);
        assert!((f.rotation - expected.into_inner()).abs().max() < 1e-12);
    }

    #[test]
    fn local_z_rotation_equals_matrix_product() {
        let mut f = Frame::from_xyz_rpy([0.1, 0.2, 0.3], [0.4, 0.5, 0.6]);
        let expected = f.rotation * Rotation3::from_axis_angle(&Vector3::z_axis(), 0.9).into_inner();
        f.rotate_local_z(0.9f64.sin(), 0.9f64.cos());
        assert!((f.rotation - expected).abs().max() < 1e-12);
    }

    #[test]
    fn inverse_round_trips() {
        let f = Frame::from_xyz_rpy([0.1, -0.2, 0.3], [1.4, -0.5, 2.6]);
        let id = f.compose(&f.inverse());
        assert!((id.rotation - Matrix3::identity()).abs().max() < 1e-12);
        assert!(id.translation.norm() < 1e-12);
    }

    #[test]
    fn z_to_axis_maps_z() {
        for axis in [Vector3::x(), -Vector3::z(), Vector3::new(0.3, -0.4, 0.5).normalize(), Vector3::z()] {
            let r = rotation_z_to(&axis);
            assert!((r * Vector3::z() - axis).norm() < 1e-12);
            assert!((r.determinant() - 1.0).abs() < 1e-12);
        }
    }
}
