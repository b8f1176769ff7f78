//! Closed-form IK of 7-DOF spherical–revolute–spherical (SRS) arms.
//!
//! Written in the product-of-exponentials form of the chain at q = 0, so it needs no DH table:
//! with axes ωᵢ and points pᵢ of the joints at q = 0 (world frame) and T₀ the TCP at q = 0,
//! FK(q) = e₁(q₁) ⋯ e₇(q₇) T₀ where eᵢ is the rotation by qᵢ about the line (pᵢ, ωᵢ).
//! Given the target T, g = T T₀⁻¹ = e₁ ⋯ e₇, and with S the shoulder point (axes 1–3 meet there)
//! and W the wrist point (axes 5–7 meet there):
//!
//! 1. W is fixed by e₅e₆e₇, so the wrist goes to W_t = g W; S is fixed by e₁e₂e₃, so the elbow
//!    must set |e₄ W − S| = |W_t − S| (Paden–Kahan subproblem 3: two values of q₄, the elbow branch).
//! 2. The elbow point E (on axis 4, fixed by e₄) must then lie on the circle of points at |E − S|
//!    from S and |E − W| from W_t. The swivel angle ψ places it on that circle; it is measured about
//!    n = (W_t − S)/|W_t − S| from the plane that contains n and the first joint's axis (the second
//!    joint's axis when n is nearly along the first). ψ is the redundancy parameter.
//! 3. For given q₄ and ψ the shoulder rotation R_s (e₁e₂e₃ about S) is the rotation that maps the
//!    triangle (S, E, e₄W) onto (S, E_t, W_t); split into q₁, q₂, q₃ (two branches).
//! 4. The wrist rotation R_w = (R_s R₄)ᵀ R_g splits into q₅, q₆, q₇ (two branches).
//!
//! So each ψ gives up to 2 × 2 × 2 = 8 solutions. The solver scans ψ from the seed configuration's
//! own swivel angle outwards, ±k·2π/steps, and returns the first solution within the joint limits,
//! checked by FK and accepted by the caller, preferring the one closest to the seed.

use nalgebra::{Matrix3, Vector3};

use super::step::{add_damped_step, error_norms, normal_matrix, pose_error};
use super::{pose_errors, wrap_into_limits, IkFailure, IkSettings, IkSolver, IkStats, IkWorkspace};
use crate::kinematics::{forward_kinematics, jacobian, ChainData};
use crate::math::Frame;
use crate::model::ArmChain;
use crate::{Error, Result};

/// Axes must meet within this distance (m) for the arm to count as SRS.
const INTERSECTION_TOLERANCE: f64 = 1e-9;

#[inline(always)]
fn rotate(axis: &Vector3<f64>, sin: f64, cos: f64, v: &Vector3<f64>) -> Vector3<f64> {
    v * cos + axis.cross(v) * sin + axis * (axis.dot(v) * (1.0 - cos))
}

#[inline(always)]
fn rotation_matrix(axis: &Vector3<f64>, sin: f64, cos: f64) -> Matrix3<f64> {
    let (x, y, z) = (axis[0], axis[1], axis[2]);
    let t = 1.0 - cos;
    Matrix3::new(
        cos + x * x * t,
        x * y * t - z * sin,
        x * z * t + y * sin,
        y * x * t + z * sin,
        cos + y * y * t,
        y * z * t - x * sin,
        z * x * t - y * sin,
        z * y * t + x * sin,
        cos + z * z * t,
    )
}

/// Subproblem 1: the angle (and its sin, cos) of the rotation about `axis` taking p towards q.
#[inline(always)]
fn angle_about(axis: &Vector3<f64>, p: &Vector3<f64>, q: &Vector3<f64>) -> (f64, f64, f64) {
    let y = axis.dot(&p.cross(q));
    let x = p.dot(q) - axis.dot(p) * axis.dot(q);
    let r = (x * x + y * y).sqrt();
    if r < 1e-150 {
        (0.0, 0.0, 1.0)
    } else {
        (y.atan2(x), y / r, x / r)
    }
}

