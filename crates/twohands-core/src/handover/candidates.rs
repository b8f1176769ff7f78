//! Handover pose selection: voxels both arms reach, near the start–goal segment, ranked.

use nalgebra::{UnitQuaternion, Vector3};

use crate::math::Frame;
use crate::reach::ReachMap;
use crate::{Error, Result};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HandoverCriterion {
    /// The paper's: highest mean of the two arms' manipulability.
    Average,
    /// Highest min(left, right): neither arm is left poorly placed.
    MaxMin,
    /// Highest left × right.
    Product,
    /// Closest to the segment's midpoint, ignoring manipulability.
    Midpoint,
}

impl HandoverCriterion {
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "average" => Ok(Self::Average),
            "max_min" | "min" => Ok(Self::MaxMin),
            "product" => Ok(Self::Product),
            "midpoint" => Ok(Self::Midpoint),
            other => Err(Error::invalid("criterion", format!("'{other}' is not one of average, max_min, product, midpoint"))),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Self::Average => "average",
            Self::MaxMin => "max_min",
            Self::Product => "product",
            Self::Midpoint => "midpoint",
        }
    }
}

#[derive(Clone, Copy, Debug)]
pub struct HandoverSettings {
    pub criterion: HandoverCriterion,
    /// Candidates lie within this many voxel edges of the segment; widened (doubled) when none does.
    pub vicinity_voxels: f64,
    pub max_candidates: usize,
}

impl Default for HandoverSettings {
    fn default() -> Self {
        Self { criterion: HandoverCriterion::Average, vicinity_voxels: 3.0, max_candidates: 100 }
    }
}

#[derive(Clone, Debug)]
pub struct HandoverCandidate {
    /// The handover pose T_h: voxel centre, rotation slerp(R_s, R_g, t).
    pub pose: Frame,
    /// Projection of the voxel centre onto the segment, clamped to [0, 1].
    pub t: f64,
    /// Distance from the voxel centre to the segment.
    pub distance: f64,
    /// Mean manipulability of the left and right arm in the voxel.
    pub manipulability: [f64; 2],
    pub score: f64,
    pub voxel: usize,
}

#[derive(Clone, Debug)]
pub struct HandoverSelection {
    /// Best first.
    pub candidates: Vec<HandoverCandidate>,
    pub criterion: HandoverCriterion,
    /// The vicinity (m) that was finally searched.
    pub vicinity: f64,
    pub requested_vicinity: f64,
    /// Voxels reachable by both arms within the vicinity, before truncation to `max_candidates`.
    pub total: usize,
}

impl HandoverSelection {
    pub fn widened(&self) -> bool {
        self.vicinity > self.requested_vicinity
    }
}

/// Spherical interpolation from `start` to `goal` along the shorter arc; exact at t = 0 and t = 1.
pub fn slerp(start: &UnitQuaternion<f64>, goal: &UnitQuaternion<f64>, t: f64) -> UnitQuaternion<f64> {
    if t <= 0.0 {
        return *start;
    }
    if t >= 1.0 {
        return *goal;
    }
    match (start.inverse() * goal).axis_angle() {
        Some((axis, angle)) => start * UnitQuaternion::from_axis_angle(&axis, angle * t),
        None => *start,
    }
}

fn score(criterion: HandoverCriterion, m: [f64; 2], position: &Vector3<f64>, midpoint: &Vector3<f64>) -> f64 {
    match criterion {
        HandoverCriterion::Average => 0.5 * (m[0] + m[1]),
        HandoverCriterion::MaxMin => m[0].min(m[1]),
        HandoverCriterion::Product => m[0] * m[1],
        HandoverCriterion::Midpoint => -(position - midpoint).norm(),
    }
}

/// Ranks the voxels that both arms reach near the segment from `start` to `goal`.
pub fn handover_candidates(map: &ReachMap, start: &Frame, goal: &Frame, settings: &HandoverSettings) -> Result<HandoverSelection> {
    if !(settings.vicinity_voxels.is_finite() && settings.vicinity_voxels > 0.0) {
        return Err(Error::invalid("vicinity", format!("must be positive, got {} voxels", settings.vicinity_voxels)));
    }
    let grid = &map.grid;
    let (ps, pg) = (start.translation, goal.translation);
    let (rs, rg) = (start.quaternion(), goal.quaternion());
    let segment = pg - ps;
    let length_squared = segment.norm_squared();
    let midpoint = (ps + pg) * 0.5;
    let requested = settings.vicinity_voxels * grid.resolution;
    let upper = grid.upper();
    let diagonal = (0..3).map(|a| (upper[a] - grid.origin[a]).powi(2)).sum::<f64>().sqrt();
    let mut vicinity = requested;
    loop {
        // Only the voxels in the segment's box, grown by the vicinity, can qualify.
        let mut lo = [0usize; 3];
        let mut hi = [0usize; 3];
        for a in 0..3 {
            let min = ps[a].min(pg[a]) - vicinity;
            let max = ps[a].max(pg[a]) + vicinity;
            let to_cell = |x: f64| ((x - grid.origin[a]) / grid.resolution).floor().clamp(0.0, grid.dims[a] as f64 - 1.0) as usize;
            lo[a] = to_cell(min);
            hi[a] = to_cell(max);
        }
        let mut found = Vec::new();
        for i in lo[0]..=hi[0] {
            for j in lo[1]..=hi[1] {
                for k in lo[2]..=hi[2] {
                    let voxel = grid.flat([i, j, k]);
                    let (left, right) = (&map.arms[0], &map.arms[1]);
                    if left.counts[voxel] == 0 || right.counts[voxel] == 0 {
                        continue;
                    }
                    let p = grid.centre([i, j, k]);
                    let t = if length_squared > 0.0 { ((p - ps).dot(&segment) / length_squared).clamp(0.0, 1.0) } else { 0.0 };
                    let distance = (p - (ps + segment * t)).norm();
                    if distance > vicinity {
                        continue;
                    }
                    let m = [left.manipulability[voxel], right.manipulability[voxel]];
                    found.push(HandoverCandidate {
                        pose: Frame::new(slerp(&rs, &rg, t).to_rotation_matrix().into_inner(), p),
                        t,
                        distance,
                        manipulability: m,
                        score: score(settings.criterion, m, &p, &midpoint),
                        voxel,
                    });
                }
            }
        }
        if !found.is_empty() || vicinity >= diagonal {
            let total = found.len();
            found.sort_by(|a, b| b.score.total_cmp(&a.score).then(a.distance.total_cmp(&b.distance)).then(a.voxel.cmp(&b.voxel)));
            found.truncate(settings.max_candidates.max(1));
            return Ok(HandoverSelection { candidates: found, criterion: settings.criterion, vicinity, requested_vicinity: requested, total });
        }
        vicinity *= 2.0;
    }
}
