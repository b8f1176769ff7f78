//! What counts as contact: the check modes, and the exact (parry) distance queries that both the
//! f64 checks and the clearance tables use.

use parry3d_f64::math::Pose;
use parry3d_f64::shape::SharedShape;

use super::shapes::{one_inside_other, parry_pose};
use crate::math::Frame;
use crate::{Error, Result};

/// Exact mode counts geometry closer than this as touching, so that round-off in the distance
/// query cannot hide a contact that another exact checker reports.
pub const EXACT_MARGIN: f64 = 1e-6;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CheckMode {
    Fast,
    Exact,
}

impl CheckMode {
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "fast" => Ok(CheckMode::Fast),
            "exact" => Ok(CheckMode::Exact),
            other => Err(Error::invalid("mode", format!("expected 'fast' or 'exact', got '{other}'"))),
        }
    }
}

pub(super) fn shapes_touch_at(pose: &Frame, shape: &SharedShape, other_pose: &Pose, other: &SharedShape) -> bool {
    shapes_touch(&parry_pose(pose), shape, other_pose, other)
}

/// The exact distance between two shapes where it is below `limit` (`limit` or more otherwise);
/// 0 for a pair parry cannot measure, so that a margin is never overstated.
/// A solid (closed) mesh holding the other shape is at distance 0 from it.
pub(super) fn bounded_distance(pa: &Pose, a: &SharedShape, pb: &Pose, b: &SharedShape, limit: f64) -> f64 {
    let d = surface_distance(pa, a, pb, b, limit);
    if d > 0.0 && one_inside_other(pa, a, pb, b) {
        0.0
    } else {
        d
    }
}

fn surface_distance(pa: &Pose, a: &SharedShape, pb: &Pose, b: &SharedShape, limit: f64) -> f64 {
    use parry3d_f64::query::ClosestPoints;
    let exact = || parry3d_f64::query::distance(pa, &**a, pb, &**b).map(|d| d.distance).unwrap_or(0.0);
    if !limit.is_finite() {
        return exact();
    }
    match parry3d_f64::query::closest_points(pa, &**a, pb, &**b, limit) {
        Ok(ClosestPoints::Intersecting) => 0.0,
        Ok(ClosestPoints::WithinMargin(p, q)) => (p - q).length(),
        Ok(ClosestPoints::Disjoint) => limit,
        Err(_) => exact(),
    }
}

/// Whether two shapes touch (within [`EXACT_MARGIN`]), counting a shape inside a solid (closed) mesh as touching it.
pub(super) fn shapes_touch(pa: &Pose, a: &SharedShape, pb: &Pose, b: &SharedShape) -> bool {
    surfaces_close(pa, a, pb, b) || one_inside_other(pa, a, pb, b)
}

fn surfaces_close(pa: &Pose, a: &SharedShape, pb: &Pose, b: &SharedShape) -> bool {
    use parry3d_f64::query::ClosestPoints;
    // A query bounded by the margin, not a distance: it stops at the first contact and prunes
    // everything farther than the margin (on meshes, most of both trees).
    match parry3d_f64::query::closest_points(pa, &**a, pb, &**b, EXACT_MARGIN) {
        Ok(ClosestPoints::Intersecting | ClosestPoints::WithinMargin(..)) => true,
        Ok(ClosestPoints::Disjoint) => false,
        Err(_) => match parry3d_f64::query::distance(pa, &**a, pb, &**b) {
            Ok(d) => d.distance <= EXACT_MARGIN,
            // A pair parry cannot measure counts as touching: exact mode must never miss a contact.
            Err(_) => parry3d_f64::query::intersection_test(pa, &**a, pb, &**b).map(|r| r.intersecting).unwrap_or(true),
        },
    }
}
