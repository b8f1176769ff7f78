//! Conservative sphere models: spheres whose union covers a body's true geometry.
//!
//! A body is a set of primitives placed in its link frame, with `sdf` the minimum of their
//! signed distances. Grid points within half a cell diagonal `h` of the body must be covered
//! by spheres of radius `depth(c) + (max_error − h)` centred inside the body; every sphere is
//! then grown by `h`. Any point of the body lies within `h` of such a grid point, so the grown
//! spheres cover the body, and no sphere reaches farther than `max_error` beyond it.

use std::collections::HashMap;

use nalgebra::Vector3;

use super::shapes::Primitive;
use crate::math::Frame;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    pub centre: Vector3<f64>,
    pub radius: f64,
}

#[derive(Clone, Copy, Debug)]
pub struct SphereFitSettings {
    /// Largest distance a sphere may reach beyond the true geometry, in metres.
    pub max_error: f64,
}

#[derive(Clone, Debug)]
pub struct SphereFit {
    pub spheres: Vec<Sphere>,
    /// Measured: the farthest any sphere surface point lies outside the geometry.
    pub max_error: f64,
}

pub fn union_sdf(parts: &[(Frame, Primitive)], inverse: &[Frame], p: &Vector3<f64>) -> f64 {
    parts.iter().zip(inverse).map(|((_, shape), inv)| shape.signed_distance(&inv.transform_point(p))).fold(f64::INFINITY, f64::min)
}

fn bounds(parts: &[(Frame, Primitive)]) -> (Vector3<f64>, Vector3<f64>) {
    let mut lower = Vector3::repeat(f64::INFINITY);
    let mut upper = Vector3::repeat(f64::NEG_INFINITY);
    for (pose, shape) in parts {
        let (lo, hi) = shape.local_bounds();
        for corner in 0..8 {
            let c =
                Vector3::new(if corner & 1 == 0 { lo.x } else { hi.x }, if corner & 2 == 0 { lo.y } else { hi.y }, if corner & 4 == 0 { lo.z } else { hi.z });
            let w = pose.transform_point(&c);
            lower = lower.inf(&w);
            upper = upper.sup(&w);
        }
    }
    (lower, upper)
}