/// Three revolute joints whose axes meet in a point: R = Rot(a, θa) Rot(b, θb) Rot(c, θc).
#[derive(Clone, Copy, Debug)]
struct Spherical {
    a: Vector3<f64>,
    b: Vector3<f64>,
    c: Vector3<f64>,
    a_cross_b: Vector3<f64>,
    cos_ab: f64,
    cos_bc: f64,
    sin2_ab: f64,
    /// A unit vector perpendicular to c, to read θc from.
    c_perpendicular: Vector3<f64>,
}

/// One split of a rotation: the three angles with their sines and cosines.
#[derive(Clone, Copy, Debug, Default)]
struct Split {
    angles: [f64; 3],
    sin: [f64; 3],
    cos: [f64; 3],
}

impl Spherical {
    fn new(a: Vector3<f64>, b: Vector3<f64>, c: Vector3<f64>) -> Option<Self> {
        let a_cross_b = a.cross(&b);
        let b_cross_c = b.cross(&c);
        if a_cross_b.norm() < 1e-6 || b_cross_c.norm() < 1e-6 {
            return None;
        }
        let perpendicular = b - c * b.dot(&c);
        Some(Self {
            a,
            b,
            c,
            a_cross_b,
            cos_ab: a.dot(&b),
            cos_bc: b.dot(&c),
            sin2_ab: a_cross_b.norm_squared(),
            c_perpendicular: perpendicular / perpendicular.norm(),
        })
    }

    /// Up to two splits of `r` (Paden–Kahan subproblem 2 on the c axis, then subproblem 1), each
    /// with its angles moved into `lower..upper` near `seed`; splits outside the limits are dropped
    /// as soon as one angle fails, before the others are computed.
    #[inline(always)]
    fn split(&self, r: &Matrix3<f64>, lower: &[f64], upper: &[f64], seed: &[f64], out: &mut [Split; 2]) -> usize {
        let q = r * self.c;
        let aq = self.a.dot(&q);
        let alpha = (aq - self.cos_ab * self.cos_bc) / self.sin2_ab;
        let beta = (self.cos_bc - self.cos_ab * aq) / self.sin2_ab;
        let gamma2 = (1.0 - alpha * alpha - beta * beta - 2.0 * alpha * beta * self.cos_ab) / self.sin2_ab;
        if gamma2 < -1e-9 {
            return 0;
        }
        let gamma = gamma2.max(0.0).sqrt();
        let tries = if gamma > 0.0 { 2 } else { 1 };
        let mut count = 0;
        let mut target_perpendicular = None;
        for i in 0..tries {
            let g = if i == 0 { gamma } else { -gamma };
            let z = self.a * alpha + self.b * beta + self.a_cross_b * g;
            let (tb, sb, cb) = angle_about(&self.b, &self.c, &z);
            let Some(tb) = wrap_into_limits(tb, lower[1], upper[1], seed[1]) else { continue };
            let (ta, sa, ca) = angle_about(&self.a, &z, &q);
            let Some(ta) = wrap_into_limits(ta, lower[0], upper[0], seed[0]) else { continue };
            // Rot(c, θc) u = Rot(b, θb)ᵀ Rot(a, θa)ᵀ R u for u ⊥ c.
            let tp = *target_perpendicular.get_or_insert_with(|| r * self.c_perpendicular);
            let v = rotate(&self.a, -sa, ca, &tp);
            let v = rotate(&self.b, -sb, cb, &v);
            let (tc, sc, cc) = angle_about(&self.c, &self.c_perpendicular, &v);
            let Some(tc) = wrap_into_limits(tc, lower[2], upper[2], seed[2]) else { continue };
            out[count] = Split { angles: [ta, tb, tc], sin: [sa, sb, sc], cos: [ca, cb, cc] };
            count += 1;
        }
        count
    }

    #[inline(always)]
    fn matrix(&self, s: &Split) -> Matrix3<f64> {
        rotation_matrix(&self.a, s.sin[0], s.cos[0]) * rotation_matrix(&self.b, s.sin[1], s.cos[1]) * rotation_matrix(&self.c, s.sin[2], s.cos[2])
    }
}

