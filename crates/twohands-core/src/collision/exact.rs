//! The exact checks in f64, on the placed robot: the first collision, all collisions, the
//! smallest distance, and the settling of what the kernel left open. Fast mode answers from the
//! spheres where they prove a contact, exact mode confirms every sphere hit with parry.

use nalgebra::Vector3;
use parry3d_f64::math::Pose;
use parry3d_f64::shape::SharedShape;

use super::bodies::{AttachedObject, MovingBody};
use super::checker::{CheckerData, CollisionChecker, HeldShape, Part, Scope};
use super::contact::{bounded_distance, shapes_touch, shapes_touch_at, CheckMode, EXACT_MARGIN};
use super::environment::Obstacle;
use super::lanes::LaneVerdict;
use super::pair_table::body_distance;
use super::shapes::{parry_pose, Primitive};
use super::spheres::Sphere;
use crate::model::ArmId;

/// Whether any sphere of `a` overlaps one of `b`.
fn spheres_overlap(a: &[Sphere], b: &[Sphere]) -> bool {
    a.iter().any(|x| b.iter().any(|y| (x.centre - y.centre).norm() <= x.radius + y.radius))
}

/// Whether the convex hull of mesh part `shape` (its `hull`) stays `limit` or farther from `other`:
/// a hull holds its mesh, so the mesh does too, and the mesh's query (tens of microseconds against
/// the hull's few) is not needed. Always false for a part that is not a mesh.
fn hull_clears(shape: &SharedShape, pose: &Pose, hull: &SharedShape, other_pose: &Pose, other: &SharedShape, limit: f64) -> bool {
    shape.as_trimesh().is_some() && bounded_distance(pose, hull, other_pose, other, limit) >= limit
}

impl CollisionChecker {
    /// Exact distance between moving bodies `a` and `b` (indices as in [`super::PairTable`]) at `q`.
    pub fn pair_distance(&self, data: &mut CheckerData, q: &[f64], a: usize, b: usize) -> f64 {
        self.place(data, q);
        let (ma, mb) = (&self.scene().moving()[a], &self.scene().moving()[b]);
        body_distance(ma, &self.link_pose(data, ma), mb, &self.link_pose(data, mb))
    }

    /// Settles lane `lane` of the kernel's last `verdict` for configuration `q` (that lane's):
    /// the whole f64 check for a suspect lane, the exact test of the open pairs alone otherwise.
    pub fn settle(&self, data: &mut CheckerData, q: &[f64], verdict: &LaneVerdict, lane: usize, mode: CheckMode) -> bool {
        if verdict.suspect >> lane & 1 == 1 {
            return self.first_collision(data, q, mode).is_some();
        }
        if verdict.open >> lane & 1 == 0 {
            return false;
        }
        self.place(data, q);
        let exact = mode == CheckMode::Exact;
        let world = self.scene().obstacles().len();
        let open = std::mem::take(&mut data.lanes.open_primitives);
        let primitive_hit = open.iter().any(|&(body, p, lanes)| {
            let obstacle = if p < world { &self.scene().obstacles()[p] } else { &self.scene().static_parts()[p - world].1 };
            lanes >> lane & 1 == 1 && self.body_obstacle_collides(data, &self.scene().moving()[body], body, obstacle, exact)
        });
        data.lanes.open_primitives = open;
        if primitive_hit {
            return true;
        }
        let open = std::mem::take(&mut data.lanes.open_pairs);
        let hit = open.iter().any(|&(pair, lanes)| lanes >> lane & 1 == 1 && self.self_pair_collides(data, pair, exact));
        data.lanes.open_pairs = open;
        hit
    }

    fn exact_body_obstacle(&self, data: &CheckerData, m: &MovingBody, obstacle: &Obstacle) -> bool {
        let anchor = self.link_pose(data, m);
        m.parry_parts.iter().any(|(shape, local)| shapes_touch_at(&anchor.compose(local), shape, &obstacle.parry_pose, &obstacle.parry))
    }

