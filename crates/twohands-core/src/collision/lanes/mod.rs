//! The batch kernel: `LANES` configurations checked at once, one per SIMD lane, in f32 (after
//! VAMP). Batches and motion segments go through it; single checks use it too, with every lane
//! holding the same configuration.
//!
//! It answers in three masks. *Definite* lanes collide as the fast mode defines it: a sphere of a
//! link sinks into an obstacle primitive or the torso deeper than the link's cover error, or two
//! links of different arms pass the pair test below. *Open* lanes have hits to be settled in f64
//! by the test of just the body or pair involved, listed in [`LaneData`]: shallow obstacle hits,
//! mesh obstacles (tested here by their bounding box), pairs within one arm, and every hit in
//! exact mode. *Suspect* lanes need the whole f64 check: held objects (tested here by their
//! bounding sphere). Lanes in none of these are free.
//!
//! A link pair collides in fast mode only where all three conservative tests hit: A's spheres
//! against B's true shapes, B's spheres against A's shapes, and sphere against sphere. Each test
//! contains the true contact, so their conjunction does too, and it drops most of the sphere
//! covers' overlap at the joints.
//!
//! The work is culled top down, per lane: each of the six link groups (shoulder, elbow, wrist and
//! hand of each arm) has a box around its links' bounding spheres; a group meets an obstacle or
//! another group only where the boxes overlap, a link only where its bounding sphere does, and
//! only then are its spheres placed and tested. Every radius is inflated by [`LANE_MARGIN`] so
//! that f32 round-off (about 1e-6 m over a chain) never clears what the f64 checker would flag.
//!
//! The kernel is split by stage: [`compile`] turns a [`CollisionScene`] (and the held objects of a
//! layer) into f32 arrays, [`check`] checks a block of lanes, and [`sweep`] widens the checks over
//! the stretches of a motion segment and holds still arms across checks.

mod check;
mod compile;
mod primitives;
mod sweep;

use std::ops::Range;
use std::sync::Arc;

use primitives::{LanePrimitive, LaneShape};
pub use sweep::StillArms;

use crate::collision::pair_table::PairTable;
use crate::kinematics::{FixedTransform, LaneChain, LaneFrame};
use crate::model::DualLayout;
use crate::vector::{Lanes, Mask, LANES};

#[cfg(doc)]
use crate::collision::CollisionScene;

/// Inflation of every radius and box in the kernel, in metres.
pub const LANE_MARGIN: f32 = 1e-5;

type Point = [Lanes; 3];

/// A part of a link's true geometry, placed in the frame of the joint that moves the link.
#[derive(Clone, Debug)]
struct LanePart {
    offset: FixedTransform,
    shape: LaneShape,
}

#[derive(Clone, Debug)]
struct LaneBody {
    arm: usize,
    joint: usize,
    group: usize,
    is_gripper: bool,
    bound: [f32; 3],
    bound_radius: f32,
    /// A sphere sunk deeper than this into an obstacle proves a contact: the cover's error, plus
    /// the f32 margins.
    deep: f32,
    /// The body's sphere clusters (indices into the model's cluster arrays); a cluster's bound
    /// is tested before its spheres are placed.
    clusters: Range<usize>,
    parts: Vec<LanePart>,
}

/// A held object compiled for the kernel (see [`LaneModel::compile_object`]): its bounding sphere
/// in the TCP frame, inflated, and its levers per joint of the holding arm.
#[derive(Clone, Debug)]
pub struct LaneObject {
    bound: [f32; 3],
    radius: f32,
    levers: Vec<f32>,
    /// Both grippers may touch it (the exchange), not only the holder's.
    both_grippers: bool,
}

/// The objects held by the left and the right hand, compiled for the kernel.
pub type LaneObjects = [Option<LaneObject>; 2];

/// How a body pair is tested.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum PairKind {
    /// Across the arms: the three sphere tests, definite in fast mode.
    Cross,
    /// Within one arm: the sphere tests; hits are settled by the exact test of the pair.
    SameArm,
    /// Within one arm, with a clearance table (index): lanes it cannot certify are settled by the
    /// exact test of the pair.
    Table(usize),
}

/// Bodies of one group pair: (body a, body b, index among the checker's pairs, how it is tested).
#[derive(Clone, Debug)]
struct GroupPairs {
    groups: (usize, usize),
    pairs: Vec<(usize, usize, usize, PairKind)>,
}

/// A collision scene's robot, obstacles and pairs, compiled for the kernel.
#[derive(Clone, Debug)]
pub struct LaneModel {
    chains: [LaneChain; 2],
    layout: DualLayout,
    bodies: Vec<LaneBody>,
    sphere_local: Vec<[f32; 3]>,
    sphere_radius: Vec<f32>,
    /// Sphere clusters of all bodies: bound centre (anchor frame), inflated radius, spheres.
    cluster_local: Vec<[f32; 3]>,
    cluster_radius: Vec<f32>,
    cluster_spheres: Vec<Range<usize>>,
    groups: usize,
    /// Per group, its bodies.
    group_members: Vec<Vec<usize>>,
    primitives: Vec<LanePrimitive>,
    /// Index `group × primitives + primitive`: the group's bodies that are checked against it.
    group_primitive_bodies: Vec<Vec<usize>>,
    group_pairs: Vec<GroupPairs>,
    pair_tables: Arc<Vec<PairTable>>,
    /// Per joint (left arm, then right), per body: how far any point of the body's bounding
    /// sphere moves per radian (or metre) of that joint (zero for the other arm's bodies), for
    /// motion sweeps. By joint, with the bodies in bundles of `LANES`, so that a sweep's rates
    /// take a few vector FMAs per joint.
    joint_levers: Vec<Vec<Lanes>>,
    /// Per joint (left arm, then right): continuous, so loaded modulo 2π.
    continuous: Vec<bool>,
    /// Per group, its arm.
    group_arm: Vec<usize>,
    /// Per arm: how far any point of the robot can be from the world origin, the reach the
    /// primitives' f32 slack is sized for (see [`LaneModel::compile_object`]).
    arm_reach: [f64; 2],
    reach: f64,
    /// Unique to this compilation (robot and world), so that what a workspace remembers of an
    /// earlier check is never applied to another world.
    generation: u64,
}