/// Where the lines (point, unit direction) come closest to meeting: the least-squares point
/// and its largest distance to a line. `None` when the lines are all parallel.
fn meeting_point(lines: &[(Vector3<f64>, Vector3<f64>)]) -> Option<(Vector3<f64>, f64)> {
    let mut a = Matrix3::zeros();
    let mut b = Vector3::zeros();
    for (p, w) in lines {
        let projector = Matrix3::identity() - w * w.transpose();
        a += projector;
        b += projector * p;
    }
    let x = a.lu().solve(&b)?;
    if !x.iter().all(|v| v.is_finite()) {
        return None;
    }
    let distance = lines.iter().map(|(p, w)| distance_to_line(&x, p, w)).fold(0.0, f64::max);
    Some((x, distance))
}

fn distance_to_line(x: &Vector3<f64>, p: &Vector3<f64>, w: &Vector3<f64>) -> f64 {
    let d = x - p;
    (d - w * w.dot(&d)).norm()
}

/// Per-target quantities that do not depend on the swivel angle, one per elbow branch.
#[derive(Clone, Copy, Debug)]
struct ElbowBranch {
    q4: f64,
    sin4: f64,
    cos4: f64,
    /// Orthonormal frame of the triangle (S, E, e₄W) at q₁..₃ = 0: f1 along e₄W − S, f2 towards E.
    f1: Vector3<f64>,
    f2: Vector3<f64>,
    f3: Vector3<f64>,
}

/// Analytic IK of a 7-DOF SRS arm; see the module documentation.
#[derive(Clone, Debug)]
pub struct AnalyticSrsIk {
    chain: ArmChain,
    pub settings: IkSettings,
    shoulder_joints: Spherical,
    wrist_joints: Spherical,
    elbow_axis: Vector3<f64>,
    elbow_origin: Vector3<f64>,
    shoulder: Vector3<f64>,
    wrist: Vector3<f64>,
    elbow_point: Vector3<f64>,
    /// Inverse of the TCP pose at q = 0.
    tcp0_inverse: Frame,
    /// Rotation of joint 3's frame at q = 0, to read the seed's shoulder rotation.
    frame3_rotation0: Matrix3<f64>,
    /// Subproblem 3 constants: axial offset and radii of W and S about the elbow axis, and the
    /// angle from W to S about it.
    axial: f64,
    wrist_radius: f64,
    shoulder_radius: f64,
    theta0: f64,
    reach_min: f64,
    reach_max: f64,
    reference_primary: Vector3<f64>,
    reference_secondary: Vector3<f64>,
}