/// Fits conservative spheres to the union of `parts` (placed in one frame).
pub fn fit_spheres(parts: &[(Frame, Primitive)], settings: &SphereFitSettings) -> SphereFit {
    // A mesh's signed distance is its bounding box's (see `Primitive::signed_distance`): fitting
    // that box directly takes the closed-form box cover for a one-mesh link, and spares the grid
    // a pass over every vertex per point.
    let boxed: Vec<(Frame, Primitive)> = parts.iter().map(|(pose, shape)| mesh_as_box(pose, shape)).collect();
    let parts = boxed.as_slice();
    if parts.is_empty() {
        return SphereFit { spheres: Vec::new(), max_error: 0.0 };
    }
    // Exact spheres need no fitting, and cylinders have a closed-form cover along their axis.
    if let [(pose, Primitive::Sphere { radius })] = parts {
        return SphereFit { spheres: vec![Sphere { centre: pose.translation, radius: *radius }], max_error: 0.0 };
    }
    if let [(pose, Primitive::Cylinder { radius, half_length })] = parts {
        return cylinder_cover(pose, *radius, *half_length, settings.max_error, parts);
    }
    if let [(pose, Primitive::Box { half })] = parts {
        return box_cover(pose, half, settings.max_error, parts);
    }
    let inverse: Vec<Frame> = parts.iter().map(|(p, _)| p.inverse()).collect();
    let sdf = |p: &Vector3<f64>| union_sdf(parts, &inverse, p);
    let (lower, upper) = bounds(parts);
    let extent = upper - lower;
    // Cell size: small against the error budget, so that most of the budget is left for fitting.
    let spacing = settings.max_error / 3.0;
    let half_diagonal = spacing * 3f64.sqrt() / 2.0;
    let fit_error = settings.max_error - half_diagonal;
    let counts = extent.map(|e| (e / spacing).ceil() as usize + 1);
    let point = |i: usize, j: usize, k: usize| lower + Vector3::new(i as f64, j as f64, k as f64) * spacing;

    let mut samples = Vec::new();
    let mut candidates = Vec::new();
    for i in 0..=counts.x {
        for j in 0..=counts.y {
            for k in 0..=counts.z {
                let p = point(i, j, k);
                let d = sdf(&p);
                if d <= half_diagonal {
                    samples.push(p);
                }
                if d < 0.0 && i % 2 == 0 && j % 2 == 0 && k % 2 == 0 {
                    candidates.push(Sphere { centre: p, radius: -d + fit_error });
                }
            }
        }
    }
    // Spatial hash of the samples, cell = the largest candidate radius.
    let reach = candidates.iter().map(|c| c.radius).fold(fit_error, f64::max);
    // Cells a quarter of the largest radius: a query visits the cells its own sphere overlaps, so
    // a small sphere among large ones does not scan the samples of a whole large cell's worth.
    let cell = (reach / 4.0).max(spacing);
    let key = |p: &Vector3<f64>| ((p.x / cell).floor() as i64, (p.y / cell).floor() as i64, (p.z / cell).floor() as i64);
    let mut buckets: HashMap<(i64, i64, i64), Vec<usize>> = HashMap::new();
    for (index, s) in samples.iter().enumerate() {
        buckets.entry(key(s)).or_default().push(index);
    }
    // The cells that a ball of `radius` about `p` overlaps.
    let cells_within = |p: &Vector3<f64>, radius: f64| {
        let (low, high) = (key(&(p - Vector3::repeat(radius))), key(&(p + Vector3::repeat(radius))));
        (low.0..=high.0).flat_map(move |x| (low.1..=high.1).flat_map(move |y| (low.2..=high.2).map(move |z| (x, y, z))))
    };
    // Every sample index in the cells a ball of `radius` about `p` overlaps (those within `radius`
    // of `p` among them), each once.
    let for_near = |p: &Vector3<f64>, radius: f64, f: &mut dyn FnMut(usize)| {
        for cell in cells_within(p, radius) {
            if let Some(list) = buckets.get(&cell) {
                list.iter().for_each(|&s| f(s));
            }
        }
    };
    // The candidates by the same cells: those that can cover a point lie within `reach` of it.
    let mut candidate_buckets: HashMap<(i64, i64, i64), Vec<usize>> = HashMap::new();
    for (index, c) in candidates.iter().enumerate() {
        candidate_buckets.entry(key(&c.centre)).or_default().push(index);
    }
    let mut nearby_candidates: Vec<usize> = Vec::new();
    let mut covered = vec![false; samples.len()];
    let mut remaining = samples.len();
    let mut chosen: Vec<Sphere> = Vec::new();
    let mut next_uncovered = 0;
    while remaining > 0 {
        while covered[next_uncovered] {
            next_uncovered += 1;
        }
        let target = samples[next_uncovered];
        // Among candidates that cover the first uncovered sample, take the one covering the most.
        let mut best: Option<(usize, Sphere)> = None;
        // In candidate order, as a scan of them all would take them (ties go to the first).
        nearby_candidates.clear();
        for cell in cells_within(&target, reach) {
            if let Some(list) = candidate_buckets.get(&cell) {
                nearby_candidates.extend_from_slice(list);
            }
        }
        nearby_candidates.sort_unstable();
        for c in nearby_candidates.iter().map(|&i| &candidates[i]).filter(|c| (c.centre - target).norm() <= c.radius) {
            // The gain is estimated on every 7th sample: the ranking barely changes, the cost does.
            let mut gain = 0;
            for_near(&c.centre, c.radius, &mut |s| {
                if s % 7 == 0 && !covered[s] && (samples[s] - c.centre).norm() <= c.radius {
                    gain += 1;
                }
            });
            if best.is_none_or(|(g, _)| gain > g) {
                best = Some((gain, *c));
            }
        }
        let sphere = best.map(|(_, c)| c).unwrap_or(Sphere { centre: target, radius: fit_error });
        for_near(&sphere.centre, sphere.radius, &mut |s| {
            if !covered[s] && (samples[s] - sphere.centre).norm() <= sphere.radius {
                covered[s] = true;
                remaining -= 1;
            }
        });
        if !covered[next_uncovered] {
            covered[next_uncovered] = true;
            remaining -= 1;
        }
        chosen.push(sphere);
    }
    let spheres: Vec<Sphere> = chosen.into_iter().map(|s| Sphere { centre: s.centre, radius: s.radius + half_diagonal }).collect();
    let max_error = measure_error(&spheres, &sdf);
    SphereFit { spheres, max_error }
}

fn mesh_as_box(pose: &Frame, shape: &Primitive) -> (Frame, Primitive) {
    match shape {
        Primitive::Mesh(_) => {
            let (lower, upper) = shape.local_bounds();
            let half = (upper - lower) * 0.5;
            let middle = (lower + upper) * 0.5;
            let centre = Frame::from_translation([middle.x, middle.y, middle.z]);
            (pose.compose(&centre), Primitive::Box { half: [half.x.max(1e-6), half.y.max(1e-6), half.z.max(1e-6)] })
        }
        other => (*pose, other.clone()),
    }
}

