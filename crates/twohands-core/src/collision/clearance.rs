//! Exact clearances in f64: each checked pair's distance bounded by a limit, the smallest over
//! all pairs (`min_distance`), and the certificate that a stretch of a motion sweep is free (every
//! pair the kernel left open is farther apart than its two parts move over the stretch).

use nalgebra::Vector3;
use parry3d_f64::math::Pose;
use parry3d_f64::shape::SharedShape;

use super::checker::{bounded_distance, CheckerData, CollisionChecker, MovingBody, Part, EXACT_MARGIN};
use super::environment::Obstacle;
use super::lanes::LaneVerdict;
use super::shapes::{parry_pose, Primitive};

/// What an f64 measurement says of a stretch of a motion sweep.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Stretch {
    /// Every configuration of the stretch is free.
    Free,
    /// Neither proven free nor in contact at its middle: split it.
    Open,
    /// Its middle configuration collides.
    Contact,
}

impl Stretch {
    /// A pair at distance `d` (measured below `limit` = widening + exact margin).
    fn of_distance(d: f64, limit: f64) -> Stretch {
        // `limit` itself stands for "at least the limit", even where the widening is 0.
        if d >= limit {
            Stretch::Free
        } else if d <= EXACT_MARGIN {
            Stretch::Contact
        } else {
            Stretch::Open
        }
    }

    /// Both stretches' pairs together.
    fn and(self, other: Stretch) -> Stretch {
        match (self, other) {
            (Stretch::Contact, _) | (_, Stretch::Contact) => Stretch::Contact,
            (Stretch::Open, _) | (_, Stretch::Open) => Stretch::Open,
            _ => Stretch::Free,
        }
    }
}

impl CollisionChecker {
    /// The exact distance between moving body `m` and `obstacle` where below `limit` (`limit` or
    /// more otherwise). The body's frames must be placed.
    pub(super) fn body_obstacle_distance(&self, data: &CheckerData, m: &MovingBody, obstacle: &Obstacle, limit: f64) -> f64 {
        let anchor = self.link_pose(data, m);
        let mut d = limit;
        for (shape, local) in &m.parry_parts {
            d = d.min(bounded_distance(&parry_pose(&anchor.compose(local)), shape, &obstacle.parry_pose, &obstacle.parry, d));
        }
        d
    }

    /// As [`Self::body_obstacle_distance`], between two moving bodies.
    pub(super) fn body_body_distance(&self, data: &CheckerData, a: &MovingBody, b: &MovingBody, limit: f64) -> f64 {
        let (pa, pb) = (self.link_pose(data, a), self.link_pose(data, b));
        let mut d = limit;
        for (sa, la) in &a.parry_parts {
            let pose_a = parry_pose(&pa.compose(la));
            for (sb, lb) in &b.parry_parts {
                d = d.min(bounded_distance(&pose_a, sa, &parry_pose(&pb.compose(lb)), sb, d));
            }
        }
        d
    }

    /// The pairs of the object held by `arm`, as `object_collision` checks them: every obstacle and
    /// static link, every moving body but the holding gripper's, and (for the left arm's object)
    /// the right arm's object. Calls `visit(other part, its pose and shape, moving body or None)`
    /// until it returns false; returns whether every call returned true.
    pub(super) fn for_object_pairs(&self, data: &CheckerData, arm: usize, mut visit: impl FnMut(Part, &Pose, &SharedShape, Option<usize>) -> bool) -> bool {
        let world = self.obstacles.iter().enumerate().map(|(o, obstacle)| (Part::Obstacle(o), obstacle));
        for (part, obstacle) in world.chain(self.static_parts.iter().map(|(owner, obstacle)| (Part::Body(*owner), obstacle))) {
            if !visit(part, &obstacle.parry_pose, &obstacle.parry, None) {
                return false;
            }
        }
        for (index, m) in self.moving.iter().enumerate() {
            if m.arm == arm && self.bodies[m.body].is_gripper {
                continue;
            }
            let anchor = self.link_pose(data, m);
            for (shape, local) in &m.parry_parts {
                if !visit(Part::Body(m.body), &parry_pose(&anchor.compose(local)), shape, Some(index)) {
                    return false;
                }
            }
        }
        if let (0, Some(other)) = (arm, &self.attached[1]) {
            return visit(Part::Object(1), &self.object_pose(data, 1), &other.parry.0, None);
        }
        true
    }

