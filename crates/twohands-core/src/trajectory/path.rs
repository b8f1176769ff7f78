//! The geometric path through joint-space waypoints: straight lines joined by circular blends
//! (Kunz & Stilman 2012, section III), parameterised by arc length `s`.
//!
//! A blend at an interior waypoint is the arc of the circle tangent to both adjacent lines that
//! passes within `max_deviation` of the waypoint, and uses at most half of either line, so that
//! consecutive blends never overlap. The path is then differentiable everywhere except at the
//! corners that cannot be blended (a reversal, or `max_deviation` 0), where the trajectory stops
//! (the path's `rests`).

use std::f64::consts::PI;

use crate::error::{Error, Result};

/// Consecutive waypoints closer than this (Euclidean, rad or m) are one waypoint.
pub const DUPLICATE_DISTANCE: f64 = 1e-9;
/// Directions turning by less than this (rad) go straight on: no blend is needed, and its
/// radius would overflow.
const COLLINEAR_ANGLE: f64 = 1e-7;
/// Directions turning by more than this go back the way they came: a cusp, where the trajectory stops.
const REVERSAL_ANGLE: f64 = PI - 1e-7;
/// Lines shorter than this between two blends are left out.
const MIN_LINE_LENGTH: f64 = 1e-12;

/// The shape of one segment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SegmentShape {
    /// `q(s) = origin + (s - start) · direction`.
    Line,
    /// `q(θ) = origin + radius · (x (cos θ - 1) + y sin θ)`, `θ = (s - start) / radius` in [0, angle];
    /// `origin` is the arc's first point, `y` its initial direction, `x` points away from the centre.
    Arc { radius: f64, angle: f64 },
}

/// One segment of the path: its shape, where it starts on the path and its length.
#[derive(Clone, Debug)]
pub struct Segment {
    pub shape: SegmentShape,
    pub start: f64,
    pub length: f64,
    /// Offset of the segment's vectors in the path's `data` (line: origin, direction; arc: origin, x, y).
    offset: usize,
}

impl Segment {
    pub fn end(&self) -> f64 {
        self.start + self.length
    }
}

/// Lines and circular blends through the waypoints; immutable once built.
#[derive(Clone, Debug)]
pub struct BlendedPath {
    joints: usize,
    segments: Vec<Segment>,
    data: Vec<f64>,
    /// The first waypoint: the whole path when there is only one.
    first: Vec<f64>,
    /// Path positions where the trajectory must be at rest, increasing: 0, the unblended corners, the length.
    rests: Vec<f64>,
    /// The waypoints left after merging duplicates.
    waypoints: Vec<f64>,
    length: f64,
}

impl BlendedPath {
    /// The path through `waypoints` (row-major, `joints` values per waypoint), blended within
    /// `max_deviation` (0: no blends, stopping at every corner).
    pub fn new(waypoints: &[f64], joints: usize, max_deviation: f64) -> Result<Self> {
        if joints == 0 {
            return Err(Error::invalid("joints", "must be at least 1, got 0"));
        }
        if waypoints.is_empty() || !waypoints.len().is_multiple_of(joints) {
            return Err(Error::shape("waypoints", format!("(N >= 1, {joints}) values"), format!("{} values", waypoints.len())));
        }
        if let Some(i) = waypoints.iter().position(|v| !v.is_finite()) {
            return Err(Error::invalid(format!("waypoints[{}][{}]", i / joints, i % joints), format!("must be finite, got {}", waypoints[i])));
        }
        if !(max_deviation.is_finite() && max_deviation >= 0.0) {
            return Err(Error::invalid("max_deviation", format!("must be finite and >= 0, got {max_deviation}")));
        }
        let points = distinct_waypoints(waypoints, joints);
        let mut path =
            BlendedPath { joints, segments: Vec::new(), data: Vec::new(), first: points[..joints].to_vec(), rests: vec![0.0], waypoints: points, length: 0.0 };
        path.build(max_deviation);
        Ok(path)
    }