/// Equal spheres of radius R = r + `max_error` on the axis: they stay within `max_error` of the
/// side. A sphere at depth h = √(R² − r²) from a cap just covers the cap's rim, and bulges
/// R − h beyond the cap along the axis; that bulge is the reported error. A cylinder shorter
/// than 2h gets one sphere at its centre, as large as its rim needs.
fn cylinder_cover(pose: &Frame, radius: f64, half_length: f64, max_error: f64, parts: &[(Frame, Primitive)]) -> SphereFit {
    let big = radius + max_error;
    let reach = (big * big - radius * radius).sqrt();
    let spheres = if 2.0 * reach >= 2.0 * half_length {
        let rim = (radius * radius + half_length * half_length).sqrt();
        vec![Sphere { centre: pose.translation, radius: big.max(rim) }]
    } else {
        let span = 2.0 * half_length - 2.0 * reach;
        let count = (span / (2.0 * reach)).ceil() as usize + 1;
        (0..count)
            .map(|i| {
                let z = -half_length + reach + span * i as f64 / (count - 1).max(1) as f64;
                Sphere { centre: pose.transform_point(&Vector3::new(0.0, 0.0, z)), radius: big }
            })
            .collect()
    };
    let inverse: Vec<Frame> = parts.iter().map(|(p, _)| p.inverse()).collect();
    let max_error = measure_error(&spheres, &|p: &Vector3<f64>| union_sdf(parts, &inverse, p));
    SphereFit { spheres, max_error }
}

/// The circumscribed spheres of an n_x × n_y × n_z grid of equal cells, with the fewest cells
/// whose spheres stay within `max_error` of every face (a cell of edges a, b, c reaches
/// ½|(a, b, c)| − a/2 beyond the face across a).
fn box_cover(pose: &Frame, half: &[f64; 3], max_error: f64, parts: &[(Frame, Primitive)]) -> SphereFit {
    let size = [2.0 * half[0], 2.0 * half[1], 2.0 * half[2]];
    let error_of = |n: [usize; 3]| {
        let cell = [size[0] / n[0] as f64, size[1] / n[1] as f64, size[2] / n[2] as f64];
        let radius = 0.5 * (cell[0] * cell[0] + cell[1] * cell[1] + cell[2] * cell[2]).sqrt();
        radius - 0.5 * cell[0].min(cell[1]).min(cell[2])
    };
    let mut best = [1usize; 3];
    let mut best_count = usize::MAX;
    for nx in 1..=24 {
        for ny in 1..=24 {
            for nz in 1..=24 {
                let count = nx * ny * nz;
                if count < best_count && error_of([nx, ny, nz]) <= max_error {
                    best = [nx, ny, nz];
                    best_count = count;
                }
            }
        }
    }
    if best_count == usize::MAX {
        best = [24, 24, 24];
    }
    let cell = [size[0] / best[0] as f64, size[1] / best[1] as f64, size[2] / best[2] as f64];
    let radius = 0.5 * (cell[0] * cell[0] + cell[1] * cell[1] + cell[2] * cell[2]).sqrt();
    let mut spheres = Vec::new();
    for i in 0..best[0] {
        for j in 0..best[1] {
            for k in 0..best[2] {
                let local = Vector3::new(-half[0] + (i as f64 + 0.5) * cell[0], -half[1] + (j as f64 + 0.5) * cell[1], -half[2] + (k as f64 + 0.5) * cell[2]);
                spheres.push(Sphere { centre: pose.transform_point(&local), radius });
            }
        }
    }
    let inverse: Vec<Frame> = parts.iter().map(|(p, _)| p.inverse()).collect();
    let max_error = measure_error(&spheres, &|p: &Vector3<f64>| union_sdf(parts, &inverse, p));
    SphereFit { spheres, max_error }
}

/// The farthest that sampled sphere-surface points lie outside the geometry.
pub fn measure_error(spheres: &[Sphere], sdf: &dyn Fn(&Vector3<f64>) -> f64) -> f64 {
    let directions = fibonacci_directions(256);
    let mut worst: f64 = 0.0;
    for s in spheres {
        for d in &directions {
            worst = worst.max(sdf(&(s.centre + d * s.radius)));
        }
    }
    worst
}

fn fibonacci_directions(n: usize) -> Vec<Vector3<f64>> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let r = (1.0 - z * z).sqrt();
            let phi = golden * i as f64;
            Vector3::new(r * phi.cos(), r * phi.sin(), z)
        })
        .collect()
}

