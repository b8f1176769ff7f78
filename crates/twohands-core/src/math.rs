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
    pub const IDENTITY: Frame = Frame { rotation: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0), translation: Vector3::new(0.0, 0.0, 0.0) };

    pub fn new(rotation: Matrix3<f64>, translation: Vector3<f64>) -> Self {
        Self { rotation, translation }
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
        Frame { rotation: self.rotation * other.rotation, translation: self.rotation * other.translation + self.translation }
    }

    #[inline(always)]
    pub fn transform_point(&self, point: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * point + self.translation
    }

    pub fn inverse(&self) -> Frame {
        let rt = self.rotation.transpose();
        Frame { rotation: rt, translation: -(rt * self.translation) }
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

/// `angle` brought into [−π, π] by whole turns: how continuous joints are looked up, in the
/// clearance tables (which span [−π, π]) and in f32 lanes (which keep their precision there).
#[inline]
pub fn wrap_to_pi(angle: f64) -> f64 {
    angle - std::f64::consts::TAU * (angle / std::f64::consts::TAU).round()
}

/// sin and cos of `x` together, branch-light and inlinable: about 3× faster than libm's `sincos`
/// on joint angles, within 1 ulp-level error on |x| ≤ 1e4 (beyond that it defers to libm).
///
/// Quadrant reduction with a three-part π/2 (Cody–Waite), then the classic minimax
/// polynomials for sin and cos on [-π/4, π/4] (coefficients as published in Cephes).
#[inline(always)]
#[allow(clippy::excessive_precision)] // the published coefficients, digit for digit
pub fn sin_cos(x: f64) -> (f64, f64) {
    // Negated so that NaN takes libm's path too.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    if !(x.abs() <= 1e4) {
        return x.sin_cos();
    }
    const PIO2_1: f64 = 1.570_796_251_296_997_070_31;
    const PIO2_2: f64 = 7.549_789_415_861_596_353_36e-8;
    const PIO2_3: f64 = 5.390_302_858_158_119_052_9e-15;
    let quadrant = (x * std::f64::consts::FRAC_2_PI).round();
    let y = ((x - quadrant * PIO2_1) - quadrant * PIO2_2) - quadrant * PIO2_3;
    let z = y * y;
    let sin_poly = 1.589_623_015_765_465_680_60e-10;
    let sin_poly = sin_poly * z - 2.505_074_776_285_780_728_66e-8;
    let sin_poly = sin_poly * z + 2.755_731_362_138_572_452_13e-6;
    let sin_poly = sin_poly * z - 1.984_126_982_958_953_859_96e-4;
    let sin_poly = sin_poly * z + 8.333_333_333_322_118_588_78e-3;
    let sin_poly = sin_poly * z - 1.666_666_666_666_663_072_95e-1;
    let sin = y + y * z * sin_poly;
    let cos_poly = -1.135_853_652_138_768_173_00e-11;
    let cos_poly = cos_poly * z + 2.087_570_084_197_473_167_78e-9;
    let cos_poly = cos_poly * z - 2.755_731_417_929_673_881_12e-7;
    let cos_poly = cos_poly * z + 2.480_158_728_885_170_453_48e-5;
    let cos_poly = cos_poly * z - 1.388_888_888_887_305_641_16e-3;
    let cos_poly = cos_poly * z + 4.166_666_666_666_659_292_18e-2;
    let cos = 1.0 - 0.5 * z + z * z * cos_poly;
    match (quadrant as i64) & 3 {
        0 => (sin, cos),
        1 => (cos, -sin),
        2 => (-sin, -cos),
        _ => (-cos, sin),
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
    fn sin_cos_matches_libm() {
        let mut worst: f64 = 0.0;
        for i in 0..2_000_000 {
            let x = -20.0 + 40.0 * (i as f64 / 2_000_000.0) + 1e-7 * (i % 7) as f64;
            let (s, c) = sin_cos(x);
            let (es, ec) = x.sin_cos();
            worst = worst.max((s - es).abs()).max((c - ec).abs());
        }
        assert!(worst < 5e-16, "worst error {worst:e}");
        for x in [0.0, -0.0, std::f64::consts::FRAC_PI_4, std::f64::consts::PI, 1e4, 1e5, -3e7] {
            let (s, c) = sin_cos(x);
            assert!((s - x.sin()).abs() < 1e-15 && (c - x.cos()).abs() < 1e-15, "{x}");
        }
        assert!(sin_cos(f64::NAN).0.is_nan());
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