impl AnalyticSrsIk {
    /// Checks that `chain` is a 7-DOF SRS arm (from its geometry at q = 0) and prepares the solver.
    pub fn new(chain: &ArmChain, settings: IkSettings) -> Result<Self> {
        settings.validate()?;
        let field = "analytic IK";
        let name = |i: usize| format!("joint {} ('{}')", i + 1, chain.joint_names[i]);
        if chain.dof() != 7 {
            return Err(Error::invalid(field, format!("needs a 7-joint SRS arm; this arm has {} joints", chain.dof())));
        }
        if let Some(i) = chain.joints.iter().position(|j| j.prismatic) {
            return Err(Error::invalid(field, format!("needs revolute joints; {} is prismatic", name(i))));
        }
        let mut data = ChainData::new(chain);
        forward_kinematics(chain, &mut data, &[0.0; 7]);
        let axes: Vec<Vector3<f64>> = data.joint_frames.iter().map(|f| f.rotation.column(2).into_owned()).collect();
        let points: Vec<Vector3<f64>> = data.joint_frames.iter().map(|f| f.translation).collect();
        let line = |i: usize| (points[i], axes[i]);
        let spherical = |part: &str, first: usize| -> Result<(Vector3<f64>, Spherical)> {
            let lines = [line(first), line(first + 1), line(first + 2)];
            let joints = format!("{}, {} and {}", name(first), name(first + 1), name(first + 2));
            let (point, distance) = meeting_point(&lines)
                .ok_or_else(|| Error::invalid(field, format!("{part}: the axes of {joints} are parallel, they do not meet in a point")))?;
            if distance > INTERSECTION_TOLERANCE {
                return Err(Error::invalid(
                    field,
                    format!(
                        "{part}: the axes of {joints} do not meet in a point (they miss by {distance:.4} m at q = 0), \
                         so this is not an SRS arm; use the numeric solver"
                    ),
                ));
            }
            let joints3 = Spherical::new(axes[first], axes[first + 1], axes[first + 2])
                .ok_or_else(|| Error::invalid(field, format!("{part}: consecutive axes among {joints} are parallel")))?;
            Ok((point, joints3))
        };
        let (shoulder, shoulder_joints) = spherical("shoulder", 0)?;
        let (wrist, wrist_joints) = spherical("wrist", 4)?;
        let (elbow_origin, elbow_axis) = line(3);
        let elbow_to_shoulder = distance_to_line(&shoulder, &elbow_origin, &elbow_axis);
        let elbow_to_wrist = distance_to_line(&wrist, &elbow_origin, &elbow_axis);
        if elbow_to_shoulder < 1e-6 || elbow_to_wrist < 1e-6 {
            return Err(Error::invalid(
                field,
                format!("elbow: the axis of {} passes through the shoulder or wrist point, so it cannot set the shoulder–wrist distance", name(3)),
            ));
        }
        // The elbow point: the foot of the perpendicular from S on the elbow axis.
        let elbow_point = elbow_origin + elbow_axis * elbow_axis.dot(&(shoulder - elbow_origin));
        let u = wrist - elbow_origin;
        let v = shoulder - elbow_origin;
        let axial = elbow_axis.dot(&(u - v));
        let u_perp = u - elbow_axis * elbow_axis.dot(&u);
        let v_perp = v - elbow_axis * elbow_axis.dot(&v);
        let (theta0, _, _) = angle_about(&elbow_axis, &u_perp, &v_perp);
        let (wrist_radius, shoulder_radius) = (u_perp.norm(), v_perp.norm());
        let secondary = axes[1] - axes[0] * axes[1].dot(&axes[0]);
        Ok(Self {
            chain: chain.clone(),
            settings,
            shoulder_joints,
            wrist_joints,
            elbow_axis,
            elbow_origin,
            shoulder,
            wrist,
            elbow_point,
            tcp0_inverse: data.tcp.inverse(),
            frame3_rotation0: data.joint_frames[2].rotation,
            axial,
            wrist_radius,
            shoulder_radius,
            theta0,
            reach_min: axial.hypot(wrist_radius - shoulder_radius),
            reach_max: axial.hypot(wrist_radius + shoulder_radius),
            reference_primary: axes[0],
            reference_secondary: secondary / secondary.norm(),
        })
    }

    /// Range of shoulder–wrist distances the elbow can make (joint limits ignored), in m.
    pub fn wrist_reach(&self) -> (f64, f64) {
        (self.reach_min, self.reach_max)
    }

    /// Every branch solution within the joint limits at swivel (arm) angle `psi`, in radians.
    /// `seed` only breaks ties between equivalent joint angles (e.g. ±π).
    pub fn solutions_at_swivel(&self, target: &Frame, psi: f64, seed: &[f64]) -> std::result::Result<Vec<[f64; 7]>, IkFailure> {
        let setup = self.setup(target, seed)?;
        let mut out = Vec::new();
        self.candidates_at(&setup, psi, seed, &mut out);
        Ok(out)
    }

    /// Solutions at `samples` swivel angles spread evenly over the circle, with their angle.
    pub fn enumerate_solutions(&self, target: &Frame, samples: usize, seed: &[f64]) -> std::result::Result<Vec<(f64, [f64; 7])>, IkFailure> {
        let setup = self.setup(target, seed)?;
        let mut out = Vec::new();
        let mut at = Vec::new();
        for k in 0..samples.max(1) {
            let psi = -std::f64::consts::PI + std::f64::consts::TAU * k as f64 / samples.max(1) as f64;
            at.clear();
            self.candidates_at(&setup, psi, seed, &mut at);
            out.extend(at.iter().map(|q| (psi, *q)));
        }
        Ok(out)
    }

    /// The shoulder and wrist points at q = 0 (world frame).
    pub fn shoulder_and_wrist(&self) -> (Vector3<f64>, Vector3<f64>) {
        (self.shoulder, self.wrist)
    }
}

/// Swivel steps on either side of the seed's swivel angle scanned in order before the coarse-to-fine scan.
const NEAR_STEPS: usize = 4;