/// An arm configuration found free of everything but the other arm (the world, the torso and
/// itself), in a given compiled model and check mode.
#[derive(Clone, Debug)]
struct ArmClear {
    generation: u64,
    exact: bool,
    q: Vec<f64>,
}

/// Workspace for the kernel; `q[j]` holds joint j (left arm, then right) of every lane.
#[derive(Clone, Debug)]
pub struct LaneData {
    pub q: Vec<Lanes>,
    frames: [Vec<LaneFrame>; 2],
    bound_centre: Vec<Point>,
    group_lower: Vec<Point>,
    group_upper: Vec<Point>,
    world: Vec<Point>,
    /// Per body: its clusters' centres are placed; per cluster: its spheres are.
    placed: Vec<bool>,
    cluster_world: Vec<Point>,
    cluster_placed: Vec<bool>,
    object_centre: [Point; 2],
    /// In a motion sweep (while a [`StillArms`] guard of one is held), lane
    /// l stands for every configuration within `half_width[l]` · |end − start| of its own, joint
    /// by joint: each body's tests are widened by the most it can move over that range.
    pub half_width: Lanes,
    sweeping: bool,
    /// |end − start| per joint (left arm, then right), and per body and held object the most it
    /// moves per unit of half-width.
    sweep_rates: Vec<f32>,
    body_rates: Vec<Lanes>,
    object_rates: [f32; 2],
    /// This check's widening per body and held object (zero outside sweeps).
    margin: Vec<Lanes>,
    object_margin: [Lanes; 2],
    /// Per arm, what checks proved about it held still (see [`StillArms`]).
    still: [sweep::StillArm; 2],
    /// After a check: pairs (indices into the checker's pairs) that some lanes must settle with
    /// that pair's exact test alone.
    pub open_pairs: Vec<(usize, Mask)>,
    /// After a check: (moving body, primitive) hits that some lanes must settle exactly; primitives
    /// are the obstacles, then the torso's parts.
    pub open_primitives: Vec<(usize, usize, Mask)>,
}

/// f32 widenings read back in f64 are padded by this fraction (and [`F64_MARGIN_PAD`]), so that
/// the kernel's rounding never makes an f64 certificate of a sweep narrower than the kernel's.
const F64_MARGIN_SCALE: f64 = 1.0 + 1e-5;
const F64_MARGIN_PAD: f64 = 1e-7;

impl LaneData {
    /// In a motion sweep: the most any moving body or held object moves over the whole segment
    /// (metres), from the joints' lever arms.
    pub fn sweep_reach(&self) -> f64 {
        let bodies = self.body_rates.iter().flat_map(|bundle| bundle.0).fold(0.0f32, f32::max);
        bodies.max(self.object_rates[0]).max(self.object_rates[1]) as f64 * F64_MARGIN_SCALE
    }

    /// How far the last check widened moving body `body`'s tests in lane `lane` (metres, rounded
    /// up): the most the body moves within that lane's stretch of a sweep, 0 outside sweeps.
    pub fn body_margin(&self, body: usize, lane: usize) -> f64 {
        widened(self.margin[body].0[lane])
    }

    /// As [`LaneData::body_margin`], for the object held by `arm`.
    pub fn object_margin(&self, arm: usize, lane: usize) -> f64 {
        widened(self.object_margin[arm].0[lane])
    }
}

fn widened(margin: f32) -> f64 {
    if margin == 0.0 {
        0.0
    } else {
        margin as f64 * F64_MARGIN_SCALE + F64_MARGIN_PAD
    }
}

/// The kernel's verdict for a block: a bit per lane.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LaneVerdict {
    pub definite: Mask,
    /// Lanes the whole f64 check must settle.
    pub suspect: Mask,
    /// Lanes left open only by the hits that [`LaneData::open_pairs`] and
    /// [`LaneData::open_primitives`] list: each settles by the f64 test of that pair or that
    /// body and primitive alone.
    pub open: Mask,
}

impl LaneModel {
    pub fn dof(&self) -> usize {
        self.layout.dof()
    }

    /// Joint `j`'s value as a lane holds it: in f32, with a continuous joint first brought into
    /// [−π, π], so that f32 keeps its precision (the kernel's margins assume |q| ≲ 30 rad) and the
    /// clearance tables, which span [−π, π] for such joints, apply.
    #[inline(always)]
    pub fn lane_value(&self, j: usize, q: f64) -> f32 {
        if self.continuous[j] {
            crate::math::wrap_to_pi(q) as f32
        } else {
            q as f32
        }
    }

    /// Joint `j` of every lane from its f64 values, as [`LaneModel::lane_value`] loads them.
    #[inline(always)]
    pub fn lane_values(&self, j: usize, values: &[f64; LANES]) -> Lanes {
        if self.continuous[j] {
            Lanes(std::array::from_fn(|l| self.lane_value(j, values[l])))
        } else {
            Lanes(values.map(|v| v as f32))
        }
    }
}