    /// Whether any placed sphere of `a` touches the true geometry of `b`. Since `a`'s spheres cover
    /// `a`, a miss proves the two disjoint, at the cost of a few signed distances.
    fn spheres_touch_shapes(&self, data: &CheckerData, a: &MovingBody, b: &MovingBody) -> bool {
        let anchor = self.link_pose(data, b);
        let frame_a = self.link_pose(data, a);
        b.parts.iter().any(|(local, shape)| {
            let inverse = anchor.compose(local).inverse();
            let touches = |c: &Vector3<f64>, r: f64| shape.signed_distance(&inverse.transform_point(c)) <= r + EXACT_MARGIN;
            a.clusters.iter().any(|(spheres, bound)| {
                (a.clusters.len() == 1 || touches(&frame_a.transform_point(&bound.centre), bound.radius))
                    && spheres.clone().any(|i| {
                        let (c, r) = self.sphere(data, i);
                        touches(&c, r)
                    })
            })
        })
    }

    fn exact_body_body(&self, data: &CheckerData, a: &MovingBody, b: &MovingBody) -> bool {
        // Cheap proofs of separation first: a's spheres miss b's shapes, or b's spheres miss a's.
        if !self.spheres_touch_shapes(data, a, b) || !self.spheres_touch_shapes(data, b, a) {
            return false;
        }
        let (pa, pb) = (self.link_pose(data, a), self.link_pose(data, b));
        a.parry_parts.iter().any(|(sa, la)| {
            let pose_a = parry_pose(&pa.compose(la));
            b.parry_parts.iter().any(|(sb, lb)| shapes_touch(&pose_a, sa, &parry_pose(&pb.compose(lb)), sb))
        })
    }

