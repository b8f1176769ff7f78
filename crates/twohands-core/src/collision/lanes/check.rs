//! Checking a block of lanes: placing the arms, culling top down (group boxes, link bounds,
//! clusters, spheres) and the pair and primitive tests, into a [`LaneVerdict`].

// Lane loops index several arrays in step on purpose: that is the form LLVM vectorises.
#![allow(clippy::needless_range_loop)]

use super::primitives::{boxes_overlap, lane_boxes_overlap, spheres_overlap, to_local};
use super::{LaneData, LaneModel, LaneObject, LaneObjects, LaneVerdict, PairKind};
use crate::collision::contact::CheckMode;
use crate::model::ArmId;
use crate::vector::{LaneMask, Lanes};

impl LaneModel {
    /// Checks the configurations in `data.q`, with the held `objects`. With `stop_at_first`,
    /// returns as soon as one lane is definitely in collision (the other lanes' verdicts are
    /// then incomplete).
    pub fn check(&self, data: &mut LaneData, objects: &LaneObjects, mode: CheckMode, stop_at_first: bool) -> LaneVerdict {
        let [left, right] = self.layout.split(&data.q);
        if !data.still[0].keep_placed {
            self.chains[0].forward_kinematics(left, &mut data.frames[0]);
            data.still[0].placed_at_clear = false;
        }
        if !data.still[1].keep_placed {
            self.chains[1].forward_kinematics(right, &mut data.frames[1]);
            data.still[1].placed_at_clear = false;
        }
        if data.sweeping {
            for (margin, rate) in data.margin.iter_mut().zip(data.body_rates.iter().flat_map(|bundle| bundle.0)) {
                *margin = data.half_width * Lanes::splat(rate);
            }
            for arm in 0..2 {
                data.object_margin[arm] = data.half_width * Lanes::splat(data.object_rates[arm]);
            }
        }
        self.place_bounds(data, objects);
        data.open_pairs.clear();
        data.open_primitives.clear();
        let exact = mode == CheckMode::Exact;
        let (mut definite, mut suspect) = (LaneMask::NONE, LaneMask::NONE);
        let count = self.primitives.len();
        'checks: {
            for group in 0..self.groups {
                if data.still[self.group_arm[group]].skip_own {
                    continue;
                }
                for (p, primitive) in self.primitives.iter().enumerate() {
                    let members = &self.group_primitive_bodies[group * count + p];
                    if members.is_empty() {
                        continue;
                    }
                    let near = boxes_overlap(&data.group_lower[group], &data.group_upper[group], &primitive.lower, &primitive.upper);
                    if !near.any() {
                        continue;
                    }
                    for &b in members {
                        let body = &self.bodies[b];
                        let candidates = primitive.hits(&data.bound_centre[b], Lanes::splat(body.bound_radius) + data.margin[b]) & near;
                        if !candidates.any() {
                            continue;
                        }
                        self.place_clusters(data, b);
                        let (mut hits, mut deep) = (LaneMask::NONE, LaneMask::NONE);
                        'spheres: for c in body.clusters.clone() {
                            // A body of one cluster was just culled by its bound.
                            let near = if body.clusters.len() == 1 {
                                candidates
                            } else {
                                primitive.hits(&data.cluster_world[c], Lanes::splat(self.cluster_radius[c]) + data.margin[b]) & candidates
                            };
                            if !near.any() {
                                continue;
                            }
                            self.place_members(data, b, c);
                            for s in self.cluster_spheres[c].clone() {
                                let local = primitive.local(&data.world[s]);
                                let distance = primitive.shape.distance(&local);
                                let r = Lanes::splat(self.sphere_radius[s]) + data.margin[b];
                                let touch = primitive.shape_hits(&local, distance, r) & near;
                                hits |= touch;
                                // Within the touches, so that stopping once every candidate is
                                // deep never drops a touch (a grid may clear a sphere deep in a
                                // mesh's box).
                                deep |= distance.le(r - Lanes::splat(body.deep + primitive.deep_slack)) & touch;
                                if candidates.within(deep) {
                                    break 'spheres;
                                }
                            }
                        }
                        if !hits.any() {
                            continue;
                        }
                        // Deep hits are contacts; shallow ones (all hits, in exact mode, and every
                        // hit on a mesh's box) are settled by this body and primitive's test alone.
                        let proven = if exact || primitive.confirm { LaneMask::NONE } else { deep };
                        let open = hits & !proven;
                        if open.any() {
                            data.open_primitives.push((b, p, open.bits()));
                        }
                        definite |= proven;
                        if stop_at_first && definite.any() {
                            break 'checks;
                        }
                    }
                }
            }
            for group_pair in &self.group_pairs {
                let (ga, gb) = group_pair.groups;
                if self.group_arm[ga] == self.group_arm[gb] && data.still[self.group_arm[ga]].skip_own {
                    continue;
                }
                let near = if ga == gb {
                    LaneMask::ALL
                } else {
                    lane_boxes_overlap(&data.group_lower[ga], &data.group_upper[ga], &data.group_lower[gb], &data.group_upper[gb])
                };
                if !near.any() {
                    continue;
                }
                for &(a, b, pair, kind) in &group_pair.pairs {
                    let reach = Lanes::splat(self.bodies[a].bound_radius + self.bodies[b].bound_radius) + data.margin[a] + data.margin[b];
                    let candidates = spheres_overlap(&data.bound_centre[a], &data.bound_centre[b], reach) & near;
                    if !candidates.any() {
                        continue;
                    }
                    let hits = match kind {
                        PairKind::Table(table) => {
                            let table = &self.pair_tables[table];
                            let range = self.layout.range(ArmId::BOTH[table.arm]);
                            let sweep = data.sweeping.then(|| (&data.half_width, &data.sweep_rates[range.clone()]));
                            candidates & !table.certifies_lanes(&data.q[range], sweep)
                        }
                        _ => self.pair_hits(data, a, b, candidates),
                    };
                    if !hits.any() {
                        continue;
                    }
                    // Cross-arm hits are collisions in fast mode; the rest are settled by the exact
                    // test of this pair alone.
                    if kind == PairKind::Cross && !exact {
                        definite |= hits;
                        if stop_at_first {
                            break 'checks;
                        }
                    } else {
                        data.open_pairs.push((pair, hits.bits()));
                    }
                }
            }
            for arm in 0..2 {
                if let Some(object) = &objects[arm] {
                    suspect |= self.object_near(data, objects, arm, object);
                }
            }
        }
        data.placed.iter_mut().for_each(|p| *p = false);
        data.cluster_placed.iter_mut().for_each(|p| *p = false);
        let (definite, suspect) = (definite.bits(), (suspect & !definite).bits());
        let open =
            data.open_pairs.iter().map(|(_, lanes)| lanes).chain(data.open_primitives.iter().map(|(_, _, lanes)| lanes)).fold(0, |mask, lanes| mask | lanes)
                & !definite
                & !suspect;
        LaneVerdict { definite, suspect, open }
    }

    /// Links' bounding spheres and the groups' boxes, from the joint frames.
    fn place_bounds(&self, data: &mut LaneData, objects: &LaneObjects) {
        // A group's box is accumulated in registers and stored once.
        for (group, members) in self.group_members.iter().enumerate() {
            if data.still[self.group_arm[group]].keep_placed {
                continue;
            }
            let (mut lower, mut upper) = ([Lanes::splat(f32::INFINITY); 3], [Lanes::splat(f32::NEG_INFINITY); 3]);
            for &b in members {
                let body = &self.bodies[b];
                let centre = data.frames[body.arm][body.joint].transform_point(body.bound);
                let r = Lanes::splat(body.bound_radius) + data.margin[b];
                for i in 0..3 {
                    lower[i] = lower[i].min(centre[i] - r);
                    upper[i] = upper[i].max(centre[i] + r);
                }
                data.bound_centre[b] = centre;
            }
            data.group_lower[group] = lower;
            data.group_upper[group] = upper;
        }
        for arm in 0..2 {
            if let Some(object) = &objects[arm] {
                let last = &data.frames[arm][self.chains[arm].dof() - 1];
                data.object_centre[arm] = self.chains[arm].tcp(last).transform_point(object.bound);
            }
        }
    }

    /// Places body `b`'s cluster centres (once per check).
    #[inline]
    fn place_clusters(&self, data: &mut LaneData, b: usize) {
        if data.placed[b] {
            return;
        }
        data.placed[b] = true;
        let body = &self.bodies[b];
        let frame = &data.frames[body.arm][body.joint];
        for c in body.clusters.clone() {
            data.cluster_world[c] = frame.transform_point(self.cluster_local[c]);
        }
    }

    /// Places the spheres of cluster `c` of body `b` (once per check).
    #[inline]
    fn place_members(&self, data: &mut LaneData, b: usize, c: usize) {
        if data.cluster_placed[c] {
            return;
        }
        data.cluster_placed[c] = true;
        let body = &self.bodies[b];
        let frame = &data.frames[body.arm][body.joint];
        for s in self.cluster_spheres[c].clone() {
            data.world[s] = frame.transform_point(self.sphere_local[s]);
        }
    }

    /// Lanes among `candidates` where bodies `a` and `b` pass all three pair tests.
    fn pair_hits(&self, data: &mut LaneData, a: usize, b: usize, candidates: LaneMask) -> LaneMask {
        self.place_clusters(data, a);
        self.place_clusters(data, b);
        let hits = self.spheres_touch_parts(data, b, a, candidates);
        if !hits.any() {
            return hits;
        }
        let hits = self.spheres_touch_parts(data, a, b, hits);
        if !hits.any() {
            return hits;
        }
        self.spheres_touch_spheres(data, a, b, hits)
    }

    /// Lanes among `candidates` where a sphere of `body` touches a part of `other`'s geometry.
    fn spheres_touch_parts(&self, data: &mut LaneData, body: usize, other: usize, candidates: LaneMask) -> LaneMask {
        let target = &self.bodies[other];
        let anchor = data.frames[target.arm][target.joint];
        // Both bodies move within a sweep, the part as well as the spheres.
        let margin = data.margin[body] + data.margin[other];
        let clusters = self.bodies[body].clusters.clone();
        let mut hits = LaneMask::NONE;
        for part in &target.parts {
            let frame = anchor.then(&part.offset);
            for c in clusters.clone() {
                let near = if clusters.len() == 1 {
                    candidates & !hits
                } else {
                    part.shape.hits(&to_local(&frame, &data.cluster_world[c]), Lanes::splat(self.cluster_radius[c]) + margin) & candidates & !hits
                };
                if !near.any() {
                    continue;
                }
                self.place_members(data, body, c);
                for s in self.cluster_spheres[c].clone() {
                    hits |= part.shape.hits(&to_local(&frame, &data.world[s]), Lanes::splat(self.sphere_radius[s]) + margin) & near;
                    if candidates.within(hits) {
                        return hits;
                    }
                }
            }
        }
        hits
    }

    /// Lanes among `candidates` where a sphere of body `a` meets a sphere of body `b`.
    fn spheres_touch_spheres(&self, data: &mut LaneData, a: usize, b: usize, candidates: LaneMask) -> LaneMask {
        let (bound_b, radius_b) = (data.bound_centre[b], self.bodies[b].bound_radius);
        let margin = data.margin[a] + data.margin[b];
        let mut hits = LaneMask::NONE;
        for ca in self.bodies[a].clusters.clone() {
            let reach_a = Lanes::splat(self.cluster_radius[ca]) + margin;
            let near_a = spheres_overlap(&data.cluster_world[ca], &bound_b, reach_a + Lanes::splat(radius_b)) & candidates & !hits;
            if !near_a.any() {
                continue;
            }
            for cb in self.bodies[b].clusters.clone() {
                let near = spheres_overlap(&data.cluster_world[ca], &data.cluster_world[cb], reach_a + Lanes::splat(self.cluster_radius[cb])) & near_a & !hits;
                if !near.any() {
                    continue;
                }
                self.place_members(data, a, ca);
                self.place_members(data, b, cb);
                for i in self.cluster_spheres[ca].clone() {
                    let reach_i = Lanes::splat(self.sphere_radius[i]) + margin;
                    let near_i = spheres_overlap(&data.world[i], &data.cluster_world[cb], reach_i + Lanes::splat(self.cluster_radius[cb])) & near;
                    if !near_i.any() {
                        continue;
                    }
                    for j in self.cluster_spheres[cb].clone() {
                        hits |= spheres_overlap(&data.world[i], &data.world[j], reach_i + Lanes::splat(self.sphere_radius[j])) & near_i;
                    }
                }
                if candidates.within(hits) {
                    return hits;
                }
            }
        }
        hits
    }

    /// Lanes where the held object's bounding sphere comes near anything it may not touch.
    fn object_near(&self, data: &LaneData, objects: &LaneObjects, arm: usize, object: &LaneObject) -> LaneMask {
        let centre = &data.object_centre[arm];
        let radius = Lanes::splat(object.radius) + data.object_margin[arm];
        let mut near = LaneMask::NONE;
        for primitive in &self.primitives {
            near |= primitive.hits(centre, radius);
        }
        for (b, body) in self.bodies.iter().enumerate() {
            if !(body.is_gripper && (body.arm == arm || object.both_grippers)) {
                near |= spheres_overlap(centre, &data.bound_centre[b], radius + Lanes::splat(body.bound_radius) + data.margin[b]);
            }
        }
        if let Some(other) = &objects[1 - arm] {
            near |= spheres_overlap(centre, &data.object_centre[1 - arm], radius + Lanes::splat(other.radius) + data.object_margin[1 - arm]);
        }
        near
    }
}