/// State of one swivel scan.
struct Scan<'a> {
    setup: &'a TargetSetup,
    psi_seed: f64,
    step: f64,
    steps: usize,
    samples: usize,
    rejected: usize,
    /// The smallest (position, orientation) error of a candidate within the limits that missed the tolerance.
    closest: (f64, f64),
}

/// Everything one target needs, computed once before the swivel scan.
struct TargetSetup {
    rg: Matrix3<f64>,
    n: Vector3<f64>,
    e1: Vector3<f64>,
    e2: Vector3<f64>,
    branches: [ElbowBranch; 2],
    branch_count: usize,
}

impl AnalyticSrsIk {
    fn setup(&self, target: &Frame, seed: &[f64]) -> std::result::Result<TargetSetup, IkFailure> {
        let g = target.compose(&self.tcp0_inverse);
        let wrist_target = g.transform_point(&self.wrist);
        let to_wrist = wrist_target - self.shoulder;
        let d = to_wrist.norm();
        const SLACK: f64 = 1e-9;
        if d > self.reach_max + SLACK || d < self.reach_min - SLACK || d < 1e-12 {
            return Err(IkFailure::Unreachable {
                reason: format!("the wrist centre would be {d:.4} m from the shoulder; the arm spans {:.4}–{:.4} m", self.reach_min, self.reach_max),
            });
        }
        let n = to_wrist / d;
        let reference = if n.dot(&self.reference_primary).abs() < 0.95 { self.reference_primary } else { self.reference_secondary };
        let e1 = (reference - n * reference.dot(&n)).normalize();
        let e2 = n.cross(&e1);

        // Subproblem 3: q₄ with |e₄W − S| = d.
        let planar2 = d * d - self.axial * self.axial;
        let (ru, rv) = (self.wrist_radius, self.shoulder_radius);
        let cos_phi = ((ru * ru + rv * rv - planar2) / (2.0 * ru * rv)).clamp(-1.0, 1.0);
        let phi = cos_phi.acos();
        let mut setup =
            TargetSetup { rg: g.rotation, n, e1, e2, branches: [ElbowBranch { q4: 0.0, sin4: 0.0, cos4: 1.0, f1: n, f2: e1, f3: e2 }; 2], branch_count: 0 };
        let values = [self.theta0 - phi, self.theta0 + phi];
        let count = if phi > 0.0 { 2 } else { 1 };
        for &value in &values[..count] {
            let Some(q4) = wrap_into_limits(value, self.chain.lower[3], self.chain.upper[3], seed[3]) else { continue };
            let (sin4, cos4) = crate::math::sin_cos(q4);
            let moved_wrist = rotate(&self.elbow_axis, sin4, cos4, &(self.wrist - self.elbow_origin)) + self.elbow_origin;
            let f1 = (moved_wrist - self.shoulder).normalize();
            let to_elbow = self.elbow_point - self.shoulder;
            let mut f2 = to_elbow - f1 * f1.dot(&to_elbow);
            if f2.norm() < 1e-12 {
                // Stretched arm: the elbow is on the shoulder–wrist line and every swivel angle is the same.
                f2 = e1 - f1 * f1.dot(&e1);
                if f2.norm() < 1e-6 {
                    f2 = e2 - f1 * f1.dot(&e2);
                }
            }
            let f2 = f2.normalize();
            setup.branches[setup.branch_count] = ElbowBranch { q4, sin4, cos4, f1, f2, f3: f1.cross(&f2) };
            setup.branch_count += 1;
        }
        Ok(setup)
    }

    /// The seed configuration's own swivel angle for this target.
    fn seed_swivel(&self, data: &mut ChainData, setup: &TargetSetup, seed: &[f64]) -> f64 {
        forward_kinematics(&self.chain, data, seed);
        let shoulder_rotation = data.joint_frames[2].rotation * self.frame3_rotation0.transpose();
        let elbow = shoulder_rotation * (self.elbow_point - self.shoulder);
        elbow.dot(&setup.e2).atan2(elbow.dot(&setup.e1))
    }