    /// Whether body `m` collides with `obstacle`. A sphere that sinks into the obstacle deeper than
    /// the body's cover error proves a contact of the true geometry (the cover is within that
    /// error of it), so fast mode takes it as is; shallower sphere hits are confirmed exactly.
    fn body_obstacle_collides(&self, data: &mut CheckerData, m: &MovingBody, index: usize, obstacle: &Obstacle, exact: bool) -> bool {
        let (centre, radius) = data.bounds[index];
        if !obstacle.touches_sphere(&centre, radius) {
            return false;
        }
        self.ensure_placed(data, index);
        let error = self.scene().bodies()[m.body].sphere_error;
        let frame = self.link_pose(data, m);
        let mut touched = false;
        'clusters: for (spheres, bound) in &m.clusters {
            // A cluster's bound culls its spheres (a body of one cluster was just culled).
            if m.clusters.len() > 1 && !obstacle.touches_sphere(&frame.transform_point(&bound.centre), bound.radius) {
                continue;
            }
            for i in spheres.clone() {
                let (c, r) = self.sphere(data, i);
                match obstacle.sphere_depth(&c, r) {
                    Some(depth) if depth > error && !exact => return true,
                    Some(_) => touched = true,
                    None => {}
                }
                // Exact mode confirms any touch, so the other spheres cannot change the answer.
                if touched && exact {
                    break 'clusters;
                }
            }
        }
        touched && self.exact_body_obstacle(data, m, obstacle)
    }

    fn body_spheres_hit_body(&self, data: &mut CheckerData, a: usize, b: usize) -> bool {
        let ((ca, ra), (cb, rb)) = (data.bounds[a], data.bounds[b]);
        if (ca - cb).norm_squared() > (ra + rb) * (ra + rb) {
            return false;
        }
        self.ensure_placed(data, a);
        self.ensure_placed(data, b);
        let (ma, mb) = (&self.scene().moving()[a], &self.scene().moving()[b]);
        let (frame_a, frame_b) = (self.link_pose(data, ma), self.link_pose(data, mb));
        let near = |(c, r): (Vector3<f64>, f64), (d, s): (Vector3<f64>, f64)| (c - d).norm_squared() <= (r + s) * (r + s);
        ma.clusters.iter().any(|(spheres_a, bound_a)| {
            let cluster_a = (frame_a.transform_point(&bound_a.centre), bound_a.radius);
            // Clusters of a that miss b's bound skip b's clusters altogether.
            near(cluster_a, (cb, rb))
                && mb.clusters.iter().any(|(spheres_b, bound_b)| {
                    near(cluster_a, (frame_b.transform_point(&bound_b.centre), bound_b.radius))
                        && spheres_a.clone().any(|i| {
                            let (xi, yi, zi, ri) = (data.world_x[i], data.world_y[i], data.world_z[i], self.scene().spheres().radius[i]);
                            spheres_b.clone().any(|j| {
                                let (dx, dy, dz, rr) =
                                    (data.world_x[j] - xi, data.world_y[j] - yi, data.world_z[j] - zi, self.scene().spheres().radius[j] + ri);
                                dx * dx + dy * dy + dz * dz <= rr * rr
                            })
                        })
                })
        })
    }

    /// Whether moving bodies `a` and `b` collide. In fast mode, a pair collides where each body's
    /// spheres touch the other's true shapes and the spheres meet: each test holds wherever the
    /// true geometry touches. Within one arm, neighbours across a joint face each other with their
    /// sphere-capped ends, so hits there are confirmed on the true geometry even in fast mode.
    fn self_pair_collides(&self, data: &mut CheckerData, pair: usize, exact: bool) -> bool {
        let (a, b) = self.scene().self_pairs()[pair];
        if let Some(table) = self.scene().pair_table_of(pair) {
            let table = &self.scene().pair_tables()[table];
            if table.certifies(&data.q_arms[table.arm]) {
                return false;
            }
        }
        let confirm = exact || self.scene().moving()[a].arm == self.scene().moving()[b].arm;
        if !self.body_spheres_hit_body(data, a, b) {
            return false;
        }
        let (ma, mb) = (&self.scene().moving()[a], &self.scene().moving()[b]);
        if confirm {
            self.exact_body_body(data, ma, mb)
        } else {
            self.spheres_touch_shapes(data, ma, mb) && self.spheres_touch_shapes(data, mb, ma)
        }
    }

    /// The first colliding pair found at `q`, or `None`. `q` must be checked by the caller.
    pub fn first_collision(&self, data: &mut CheckerData, q: &[f64], mode: CheckMode) -> Option<(Part, Part)> {
        self.collision_in_scope(data, q, mode, Scope::ALL)
    }

    /// As [`Self::first_collision`], restricted to `scope`.
    pub fn collision_in_scope(&self, data: &mut CheckerData, q: &[f64], mode: CheckMode, scope: Scope) -> Option<(Part, Part)> {
        self.place(data, q);
        let in_scope = |m: &MovingBody| scope.arm.is_none_or(|a| a.index() == m.arm);
        let exact = mode == CheckMode::Exact;
        let near = [
            self.scene().obstacles().iter().map(|o| o.bounds_overlap(&data.arm_lower[0], &data.arm_upper[0])).fold(0u64, |mask, hit| (mask << 1) | hit as u64),
            self.scene().obstacles().iter().map(|o| o.bounds_overlap(&data.arm_lower[1], &data.arm_upper[1])).fold(0u64, |mask, hit| (mask << 1) | hit as u64),
        ];
        let count = self.scene().obstacles().len();
        for (index, m) in self.scene().moving().iter().enumerate() {
            if !in_scope(m) {
                continue;
            }
            for &o in self.scene().obstacle_checks(index) {
                let obstacle = &self.scene().obstacles()[o];
                // Bit (count − 1 − o) of the arm's mask: the obstacle overlaps the arm's bounds.
                if !scope.world || (count <= 64 && (near[m.arm] >> (count - 1 - o)) & 1 == 0) {
                    continue;
                }
                if self.body_obstacle_collides(data, m, index, obstacle, exact) {
                    return Some((Part::Body(m.body), Part::Obstacle(o)));
                }
            }
            for &s in self.scene().static_checks(index) {
                let (owner, part) = &self.scene().static_parts()[s];
                if self.body_obstacle_collides(data, m, index, part, exact) {
                    return Some((Part::Body(m.body), Part::Body(*owner)));
                }
            }
        }
        let arms_apart = (0..3).any(|a| data.arm_lower[0][a] > data.arm_upper[1][a] || data.arm_lower[1][a] > data.arm_upper[0][a]);
        for (pair, &(a, b)) in self.scene().self_pairs().iter().enumerate() {
            let same_arm = self.scene().moving()[a].arm == self.scene().moving()[b].arm;
            if (arms_apart && !same_arm) || !in_scope(&self.scene().moving()[a]) || !in_scope(&self.scene().moving()[b]) {
                continue;
            }
            if !same_arm {
                let (ga, gb) = (self.scene().group_of()[a], self.scene().group_of()[b]);
                let apart = (0..3).any(|k| data.group_lower[ga][k] > data.group_upper[gb][k] || data.group_lower[gb][k] > data.group_upper[ga][k]);
                if apart {
                    continue;
                }
            }
            if self.self_pair_collides(data, pair, exact) {
                return Some((Part::Body(self.scene().moving()[a].body), Part::Body(self.scene().moving()[b].body)));
            }
        }
        if scope == Scope::ALL {
            for arm in 0..2 {
                if let Some(hit) = self.object_collision(data, arm, exact) {
                    return Some(hit);
                }
            }
        }
        None
    }

    /// The obstacles, then the static robot's parts (each named by its body).
    fn world_parts(&self) -> impl Iterator<Item = (Part, &Obstacle)> {
        let obstacles = self.scene().obstacles().iter().enumerate().map(|(o, obstacle)| (Part::Obstacle(o), obstacle));
        obstacles.chain(self.scene().static_parts().iter().map(|(owner, part)| (Part::Body(*owner), part)))
    }

    /// Whether any of the world-frame `spheres` overlaps a placed sphere of moving body `m`.
    fn spheres_hit_body(&self, data: &CheckerData, spheres: &[Sphere], m: &MovingBody) -> bool {
        spheres.iter().any(|s| m.spheres.clone().any(|i| (self.sphere(data, i).0 - s.centre).norm() <= self.scene().spheres().radius[i] + s.radius))
    }

    fn object_collision(&self, data: &mut CheckerData, arm: usize, exact: bool) -> Option<(Part, Part)> {
        // Spheres of every body near the object, placed up front so the tests below can borrow.
        if self.held().by_index(arm).is_some() {
            let (centre, radius) = data.object_bounds[arm];
            for index in 0..self.scene().moving().len() {
                let (c, r) = data.bounds[index];
                if (c - centre).norm_squared() <= (r + radius) * (r + radius) {
                    self.ensure_placed(data, index);
                }
            }
        }
        let data: &CheckerData = data;
        let object = self.held().by_index(arm)?;
        let spheres = &data.objects[arm];
        let (bound_centre, bound_radius) = data.object_bounds[arm];
        let object_pose = || self.object_pose(data, arm);
        for (o, obstacle) in self.world_parts().filter(|_| !object.kept_clear) {
            if obstacle.touches_sphere(&bound_centre, bound_radius)
                && spheres.iter().any(|s| obstacle.touches_sphere(&s.centre, s.radius))
                && (!exact || shapes_touch(&object_pose(), &object.parry.0, &obstacle.parry_pose, &obstacle.parry))
            {
                return Some((Part::Object(ArmId::BOTH[arm]), o));
            }
        }
        for (index, m) in self.scene().moving().iter().enumerate() {
            let body = &self.scene().bodies()[m.body];
            if object.may_touch(arm, m.arm, body.is_gripper) {
                continue;
            }
            let (c, r) = data.bounds[index];
            if (c - bound_centre).norm_squared() > (r + bound_radius).powi(2) {
                continue;
            }
            let hit = self.spheres_hit_body(data, spheres, m);
            if hit {
                let confirmed = !exact || {
                    let anchor = self.link_pose(data, m);
                    let pose = object_pose();
                    m.parry_parts.iter().any(|(shape, local)| shapes_touch(&parry_pose(&anchor.compose(local)), shape, &pose, &object.parry.0))
                };
                if confirmed {
                    return Some((Part::Object(ArmId::BOTH[arm]), Part::Body(m.body)));
                }
            }
        }
        // The two held objects against each other.
        if arm == 0 {
            if let Some(other) = self.held().by_index(1) {
                let hit = spheres_overlap(spheres, &data.objects[1]);
                if hit && (!exact || shapes_touch(&object_pose(), &object.parry.0, &self.object_pose(data, 1), &other.parry.0)) {
                    return Some((Part::Object(ArmId::Left), Part::Object(ArmId::Right)));
                }
            }
        }
        self.fingers_collision(data, arm, exact)
    }

    /// What the closed fingers of the hand of `arm` (holding an object) touch: the world, the
    /// static robot, the other arm and what the other hand holds. Bodies must be placed near
    /// the object's bound, which holds the fingers.
    fn fingers_collision(&self, data: &CheckerData, arm: usize, exact: bool) -> Option<(Part, Part)> {
        let object = self.held().by_index(arm)?;
        object.fingers.as_ref()?;
        let fingers = Part::Fingers(ArmId::BOTH[arm]);
        let spheres = &data.fingers[arm];
        let (bound_centre, bound_radius) = data.object_bounds[arm];
        let finger_shapes = || self.held_shapes(data, arm).filter(|h| h.finger);
        for (o, obstacle) in self.world_parts().filter(|_| !object.kept_clear) {
            if obstacle.touches_sphere(&bound_centre, bound_radius)
                && spheres.iter().any(|s| obstacle.touches_sphere(&s.centre, s.radius))
                && (!exact || finger_shapes().any(|h| shapes_touch(&h.pose, h.shape, &obstacle.parry_pose, &obstacle.parry)))
            {
                return Some((fingers, o));
            }
        }
        for (index, m) in self.scene().moving().iter().enumerate() {
            if AttachedObject::fingers_may_touch(arm, m.arm) {
                continue;
            }
            let (c, r) = data.bounds[index];
            if (c - bound_centre).norm_squared() > (r + bound_radius).powi(2) {
                continue;
            }
            let hit = self.spheres_hit_body(data, spheres, m);
            // Always confirmed: a gripper reaching for the object comes this close to them.
            if hit && {
                let anchor = self.link_pose(data, m);
                finger_shapes().any(|h| m.parry_parts.iter().any(|(shape, local)| shapes_touch(&parry_pose(&anchor.compose(local)), shape, &h.pose, h.shape)))
            } {
                return Some((fingers, Part::Body(m.body)));
            }
        }
        let other = 1 - arm;
        if let Some(other_object) = self.held().by_index(other).filter(|o| !o.may_touch(other, arm, true)) {
            let hit = spheres_overlap(spheres, &data.objects[other]);
            if hit && finger_shapes().any(|h| shapes_touch(&h.pose, h.shape, &self.object_pose(data, other), &other_object.parry.0)) {
                return Some((fingers, Part::Object(ArmId::BOTH[other])));
            }
        }
        if arm == 0 && self.held().by_index(1).is_some_and(|o| o.fingers.is_some()) {
            let hit = spheres_overlap(spheres, &data.fingers[1]);
            let theirs = || self.held_shapes(data, 1).filter(|h| h.finger);
            if hit && finger_shapes().any(|h| theirs().any(|t| shapes_touch(&h.pose, h.shape, &t.pose, t.shape))) {
                return Some((fingers, Part::Fingers(ArmId::Right)));
            }
        }
        None
    }

    /// Every colliding pair at `q` (for reports; slower than `first_collision`).
    pub fn all_collisions(&self, data: &mut CheckerData, q: &[f64], mode: CheckMode) -> Vec<(Part, Part)> {
        self.place(data, q);
        let exact = mode == CheckMode::Exact;
        let mut out = Vec::new();
        for (index, m) in self.scene().moving().iter().enumerate() {
            for &o in self.scene().obstacle_checks(index) {
                if self.body_obstacle_collides(data, m, index, &self.scene().obstacles()[o], exact) {
                    out.push((Part::Body(m.body), Part::Obstacle(o)));
                }
            }
            let mut owners = Vec::new();
            for &s in self.scene().static_checks(index) {
                let (owner, part) = &self.scene().static_parts()[s];
                if !owners.contains(owner) && self.body_obstacle_collides(data, m, index, part, exact) {
                    owners.push(*owner);
                    out.push((Part::Body(m.body), Part::Body(*owner)));
                }
            }
        }
        for (pair, &(a, b)) in self.scene().self_pairs().iter().enumerate() {
            if self.self_pair_collides(data, pair, exact) {
                out.push((Part::Body(self.scene().moving()[a].body), Part::Body(self.scene().moving()[b].body)));
            }
        }
        for arm in 0..2 {
            if let Some(hit) = self.object_collision(data, arm, exact) {
                out.push(hit);
            }
        }
        out
    }

    /// For the ACM's sampling: every pair of robot bodies at `q` whose sphere models overlap,
    /// passed to `pair` with whether their true geometry touches too. One pass answers both, and
    /// the pair tables are not consulted: they certify clearance, not the spheres' overlap.
    pub fn robot_contacts(&self, data: &mut CheckerData, q: &[f64], pair: &mut dyn FnMut(usize, usize, bool)) {
        self.place(data, q);
        for (index, m) in self.scene().moving().iter().enumerate() {
            // A static body may have several parts: it overlaps if any does, touches if any does.
            let mut owners: Vec<(usize, bool)> = Vec::new();
            for &s in self.scene().static_checks(index) {
                let (owner, part) = &self.scene().static_parts()[s];
                if !self.spheres_touch_obstacle(data, m, index, part) {
                    continue;
                }
                let slot = match owners.iter().position(|(o, _)| o == owner) {
                    Some(slot) => slot,
                    None => {
                        owners.push((*owner, false));
                        owners.len() - 1
                    }
                };
                if !owners[slot].1 {
                    owners[slot].1 = self.exact_body_obstacle(data, m, part);
                }
            }
            for (owner, touching) in owners {
                pair(m.body, owner, touching);
            }
        }
        for &(a, b) in self.scene().self_pairs() {
            if self.body_spheres_hit_body(data, a, b) {
                let (ma, mb) = (&self.scene().moving()[a], &self.scene().moving()[b]);
                pair(ma.body, mb.body, self.exact_body_body(data, ma, mb));
            }
        }
    }

    /// Whether any sphere of body `m` (moving index `index`) touches `obstacle`.
    fn spheres_touch_obstacle(&self, data: &mut CheckerData, m: &MovingBody, index: usize, obstacle: &Obstacle) -> bool {
        let (centre, radius) = data.bounds[index];
        if !obstacle.touches_sphere(&centre, radius) {
            return false;
        }
        self.ensure_placed(data, index);
        let frame = self.link_pose(data, m);
        m.clusters.iter().any(|(spheres, bound)| {
            (m.clusters.len() == 1 || obstacle.touches_sphere(&frame.transform_point(&bound.centre), bound.radius))
                && spheres.clone().any(|i| {
                    let (c, r) = self.sphere(data, i);
                    obstacle.touches_sphere(&c, r)
                })
        })
    }

    pub fn part_name(&self, part: Part) -> String {
        match part {
            Part::Body(b) => self.scene().bodies()[b].name.clone(),
            Part::Obstacle(o) => self.scene().obstacles()[o].name.clone(),
            Part::Object(arm) => self.held().object(arm).map_or("object".into(), |o| o.name.clone()),
            Part::Fingers(arm) => format!("{} fingers (closed on {})", arm.name(), self.held().object(arm).map_or("the object", |o| o.name.as_str())),
        }
    }

    /// The exact distance between moving body `m` and `obstacle` where below `limit` (`limit` or
    /// more otherwise). The body's frames must be placed.
    pub(super) fn body_obstacle_distance(&self, data: &CheckerData, m: &MovingBody, obstacle: &Obstacle, limit: f64) -> f64 {
        let anchor = self.link_pose(data, m);
        let mut d = limit;
        for ((shape, local), (hull, _)) in m.parry_parts.iter().zip(&m.hull_parts) {
            let pose = parry_pose(&anchor.compose(local));
            if hull_clears(shape, &pose, hull, &obstacle.parry_pose, &obstacle.parry, d) {
                continue;
            }
            d = d.min(bounded_distance(&pose, shape, &obstacle.parry_pose, &obstacle.parry, d));
        }
        d
    }

    /// As [`Self::body_obstacle_distance`], between two moving bodies.
    pub(super) fn body_body_distance(&self, data: &CheckerData, a: &MovingBody, b: &MovingBody, limit: f64) -> f64 {
        let (pa, pb) = (self.link_pose(data, a), self.link_pose(data, b));
        let mut d = limit;
        for ((sa, la), (hull_a, _)) in a.parry_parts.iter().zip(&a.hull_parts) {
            let pose_a = parry_pose(&pa.compose(la));
            for ((sb, lb), (hull_b, _)) in b.parry_parts.iter().zip(&b.hull_parts) {
                let pose_b = parry_pose(&pb.compose(lb));
                if (sa.as_trimesh().is_some() || sb.as_trimesh().is_some()) && bounded_distance(&pose_a, hull_a, &pose_b, hull_b, d) >= d {
                    continue;
                }
                d = d.min(bounded_distance(&pose_a, sa, &pose_b, sb, d));
            }
        }
        d
    }

    /// The pairs of what `arm` holds, as `object_collision` checks them. For each held shape (the
    /// object, then its closed fingers): every obstacle and static link, and every moving body it
    /// may not touch; then what the other hand holds: the left arm's object with the right's,
    /// its fingers with the other object unless it may touch it, and the left arm's fingers with
    /// the right's. Calls `visit(held shape, other part, its pose and shape, moving body or None)`
    /// until it returns false; returns whether every call returned true.
    pub(super) fn for_object_pairs(
        &self,
        data: &CheckerData,
        arm: usize,
        mut visit: impl FnMut(&HeldShape, Part, &Pose, &SharedShape, Option<usize>) -> bool,
    ) -> bool {
        let Some(object) = self.held().by_index(arm) else { return true };
        let other = 1 - arm;
        for held in self.held_shapes(data, arm) {
            for (part, obstacle) in self.world_parts().filter(|_| !object.kept_clear) {
                if !visit(&held, part, &obstacle.parry_pose, &obstacle.parry, None) {
                    return false;
                }
            }
            for (index, m) in self.scene().moving().iter().enumerate() {
                let skip = match held.finger {
                    true => AttachedObject::fingers_may_touch(arm, m.arm),
                    false => object.may_touch(arm, m.arm, self.scene().bodies()[m.body].is_gripper),
                };
                if skip {
                    continue;
                }
                let anchor = self.link_pose(data, m);
                for (shape, local) in &m.parry_parts {
                    if !visit(&held, Part::Body(m.body), &parry_pose(&anchor.compose(local)), shape, Some(index)) {
                        return false;
                    }
                }
            }
            let Some(other_object) = self.held().by_index(other) else { continue };
            for other_held in self.held_shapes(data, other) {
                let wanted = match (held.finger, other_held.finger) {
                    (false, false) | (true, true) => arm == 0,
                    (true, false) => !other_object.may_touch(other, arm, true),
                    (false, true) => false,
                };
                let part = if other_held.finger { Part::Fingers(ArmId::BOTH[other]) } else { Part::Object(ArmId::BOTH[other]) };
                if wanted && !visit(&held, part, &other_held.pose, other_held.shape, None) {
                    return false;
                }
            }
        }
        true
    }

    /// The smallest exact distance between any pair that [`Self::first_collision`] checks at `q`
    /// (0 when in contact), and the pair. Sphere models bound each pair's distance from below,
    /// so most pairs are never measured, and each measured one is bounded by the best so far.
    pub fn min_distance(&self, data: &mut CheckerData, q: &[f64]) -> (f64, Option<(Part, Part)>) {
        self.place(data, q);
        for index in 0..self.scene().moving().len() {
            self.ensure_placed(data, index);
        }
        enum Pair {
            Obstacle(usize, usize),
            Static(usize, usize),
            Bodies(usize, usize),
            Object(usize),
        }
        let sphere_gap = |c: &Vector3<f64>, r: f64, obstacle: &Obstacle| {
            let d = match &obstacle.shape {
                Primitive::Mesh(_) => (c - obstacle.centre).norm() - obstacle.radius,
                shape => shape.signed_distance(&obstacle.inverse.transform_point(c)),
            };
            (d - r).max(0.0)
        };
        // Candidates: (lower bound, pair).
        let mut pairs: Vec<(f64, Pair)> = Vec::new();
        for (index, m) in self.scene().moving().iter().enumerate() {
            let lower = |obstacle: &Obstacle| {
                m.spheres
                    .clone()
                    .map(|i| {
                        let (c, r) = self.sphere(data, i);
                        sphere_gap(&c, r, obstacle)
                    })
                    .fold(f64::INFINITY, f64::min)
            };
            for &o in self.scene().obstacle_checks(index) {
                pairs.push((lower(&self.scene().obstacles()[o]), Pair::Obstacle(index, o)));
            }
            for &s in self.scene().static_checks(index) {
                pairs.push((lower(&self.scene().static_parts()[s].1), Pair::Static(index, s)));
            }
        }
        for &(a, b) in self.scene().self_pairs() {
            let ((ca, ra), (cb, rb)) = (data.bounds[a], data.bounds[b]);
            pairs.push((((ca - cb).norm() - ra - rb).max(0.0), Pair::Bodies(a, b)));
        }
        for arm in (0..2).filter(|&arm| self.held().by_index(arm).is_some()) {
            pairs.push((0.0, Pair::Object(arm)));
        }
        pairs.sort_by(|x, y| x.0.total_cmp(&y.0));
        let data: &CheckerData = data;
        let mut best = (f64::INFINITY, None);
        for (bound, pair) in pairs {
            if bound >= best.0 {
                break;
            }
            let limit = best.0;
            let (d, parts) = match pair {
                Pair::Obstacle(index, o) => (
                    self.body_obstacle_distance(data, &self.scene().moving()[index], &self.scene().obstacles()[o], limit),
                    (Part::Body(self.scene().moving()[index].body), Part::Obstacle(o)),
                ),
                Pair::Static(index, s) => {
                    let (owner, part) = &self.scene().static_parts()[s];
                    (
                        self.body_obstacle_distance(data, &self.scene().moving()[index], part, limit),
                        (Part::Body(self.scene().moving()[index].body), Part::Body(*owner)),
                    )
                }
                Pair::Bodies(a, b) => (
                    self.body_body_distance(data, &self.scene().moving()[a], &self.scene().moving()[b], limit),
                    (Part::Body(self.scene().moving()[a].body), Part::Body(self.scene().moving()[b].body)),
                ),
                Pair::Object(arm) => {
                    let (mut d, mut parts) = (limit, (Part::Object(ArmId::BOTH[arm]), Part::Object(ArmId::BOTH[arm])));
                    self.for_object_pairs(data, arm, |held, part, other_pose, other, _| {
                        let x = bounded_distance(&held.pose, held.shape, other_pose, other, d);
                        if x < d {
                            let own = if held.finger { Part::Fingers(ArmId::BOTH[arm]) } else { Part::Object(ArmId::BOTH[arm]) };
                            (d, parts) = (x, (own, part));
                        }
                        true
                    });
                    (d, parts)
                }
            };
            if d < best.0 {
                best = (d, Some(parts));
            }
        }
        best
    }
}