    fn build(&mut self, max_deviation: f64) {
        let n = self.joints;
        let count = self.waypoints.len() / n;
        let point = |i: usize| -> &[f64] { &self.waypoints[i * n..(i + 1) * n] };
        // Direction and length of each straight piece between consecutive waypoints.
        let mut directions = vec![0.0; (count.saturating_sub(1)) * n];
        let mut lengths = Vec::with_capacity(count.saturating_sub(1));
        for i in 0..count.saturating_sub(1) {
            let (a, b) = (point(i), point(i + 1));
            let length = distance(a, b);
            for j in 0..n {
                directions[i * n + j] = (b[j] - a[j]) / length;
            }
            lengths.push(length);
        }
        let direction = |i: usize| &directions[i * n..(i + 1) * n];
        let mut segments = Vec::new();
        let mut data = Vec::new();
        let mut rests = vec![0.0];
        let mut length = 0.0;
        // Where the current straight piece begins: a waypoint, or the end of the last blend.
        let mut line_start = point(0).to_vec();
        for i in 0..count.saturating_sub(1) {
            let (d_in, end) = (direction(i), point(i + 1));
            let is_last = i + 2 == count;
            let corner = if is_last { Corner::End } else { classify(d_in, direction(i + 1), max_deviation) };
            let (line_end, blend) = match corner {
                Corner::Blend { angle } => {
                    let reach = (lengths[i] / 2.0).min(lengths[i + 1] / 2.0).min(max_deviation * (angle / 2.0).sin() / (2.0 * (angle / 4.0).sin().powi(2)));
                    let arc_start: Vec<f64> = (0..n).map(|j| end[j] - reach * d_in[j]).collect();
                    (arc_start, Some((angle, reach)))
                }
                _ => (end.to_vec(), None),
            };
            let line_length = distance(&line_start, &line_end);
            if line_length > MIN_LINE_LENGTH {
                segments.push(Segment { shape: SegmentShape::Line, start: length, length: line_length, offset: data.len() });
                data.extend_from_slice(&line_start);
                data.extend_from_slice(d_in);
                length += line_length;
            }
            match (corner, blend) {
                (Corner::Blend { .. }, Some((angle, reach))) => {
                    let d_out = direction(i + 1);
                    let radius = reach / (angle / 2.0).tan();
                    // Unit vector from the waypoint towards the centre, and x = (arc start - centre) / radius
                    // written without the centre, which lies far away for a nearly straight corner.
                    let bisector: Vec<f64> = (0..n).map(|j| d_out[j] - d_in[j]).collect();
                    let bisector_norm = norm(&bisector);
                    let (half_tan, half_cos) = ((angle / 2.0).tan(), (angle / 2.0).cos());
                    let x: Vec<f64> = (0..n).map(|j| -half_tan * d_in[j] - bisector[j] / bisector_norm / half_cos).collect();
                    let x_norm = norm(&x);
                    segments.push(Segment { shape: SegmentShape::Arc { radius, angle }, start: length, length: radius * angle, offset: data.len() });
                    data.extend_from_slice(&line_end);
                    data.extend(x.iter().map(|v| v / x_norm));
                    data.extend_from_slice(d_in);
                    length += radius * angle;
                    line_start = (0..n).map(|j| end[j] + reach * d_out[j]).collect();
                }
                (Corner::Rest, _) => {
                    rests.push(length);
                    line_start = end.to_vec();
                }
                _ => line_start = end.to_vec(),
            }
        }
        if count > 1 {
            rests.push(length);
        }
        self.segments = segments;
        self.data = data;
        self.rests = rests;
        self.length = length;
    }

    pub fn joints(&self) -> usize {
        self.joints
    }

    /// Total arc length (0 for a single waypoint).
    pub fn length(&self) -> f64 {
        self.length
    }

    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// Positions where the trajectory is at rest: 0, every unblended corner, and the length.
    pub fn rests(&self) -> &[f64] {
        &self.rests
    }

    /// The waypoints after merging consecutive duplicates (row-major).
    pub fn waypoints(&self) -> &[f64] {
        &self.waypoints
    }

    /// The segment that holds `s` (the later one at a junction; the last one at the end).
    pub fn segment_at(&self, s: f64) -> usize {
        self.segments.partition_point(|seg| seg.start <= s).saturating_sub(1)
    }

    /// The segment that holds `s` as approached from below (the earlier one at a junction).
    pub fn segment_before(&self, s: f64) -> usize {
        self.segments.partition_point(|seg| seg.start < s).saturating_sub(1)
    }

    /// The configuration at `s` on segment `segment` (`s` is clamped to the segment).
    pub fn position(&self, segment: usize, s: f64, out: &mut [f64]) {
        let Some(seg) = self.segments.get(segment) else {
            out.copy_from_slice(&self.first);
            return;
        };
        let n = self.joints;
        let local = (s - seg.start).clamp(0.0, seg.length);
        let origin = &self.data[seg.offset..seg.offset + n];
        match seg.shape {
            SegmentShape::Line => {
                let d = &self.data[seg.offset + n..seg.offset + 2 * n];
                for j in 0..n {
                    out[j] = origin[j] + local * d[j];
                }
            }
            SegmentShape::Arc { radius, .. } => {
                let (x, y) = (&self.data[seg.offset + n..seg.offset + 2 * n], &self.data[seg.offset + 2 * n..seg.offset + 3 * n]);
                let (sin, cos_minus_one) = sin_and_cos_minus_one(local / radius);
                for j in 0..n {
                    out[j] = origin[j] + radius * (x[j] * cos_minus_one + y[j] * sin);
                }
            }
        }
    }