    /// Appends every solution within the joint limits at swivel angle `psi`.
    #[inline]
    fn candidates_at(&self, setup: &TargetSetup, psi: f64, seed: &[f64], out: &mut Vec<[f64; 7]>) {
        let (s, c) = crate::math::sin_cos(psi);
        let t2 = setup.e1 * c + setup.e2 * s;
        let t3 = setup.e2 * c - setup.e1 * s;
        let (lower, upper) = (&self.chain.lower, &self.chain.upper);
        let mut shoulder_splits = [Split::default(); 2];
        let mut wrist_splits = [Split::default(); 2];
        for branch in &setup.branches[..setup.branch_count] {
            let rs = setup.n * branch.f1.transpose() + t2 * branch.f2.transpose() + t3 * branch.f3.transpose();
            let shoulder_count = self.shoulder_joints.split(&rs, &lower[..3], &upper[..3], &seed[..3], &mut shoulder_splits);
            for split in &shoulder_splits[..shoulder_count] {
                let upper_arm = self.shoulder_joints.matrix(split) * rotation_matrix(&self.elbow_axis, branch.sin4, branch.cos4);
                let rw = upper_arm.transpose() * setup.rg;
                let wrist_count = self.wrist_joints.split(&rw, &lower[4..], &upper[4..], &seed[4..], &mut wrist_splits);
                for wsplit in &wrist_splits[..wrist_count] {
                    let (s, w) = (split.angles, wsplit.angles);
                    out.push([s[0], s[1], s[2], branch.q4, w[0], w[1], w[2]]);
                }
            }
        }
    }
}

/// Gauss–Newton steps of the polish, and the damping that keeps them finite at a singular Jacobian.
const POLISH_STEPS: usize = 4;
const POLISH_DAMPING: f64 = 1e-14;
/// Candidates farther than this from the target (m or rad) are not closed-form rounding; not polished.
const POLISH_RADIUS: f64 = 1e-4;

impl AnalyticSrsIk {
    #[inline(always)]
    fn within_tolerance(&self, position_error: f64, orientation_error: f64) -> bool {
        position_error <= self.settings.position_tolerance && orientation_error <= self.settings.orientation_tolerance
    }

    /// Carries a closed-form candidate the last digits to the target, where the closed form loses
    /// them: at a straight elbow q₄ comes from acos near 1, which keeps only half the digits.
    /// Damped Gauss–Newton steps from the candidate (a few suffice: the start is within rounding of
    /// a solution), clamped to the limits; returns the errors reached, and `q` is left at the best.
    #[cold]
    fn polish(&self, data: &mut ChainData, target: &Frame, q: &mut [f64; 7]) -> (f64, f64) {
        let mut e = pose_error(&data.tcp, target);
        let (mut position_error, mut orientation_error) = error_norms(&e);
        if position_error > POLISH_RADIUS || orientation_error > POLISH_RADIUS {
            return (position_error, orientation_error);
        }
        let mut trial = *q;
        for _ in 0..POLISH_STEPS {
            jacobian(&self.chain, data);
            let normal = normal_matrix(&data.jacobian);
            if !add_damped_step(&data.jacobian, &normal, POLISH_DAMPING, &e, &mut trial) {
                break;
            }
            for ((v, lo), hi) in trial.iter_mut().zip(&self.chain.lower).zip(&self.chain.upper) {
                *v = v.clamp(*lo, *hi);
            }
            forward_kinematics(&self.chain, data, &trial);
            let trial_e = pose_error(&data.tcp, target);
            if trial_e.norm_squared() >= e.norm_squared() {
                break;
            }
            (*q, e) = (trial, trial_e);
            (position_error, orientation_error) = error_norms(&e);
            if self.within_tolerance(position_error, orientation_error) {
                break;
            }
        }
        // Report the errors as the acceptance test measures them.
        forward_kinematics(&self.chain, data, q);
        pose_errors(&data.tcp, target)
    }