    /// The smallest exact distance between any pair that [`Self::first_collision`] checks at `q`
    /// (0 when in contact), and the pair. Sphere models bound each pair's distance from below,
    /// so most pairs are never measured, and each measured one is bounded by the best so far.
    pub fn min_distance(&self, data: &mut CheckerData, q: &[f64]) -> (f64, Option<(Part, Part)>) {
        self.place(data, q);
        for index in 0..self.moving.len() {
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
        for (index, m) in self.moving.iter().enumerate() {
            let lower = |obstacle: &Obstacle| {
                m.spheres
                    .clone()
                    .map(|i| {
                        let (c, r) = self.sphere(data, i);
                        sphere_gap(&c, r, obstacle)
                    })
                    .fold(f64::INFINITY, f64::min)
            };
            for (o, obstacle) in self.obstacles.iter().enumerate() {
                pairs.push((lower(obstacle), Pair::Obstacle(index, o)));
            }
            for &s in &self.static_checks[index] {
                pairs.push((lower(&self.static_parts[s].1), Pair::Static(index, s)));
            }
        }
        for &(a, b) in &self.self_pairs {
            let ((ca, ra), (cb, rb)) = (data.bounds[a], data.bounds[b]);
            pairs.push((((ca - cb).norm() - ra - rb).max(0.0), Pair::Bodies(a, b)));
        }
        for arm in (0..2).filter(|&arm| self.attached[arm].is_some()) {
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
                    self.body_obstacle_distance(data, &self.moving[index], &self.obstacles[o], limit),
                    (Part::Body(self.moving[index].body), Part::Obstacle(o)),
                ),
                Pair::Static(index, s) => {
                    let (owner, part) = &self.static_parts[s];
                    (self.body_obstacle_distance(data, &self.moving[index], part, limit), (Part::Body(self.moving[index].body), Part::Body(*owner)))
                }
                Pair::Bodies(a, b) => {
                    (self.body_body_distance(data, &self.moving[a], &self.moving[b], limit), (Part::Body(self.moving[a].body), Part::Body(self.moving[b].body)))
                }
                Pair::Object(arm) => {
                    let pose = self.object_pose(data, arm);
                    let shape = &self.attached[arm].as_ref().expect("attached").parry.0;
                    let (mut d, mut with) = (limit, Part::Object(arm));
                    self.for_object_pairs(data, arm, |part, other_pose, other, _| {
                        let x = bounded_distance(&pose, shape, other_pose, other, d);
                        if x < d {
                            (d, with) = (x, part);
                        }
                        true
                    });
                    (d, (Part::Object(arm), with))
                }
            };
            if d < best.0 {
                best = (d, Some(parts));
            }
        }
        best
    }

    /// Lane `lane` of the kernel's last `verdict` in a motion sweep, at its stretch's middle `q`:
    /// [`Stretch::Free`] where every pair the kernel left open there is farther apart, exactly,
    /// than its two parts move over the stretch (the kernel's widenings), which proves the whole
    /// stretch free; [`Stretch::Contact`] where a pair touches at `q` itself. The kernel leaves open
    /// the pairs it lists for the lane and, in a suspect lane, the held objects' pairs; the rest it
    /// certified. Lanes it found definitely hit stay open. Exact mode's semantics: the kernel's
    /// verdict must come from an exact-mode check, which lists every hit.
    pub(super) fn stretch_clearance(&self, data: &mut CheckerData, q: &[f64], verdict: &LaneVerdict, lane: usize) -> Stretch {
        let bit = |mask: u32| mask >> lane & 1 == 1;
        if bit(verdict.definite) {
            return Stretch::Open;
        }
        self.place(data, q);
        let data: &CheckerData = data;
        let margin = |body: usize| data.lanes.body_margin(body, lane);
        let world = self.obstacles.len();
        let mut result = Stretch::Free;
        for &(body, p, _) in data.lanes.suspect_primitives.iter().filter(|&&(_, _, lanes)| bit(lanes)) {
            let obstacle = if p < world { &self.obstacles[p] } else { &self.static_parts[p - world].1 };
            let limit = margin(body) + EXACT_MARGIN;
            result = result.and(Stretch::of_distance(self.body_obstacle_distance(data, &self.moving[body], obstacle, limit), limit));
            if result == Stretch::Contact {
                return result;
            }
        }
        for &(pair, _) in data.lanes.suspect_pairs.iter().filter(|&&(_, lanes)| bit(lanes)) {
            let (a, b) = self.self_pairs[pair];
            let limit = self.lane_model().pair_margin(&data.lanes, a, b, lane) + EXACT_MARGIN;
            result = result.and(Stretch::of_distance(self.body_body_distance(data, &self.moving[a], &self.moving[b], limit), limit));
            if result == Stretch::Contact {
                return result;
            }
        }
        if bit(verdict.suspect) {
            for arm in (0..2).filter(|&arm| self.attached[arm].is_some()) {
                result = result.and(self.object_clearance(data, arm, lane));
                if result == Stretch::Contact {
                    return result;
                }
            }
        }
        result
    }

    /// [`Self::stretch_clearance`] of the object held by `arm`, measured exactly against each part
    /// it is checked against. Bodies must be placed.
    fn object_clearance(&self, data: &CheckerData, arm: usize, lane: usize) -> Stretch {
        let pose = self.object_pose(data, arm);
        let shape = &self.attached[arm].as_ref().expect("attached").parry.0;
        let own = data.lanes.object_margin(arm, lane);
        let (centre, radius) = data.object_bounds[arm];
        let mut result = Stretch::Free;
        self.for_object_pairs(data, arm, |part, other_pose, other, body| {
            let limit = own + self.part_margin(data, part, body, lane) + EXACT_MARGIN;
            // Bodies whose bounds are that far apart need no distance.
            let far = body.is_some_and(|index| {
                let (c, r) = data.bounds[index];
                (c - centre).norm() > r + radius + limit
            });
            if !far {
                result = result.and(Stretch::of_distance(bounded_distance(&pose, shape, other_pose, other, limit), limit));
            }
            result != Stretch::Contact
        });
        result
    }

    /// The widening of the part an object is checked against: a moving body's, the other held
    /// object's, or none for obstacles and static links.
    fn part_margin(&self, data: &CheckerData, part: Part, body: Option<usize>, lane: usize) -> f64 {
        match (part, body) {
            (_, Some(index)) => data.lanes.body_margin(index, lane),
            (Part::Object(other_arm), _) => data.lanes.object_margin(other_arm, lane),
            _ => 0.0,
        }
    }
}
