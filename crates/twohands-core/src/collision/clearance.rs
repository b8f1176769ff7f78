//! The certificate that a stretch of a motion sweep is free, in f64: every pair the kernel left
//! open is farther apart, exactly, than its two parts move over the stretch.

use super::checker::{CheckerData, CollisionChecker, Part};
use super::contact::{bounded_distance, EXACT_MARGIN};
use super::lanes::LaneVerdict;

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
        let world = self.scene().obstacles().len();
        let mut result = Stretch::Free;
        for &(body, p, _) in data.lanes.open_primitives.iter().filter(|&&(_, _, lanes)| bit(lanes)) {
            let obstacle = if p < world { &self.scene().obstacles()[p] } else { &self.scene().static_parts()[p - world].1 };
            let limit = margin(body) + EXACT_MARGIN;
            result = result.and(Stretch::of_distance(self.body_obstacle_distance(data, &self.scene().moving()[body], obstacle, limit), limit));
            if result == Stretch::Contact {
                return result;
            }
        }
        for &(pair, _) in data.lanes.open_pairs.iter().filter(|&&(_, lanes)| bit(lanes)) {
            let (a, b) = self.scene().self_pairs()[pair];
            let limit = self.lane_model().pair_margin(&data.lanes, a, b, lane) + EXACT_MARGIN;
            result = result.and(Stretch::of_distance(self.body_body_distance(data, &self.scene().moving()[a], &self.scene().moving()[b], limit), limit));
            if result == Stretch::Contact {
                return result;
            }
        }
        if bit(verdict.suspect) {
            for arm in (0..2).filter(|&arm| self.held().by_index(arm).is_some()) {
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
        let own = data.lanes.object_margin(arm, lane);
        let (centre, radius) = data.object_bounds[arm];
        let mut result = Stretch::Free;
        self.for_object_pairs(data, arm, |held, part, other_pose, other, body| {
            let limit = own + self.part_margin(data, part, body, lane) + EXACT_MARGIN;
            // Bodies whose bounds are that far apart need no distance.
            let far = body.is_some_and(|index| {
                let (c, r) = data.bounds[index];
                (c - centre).norm() > r + radius + limit
            });
            if !far {
                result = result.and(Stretch::of_distance(bounded_distance(&held.pose, held.shape, other_pose, other, limit), limit));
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
            (Part::Object(other_arm) | Part::Fingers(other_arm), _) => data.lanes.object_margin(other_arm.index(), lane),
            _ => 0.0,
        }
    }
}