    /// dq/ds (unit length) and d²q/ds² at `s` on segment `segment`.
    pub fn derivatives(&self, segment: usize, s: f64, tangent: &mut [f64], curvature: &mut [f64]) {
        let Some(seg) = self.segments.get(segment) else {
            tangent.fill(0.0);
            curvature.fill(0.0);
            return;
        };
        let n = self.joints;
        match seg.shape {
            SegmentShape::Line => {
                tangent.copy_from_slice(&self.data[seg.offset + n..seg.offset + 2 * n]);
                curvature.fill(0.0);
            }
            SegmentShape::Arc { radius, .. } => {
                let (x, y) = (&self.data[seg.offset + n..seg.offset + 2 * n], &self.data[seg.offset + 2 * n..seg.offset + 3 * n]);
                let (sin, cos) = ((s - seg.start).clamp(0.0, seg.length) / radius).sin_cos();
                for j in 0..n {
                    tangent[j] = -x[j] * sin + y[j] * cos;
                    curvature[j] = -(x[j] * cos + y[j] * sin) / radius;
                }
            }
        }
    }

    /// The path positions inside arc `segment` where a joint's velocity changes sign (dq_j/ds = 0):
    /// the only places where the arc's acceleration limit curve has corners (and so the only
    /// acceleration switching points inside an arc). Appended to `out` unsorted.
    pub fn turning_points(&self, segment: usize, out: &mut Vec<f64>) {
        let seg = &self.segments[segment];
        let SegmentShape::Arc { radius, angle } = seg.shape else { return };
        let n = self.joints;
        let (x, y) = (&self.data[seg.offset + n..seg.offset + 2 * n], &self.data[seg.offset + 2 * n..seg.offset + 3 * n]);
        for j in 0..n {
            if x[j] == 0.0 && y[j] == 0.0 {
                continue;
            }
            // -x sin θ + y cos θ = 0  ⇔  θ = atan2(y, x) mod π.
            let mut theta = y[j].atan2(x[j]);
            if theta < 0.0 {
                theta += PI;
            }
            if theta > 0.0 && theta < angle {
                out.push(seg.start + theta * radius);
            }
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Corner {
    /// The last waypoint.
    End,
    /// Straight on (within [`COLLINEAR_ANGLE`]).
    Straight,
    /// Blended by an arc turning by `angle`.
    Blend { angle: f64 },
    /// A corner the path cannot round: the trajectory stops there.
    Rest,
}

fn classify(d_in: &[f64], d_out: &[f64], max_deviation: f64) -> Corner {
    // The angle between unit vectors from |d_out - d_in| and |d_out + d_in|: accurate at both ends.
    let (mut difference, mut sum) = (0.0, 0.0);
    for j in 0..d_in.len() {
        difference += (d_out[j] - d_in[j]).powi(2);
        sum += (d_out[j] + d_in[j]).powi(2);
    }
    let angle = 2.0 * difference.sqrt().atan2(sum.sqrt());
    if angle < COLLINEAR_ANGLE {
        Corner::Straight
    } else if angle > REVERSAL_ANGLE || max_deviation == 0.0 {
        Corner::Rest
    } else {
        Corner::Blend { angle }
    }
}

/// The waypoints without consecutive duplicates; the last waypoint is kept as given.
fn distinct_waypoints(waypoints: &[f64], joints: usize) -> Vec<f64> {
    let mut kept: Vec<f64> = waypoints[..joints].to_vec();
    for point in waypoints.chunks_exact(joints).skip(1) {
        let last = &kept[kept.len() - joints..];
        if distance(last, point) > DUPLICATE_DISTANCE {
            kept.extend_from_slice(point);
        }
    }
    let last = &waypoints[waypoints.len() - joints..];
    let end = kept.len() - joints;
    kept[end..].copy_from_slice(last);
    kept
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>().sqrt()
}

/// sin θ and cos θ - 1 (= -2 sin²(θ/2), without cancellation for small θ).
fn sin_and_cos_minus_one(theta: f64) -> (f64, f64) {
    let half = (theta / 2.0).sin();
    (theta.sin(), -2.0 * half * half)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn path(points: &[&[f64]], deviation: f64) -> BlendedPath {
        let flat: Vec<f64> = points.iter().flat_map(|p| p.iter().copied()).collect();
        BlendedPath::new(&flat, points[0].len(), deviation).unwrap()
    }

    fn at(path: &BlendedPath, s: f64) -> Vec<f64> {
        let mut q = vec![0.0; path.joints()];
        path.position(path.segment_at(s), s, &mut q);
        q
    }

    #[test]
    fn a_right_angle_is_blended_within_the_deviation() {
        let p = path(&[&[0.0, 0.0], &[1.0, 0.0], &[1.0, 1.0]], 0.1);
        let shapes: Vec<_> = p.segments().iter().map(|s| s.shape).collect();
        assert_eq!(shapes.len(), 3);
        assert!(matches!(shapes[1], SegmentShape::Arc { .. }));
        // The closest point of the path to the corner is exactly max_deviation away.
        let closest = (0..=10_000).map(|i| distance(&at(&p, p.length() * i as f64 / 10_000.0), &[1.0, 0.0])).fold(f64::INFINITY, f64::min);
        assert!((closest - 0.1).abs() < 1e-6, "{closest}");
        assert_eq!(p.rests(), &[0.0, p.length()]);
        assert!(distance(&at(&p, p.length()), &[1.0, 1.0]) < 1e-12);
        assert!(distance(&at(&p, 0.0), &[0.0, 0.0]) < 1e-12);
    }

    #[test]
    fn the_path_is_continuous_with_a_continuous_unit_tangent() {
        let p = path(&[&[0.0, 0.0, 0.0], &[1.0, 0.2, 0.0], &[1.1, 1.0, 0.5], &[0.0, 0.3, 0.9]], 0.2);
        let (mut t0, mut c) = (vec![0.0; 3], vec![0.0; 3]);
        let mut t1 = vec![0.0; 3];
        for seg in 1..p.segments().len() {
            let s = p.segments()[seg].start;
            assert!(
                distance(&at(&p, s), &{
                    let mut q = vec![0.0; 3];
                    p.position(seg - 1, s, &mut q);
                    q
                }) < 1e-12
            );
            p.derivatives(seg - 1, s, &mut t0, &mut c);
            p.derivatives(seg, s, &mut t1, &mut c);
            assert!(distance(&t0, &t1) < 1e-9, "segment {seg}: {t0:?} {t1:?}");
            assert!((norm(&t1) - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn duplicates_collinear_points_and_reversals() {
        let p = path(&[&[0.0], &[0.0], &[1.0], &[1.0], &[2.0]], 0.1);
        assert_eq!(p.waypoints(), &[0.0, 1.0, 2.0]);
        assert!(p.segments().iter().all(|s| s.shape == SegmentShape::Line));
        assert!((p.length() - 2.0).abs() < 1e-15);
        assert_eq!(p.rests(), &[0.0, 2.0]);
        let back = path(&[&[0.0], &[1.0], &[0.5]], 0.1);
        assert_eq!(back.rests(), &[0.0, 1.0, 1.5]);
        let single = path(&[&[0.3, 0.4], &[0.3, 0.4]], 0.1);
        assert_eq!(single.length(), 0.0);
        assert_eq!(at(&single, 0.0), vec![0.3, 0.4]);
        let unblended = path(&[&[0.0, 0.0], &[1.0, 0.0], &[1.0, 1.0]], 0.0);
        assert_eq!(unblended.rests(), &[0.0, 1.0, 2.0]);
    }

    #[test]
    fn bad_input_names_the_field() {
        let err = |w: &[f64], n: usize, d: f64| BlendedPath::new(w, n, d).unwrap_err().to_string();
        assert!(err(&[0.0, f64::NAN, 1.0, 2.0], 2, 0.1).contains("waypoints[0][1]: must be finite, got NaN"));
        assert!(err(&[0.0, 1.0, 2.0], 2, 0.1).contains("waypoints"));
        assert!(err(&[], 2, 0.1).contains("waypoints"));
        assert!(err(&[0.0, 1.0], 1, -1.0).contains("max_deviation: must be finite and >= 0, got -1"));
    }

    #[test]
    fn turning_points_are_where_a_joint_stops() {
        let p = path(&[&[0.0, 0.0], &[1.0, 0.0], &[0.0, 1.0]], 0.3);
        let mut points = Vec::new();
        p.turning_points(1, &mut points);
        let (mut t, mut c) = (vec![0.0; 2], vec![0.0; 2]);
        assert_eq!(points.len(), 1);
        p.derivatives(1, points[0], &mut t, &mut c);
        assert!(t[0].abs() < 1e-12, "{t:?}");
    }
}