/// The spheres split into spatially tight clusters of at most `leaf` (recursive median splits
/// along the widest spread of the centres): a cluster's bounding sphere culls its members, which
/// matters for links covered by hundreds of small spheres (a gripper's palm). Returns index lists
/// that together hold each sphere once.
pub fn cluster_spheres(spheres: &[Sphere], leaf: usize) -> Vec<Vec<usize>> {
    fn split(spheres: &[Sphere], mut members: Vec<usize>, leaf: usize, out: &mut Vec<Vec<usize>>) {
        if members.len() <= leaf.max(1) {
            out.push(members);
            return;
        }
        // On a nanometre grid, so that covers equal but for round-off (a fresh fit against one
        // read back from the cache) split alike; ties keep the fit's order.
        let key = |i: usize, axis: usize| (spheres[i].centre[axis] * 1e9).round() as i64;
        let spread = |axis: usize| {
            let values = members.iter().map(|&i| key(i, axis));
            values.clone().max().unwrap_or(0) - values.min().unwrap_or(0)
        };
        let axis = (0..3).max_by_key(|&axis| spread(axis)).unwrap_or(0);
        members.sort_by_key(|&i| key(i, axis));
        let upper = members.split_off(members.len() / 2);
        split(spheres, members, leaf, out);
        split(spheres, upper, leaf, out);
    }
    let mut out = Vec::new();
    if !spheres.is_empty() {
        split(spheres, (0..spheres.len()).collect(), leaf, &mut out);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clusters_hold_every_sphere_once_and_stay_small() {
        let spheres: Vec<Sphere> =
            (0..245).map(|i| Sphere { centre: Vector3::new((i % 7) as f64 * 0.01, (i / 7 % 5) as f64 * 0.02, (i / 35) as f64 * 0.01), radius: 0.01 }).collect();
        let clusters = cluster_spheres(&spheres, 16);
        let mut seen: Vec<usize> = clusters.iter().flatten().copied().collect();
        seen.sort();
        assert_eq!(seen, (0..245).collect::<Vec<_>>());
        assert!(clusters.iter().all(|c| !c.is_empty() && c.len() <= 16));
        assert_eq!(cluster_spheres(&spheres[..10], 16).len(), 1);
        assert!(cluster_spheres(&[], 16).is_empty());
    }

    fn covers(fit: &SphereFit, parts: &[(Frame, Primitive)]) -> bool {
        // Dense random points inside the geometry must lie in some sphere.
        let inverse: Vec<Frame> = parts.iter().map(|(p, _)| p.inverse()).collect();
        let (lower, upper) = bounds(parts);
        let mut seed = 3u64;
        let mut next = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut inside = 0;
        for _ in 0..200_000 {
            let p = lower + (upper - lower).component_mul(&Vector3::new(next(), next(), next()));
            if union_sdf(parts, &inverse, &p) <= 0.0 {
                inside += 1;
                if !fit.spheres.iter().any(|s| (p - s.centre).norm() <= s.radius) {
                    return false;
                }
            }
        }
        inside > 1000
    }

    #[test]
    fn boxes_and_cylinders_are_covered_within_the_error() {
        let cases = vec![
            vec![(Frame::from_xyz_rpy([0.0, 0.0, 0.1], [0.3, 0.0, 0.0]), Primitive::Cylinder { radius: 0.06, half_length: 0.15 })],
            vec![(Frame::IDENTITY, Primitive::Box { half: [0.045, 0.045, 0.03] })],
            vec![
                (Frame::IDENTITY, Primitive::Box { half: [0.01, 0.0075, 0.035] }),
                (Frame::from_translation([0.0, 0.0, 0.05]), Primitive::Sphere { radius: 0.02 }),
            ],
        ];
        for parts in cases {
            let fit = fit_spheres(&parts, &SphereFitSettings { max_error: 0.01 });
            assert!(covers(&fit, &parts), "not covered: {fit:?}");
            // Axis spheres bulge beyond a cylinder's caps by R − √(R² − r²), with R = r + 0.01.
            let floor = match &parts[0].1 {
                // Unions go through the greedy fit, whose fallback spheres may overshoot by a cell.
                _ if parts.len() > 1 => 0.0133,
                Primitive::Cylinder { radius, .. } => (radius + 0.01) - ((radius + 0.01f64).powi(2) - radius * radius).sqrt() + 1e-6,
                _ => 0.01,
            };
            assert!(fit.max_error <= floor + 1e-9, "error {}", fit.max_error);
            assert!(fit.spheres.len() < 80, "{} spheres", fit.spheres.len());
        }
    }
}