    /// Tries the swivel angles ψ_seed ± m·step; the valid, accepted solution closest to the seed wins.
    #[allow(clippy::too_many_arguments)]
    fn try_offset(
        &self,
        scan: &mut Scan<'_>,
        workspace: &mut IkWorkspace,
        target: &Frame,
        seed: &[f64],
        accept: &mut dyn FnMut(&[f64]) -> bool,
        q_out: &mut [f64],
        m: usize,
    ) -> Option<IkStats> {
        workspace.candidates.clear();
        let signs: &[f64] = if m == 0 || 2 * m == scan.steps { &[1.0] } else { &[1.0, -1.0] };
        for &sign in signs {
            scan.samples += 1;
            self.candidates_at(scan.setup, scan.psi_seed + sign * m as f64 * scan.step, seed, &mut workspace.candidates);
        }
        if workspace.candidates.is_empty() {
            return None;
        }
        workspace.order.clear();
        for (i, q) in workspace.candidates.iter().enumerate() {
            let distance: f64 = q.iter().zip(seed).map(|(a, b)| (a - b) * (a - b)).sum();
            workspace.order.push((distance, i));
        }
        workspace.order.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        for &(_, i) in &workspace.order {
            let mut q = workspace.candidates[i];
            forward_kinematics(&self.chain, &mut workspace.data, &q);
            let (mut position_error, mut orientation_error) = pose_errors(&workspace.data.tcp, target);
            if !self.within_tolerance(position_error, orientation_error) {
                (position_error, orientation_error) = self.polish(&mut workspace.data, target, &mut q);
            }
            if !self.within_tolerance(position_error, orientation_error) {
                if position_error + orientation_error < scan.closest.0 + scan.closest.1 {
                    scan.closest = (position_error, orientation_error);
                }
                continue;
            }
            if !accept(&q) {
                scan.rejected += 1;
                continue;
            }
            q_out.copy_from_slice(&q);
            return Some(IkStats { position_error, orientation_error, iterations: scan.samples });
        }
        None
    }
}

impl IkSolver for AnalyticSrsIk {
    fn chain(&self) -> &ArmChain {
        &self.chain
    }

    fn settings(&self) -> &IkSettings {
        &self.settings
    }

    fn name(&self) -> &'static str {
        "analytic"
    }

    fn solve_into(
        &self,
        workspace: &mut IkWorkspace,
        target: &Frame,
        seed: &[f64],
        _stream: u64,
        accept: &mut dyn FnMut(&[f64]) -> bool,
        q_out: &mut [f64],
    ) -> std::result::Result<IkStats, IkFailure> {
        // A seed outside the limits is clamped into them, as the numeric solver's first start is.
        let mut clamped = [0.0; 7];
        for (j, value) in clamped.iter_mut().enumerate() {
            *value = seed[j].clamp(self.chain.lower[j], self.chain.upper[j]);
        }
        let seed = &clamped[..];
        let setup = self.setup(target, seed)?;
        let psi_seed = self.seed_swivel(&mut workspace.data, &setup, seed);
        let steps = self.settings.redundancy_steps;
        let half = steps / 2;
        let mut scan = Scan {
            setup: &setup,
            psi_seed,
            step: std::f64::consts::TAU / steps as f64,
            steps,
            samples: 0,
            rejected: 0,
            closest: (f64::INFINITY, f64::INFINITY),
        };
        // Near the seed's swivel angle, every step in order of distance; beyond, coarse to fine.
        for m in 0..=NEAR_STEPS.min(half) {
            if let Some(stats) = self.try_offset(&mut scan, workspace, target, seed, accept, q_out, m) {
                return Ok(stats);
            }
        }
        let mut stride = (half / 4).next_power_of_two().max(1);
        if stride > half / 4 {
            stride = (stride / 2).max(1);
        }
        let mut first_level = true;
        loop {
            let mut j = 1;
            while j * stride <= half {
                let m = j * stride;
                if m > NEAR_STEPS && (first_level || j % 2 == 1) {
                    if let Some(stats) = self.try_offset(&mut scan, workspace, target, seed, accept, q_out, m) {
                        return Ok(stats);
                    }
                }
                j += 1;
            }
            if stride == 1 {
                break;
            }
            stride /= 2;
            first_level = false;
        }
        let (rejected, (position_error, orientation_error)) = (scan.rejected, scan.closest);
        Err(if position_error.is_finite() {
            IkFailure::AboveTolerance {
                position_error,
                orientation_error,
                position_tolerance: self.settings.position_tolerance,
                orientation_tolerance: self.settings.orientation_tolerance,
                rejected,
            }
        } else {
            IkFailure::NotFound { best_position_error: f64::NAN, best_orientation_error: f64::NAN, rejected }
        })
    }
}
