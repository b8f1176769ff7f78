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

// Lane loops index several arrays in step on purpose: that is the form LLVM vectorises.
#![allow(clippy::needless_range_loop)]

use std::ops::Range;
use std::sync::Arc;

use super::checker::{CheckMode, CollisionChecker};
use super::distance_grid::DistanceGrid;
use super::environment::Obstacle;
use super::pair_table::{lever, Extent, PairTable};
use super::shapes::Primitive;
use crate::kinematics::{FixedTransform, LaneChain, LaneFrame};
use crate::math::Frame;
use crate::vector::{lane_indices, larger, smaller, LaneMask, Lanes, Mask, LANES};

/// Inflation of every radius and box in the kernel, in metres.
pub const LANE_MARGIN: f32 = 1e-5;

type Point = [Lanes; 3];

/// A primitive in its own frame, in f32. Meshes are replaced by their bounding box, so a hit on
/// one must be settled by the f64 checker.
#[derive(Clone, Debug)]
enum LaneShape {
    Sphere { radius: f32 },
    Box { half: [f32; 3] },
    Cylinder { radius: f32, half_length: f32 },
    Capsule { radius: f32, half_length: f32 },
}

impl LaneShape {
    /// The shape, and the offset of its frame from the primitive's (non-zero for a mesh's box).
    fn new(primitive: &Primitive) -> (LaneShape, [f64; 3]) {
        let f = |x: f64| x as f32;
        match primitive {
            Primitive::Sphere { radius } => (LaneShape::Sphere { radius: f(*radius) }, [0.0; 3]),
            Primitive::Box { half } => (LaneShape::Box { half: half.map(f) }, [0.0; 3]),
            Primitive::Cylinder { radius, half_length } => (LaneShape::Cylinder { radius: f(*radius), half_length: f(*half_length) }, [0.0; 3]),
            Primitive::Capsule { radius, half_length } => (LaneShape::Capsule { radius: f(*radius), half_length: f(*half_length) }, [0.0; 3]),
            Primitive::Mesh(_) => {
                let (lower, upper) = primitive.local_bounds();
                let centre = (lower + upper) * 0.5;
                (LaneShape::Box { half: std::array::from_fn(|i| f((upper[i] - lower[i]) * 0.5)) }, [centre.x, centre.y, centre.z])
            }
        }
    }

    /// Signed distance from `local` (in the shape's frame) to the shape, lane by lane.
    #[inline(always)]
    fn distance(&self, local: &Point) -> Lanes {
        let (px, py, pz) = (&local[0].0, &local[1].0, &local[2].0);
        let mut out = [0f32; LANES];
        match self {
            LaneShape::Sphere { radius } => {
                for (l, slot) in out.iter_mut().enumerate() {
                    *slot = px[l].mul_add(px[l], py[l].mul_add(py[l], pz[l] * pz[l])).sqrt() - radius;
                }
            }
            LaneShape::Box { half } => {
                for (l, slot) in out.iter_mut().enumerate() {
                    let (qx, qy, qz) = (px[l].abs() - half[0], py[l].abs() - half[1], pz[l].abs() - half[2]);
                    let (ox, oy, oz) = (larger(qx, 0.0), larger(qy, 0.0), larger(qz, 0.0));
                    *slot = ox.mul_add(ox, oy.mul_add(oy, oz * oz)).sqrt() + smaller(larger(larger(qx, qy), qz), 0.0);
                }
            }
            LaneShape::Cylinder { radius, half_length } => {
                for (l, slot) in out.iter_mut().enumerate() {
                    let radial = px[l].mul_add(px[l], py[l] * py[l]).sqrt() - radius;
                    let axial = pz[l].abs() - half_length;
                    let (ra, ax) = (larger(radial, 0.0), larger(axial, 0.0));
                    *slot = ra.mul_add(ra, ax * ax).sqrt() + smaller(larger(radial, axial), 0.0);
                }
            }
            LaneShape::Capsule { radius, half_length } => {
                for (l, slot) in out.iter_mut().enumerate() {
                    let dz = pz[l] - smaller(larger(pz[l], -half_length), *half_length);
                    *slot = px[l].mul_add(px[l], py[l].mul_add(py[l], dz * dz)).sqrt() - radius;
                }
            }
        }
        Lanes(out)
    }

    /// Lanes where the sphere at `local` (in the shape's frame) of radius `r` touches the shape.
    #[inline(always)]
    fn hits(&self, local: &Point, r: Lanes) -> LaneMask {
        self.distance(local).le(r)
    }
}

/// A mesh's distance grid in f32, placed in the primitive's lane frame (see
/// [`super::distance_grid`]): it proves spheres clear of the mesh.
#[derive(Clone, Debug)]
struct LaneGrid {
    origin: [f32; 3],
    inverse_spacing: f32,
    counts: [f32; 3],
    strides: [f32; 3],
    words: Vec<u32>,
    unit: f32,
    slack: f32,
}

impl LaneGrid {
    /// The grid in f32, its clearances lowered by `round_off` as well (see [`LanePrimitive::new`]).
    fn new(grid: &DistanceGrid, centre: [f64; 3], round_off: f32) -> LaneGrid {
        let f = |x: f64| x as f32;
        let [nx, ny, nz] = grid.counts;
        LaneGrid {
            origin: std::array::from_fn(|i| f(grid.origin[i] - centre[i])),
            inverse_spacing: f(1.0 / grid.spacing),
            counts: [nx as f32, ny as f32, nz as f32],
            strides: [1.0, nx as f32, (nx * ny) as f32],
            words: grid.packed(),
            unit: f(grid.unit),
            slack: f(grid.slack) + LANE_MARGIN + round_off,
        }
    }

    /// Lanes where the grid proves a sphere at `local` of radius `r` clear of the mesh.
    #[inline(always)]
    fn clears(&self, local: &Point, r: Lanes) -> LaneMask {
        // The node index is built in f32 (exact below 2^24 nodes) and converted once.
        let mut position = [0f32; LANES];
        let mut inside = [true; LANES];
        for axis in 0..3 {
            let (origin, count, stride) = (self.origin[axis], self.counts[axis], self.strides[axis]);
            for l in 0..LANES {
                let node = ((local[axis].0[l] - origin) * self.inverse_spacing).round_ties_even();
                inside[l] &= (node >= 0.0) & (node < count);
                let node = if node < 0.0 { 0.0 } else { node };
                let node = if node > count - 1.0 { count - 1.0 } else { node };
                position[l] = node.mul_add(stride, position[l]);
            }
        }
        let last = self.words.len() - 1;
        let indices = lane_indices(position);
        let mut out = [0u32; LANES];
        for l in 0..LANES {
            let index = indices[l];
            let byte = (self.words[((index >> 2) as usize).min(last)] >> ((index & 3) * 8)) & 0xff;
            out[l] = if inside[l] & ((byte as f32).mul_add(self.unit, -self.slack) > r.0[l]) { u32::MAX } else { 0 };
        }
        LaneMask::from_flags(out)
    }
}

/// An obstacle or a torso part in f32: the world-to-local transform, the shape, and world bounds.
#[derive(Clone, Debug)]
struct LanePrimitive {
    /// Rows of the world-to-local rotation, and its translation.
    rows: [[f32; 3]; 3],
    shift: [f32; 3],
    shape: LaneShape,
    lower: [f32; 3],
    upper: [f32; 3],
    /// Only bounded here (a mesh, by its box): the f64 test of the body against it settles any hit.
    confirm: bool,
    /// A mesh's distance grid, which clears most box hits.
    grid: Option<LaneGrid>,
    /// How much deeper a sphere must sink than its body's cover error to prove a contact: the
    /// f32 round-off at this primitive's scale (see [`LanePrimitive::new`]).
    deep_slack: f32,
}

impl LanePrimitive {
    /// The obstacle in f32, for a robot whose points stay within `reach` of the world origin.
    ///
    /// [`LANE_MARGIN`] covers the f32 round-off of the robot's chain, but a point's coordinates in
    /// the primitive's frame, and its distance to the shape, round in proportion to their size:
    /// at a 100 m floor that is already the margin, and a box kilometres across would clear
    /// spheres that touch it. So the shape is grown by a few ulps of that size (a few µm for a
    /// table, 2 mm for a floor 1 km wide), which moves its surface out by at least as much.
    fn new(obstacle: &Obstacle, reach: f64) -> LanePrimitive {
        let (shape, centre) = LaneShape::new(&obstacle.shape);
        let inverse = &obstacle.inverse;
        let f = |x: f64| x as f32;
        let shift: [f64; 3] = std::array::from_fn(|i| inverse.translation[i] - centre[i]);
        let (lower, upper) = obstacle.shape.local_bounds();
        let size = shift.iter().map(|s| s.abs()).sum::<f64>() + (upper - lower).norm() + 3.0 * reach;
        let slack = 8.0 * f32::EPSILON * f(size);
        let shape = match shape {
            LaneShape::Sphere { radius } => LaneShape::Sphere { radius: radius + slack },
            LaneShape::Box { half } => LaneShape::Box { half: half.map(|h| h + slack) },
            LaneShape::Cylinder { radius, half_length } => LaneShape::Cylinder { radius: radius + slack, half_length: half_length + slack },
            LaneShape::Capsule { radius, half_length } => LaneShape::Capsule { radius: radius + slack, half_length },
        };
        LanePrimitive {
            rows: std::array::from_fn(|i| std::array::from_fn(|k| f(inverse.rotation[(i, k)]))),
            shift: shift.map(f),
            shape,
            lower: std::array::from_fn(|i| f(obstacle.lower[i]) - LANE_MARGIN - slack),
            upper: std::array::from_fn(|i| f(obstacle.upper[i]) + LANE_MARGIN + slack),
            confirm: matches!(obstacle.shape, Primitive::Mesh(_)),
            grid: obstacle.grid.as_ref().map(|grid| LaneGrid::new(grid, centre, slack)),
            // Growing the shape by s moves a distance by s to s·√3, and round-off by s more.
            deep_slack: 3.0 * slack,
        }
    }

    /// `p` in the primitive's frame.
    #[inline(always)]
    fn local(&self, p: &Point) -> Point {
        let mut local = [Lanes::ZERO; 3];
        for (i, out) in local.iter_mut().enumerate() {
            let (row, shift) = (&self.rows[i], self.shift[i]);
            for l in 0..LANES {
                out.0[l] = row[0].mul_add(p[0].0[l], row[1].mul_add(p[1].0[l], row[2].mul_add(p[2].0[l], shift)));
            }
        }
        local
    }

    /// Lanes where the sphere (world centre `p`, radius `r` already inflated) may touch the
    /// primitive: touches the shape, or a mesh's box where its grid cannot clear it.
    #[inline(always)]
    fn hits(&self, p: &Point, r: Lanes) -> LaneMask {
        let local = self.local(p);
        self.shape_hits(&local, self.shape.distance(&local), r)
    }

    #[inline(always)]
    fn shape_hits(&self, local: &Point, distance: Lanes, r: Lanes) -> LaneMask {
        let hits = distance.le(r);
        match &self.grid {
            Some(grid) if hits.any() => hits & !grid.clears(local, r),
            _ => hits,
        }
    }
}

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

#[derive(Clone, Debug)]
struct LaneObject {
    bound: [f32; 3],
    radius: f32,
    levers: Vec<f32>,
}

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

/// The checker's robot, obstacles and pairs, compiled for the kernel.
#[derive(Clone, Debug)]
pub struct LaneModel {
    chains: [LaneChain; 2],
    split: usize,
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
    objects: [Option<LaneObject>; 2],
    /// Per joint (left arm, then right), per body: how far any point of the body's bounding
    /// sphere moves per radian (or metre) of that joint (zero for the other arm's bodies), for
    /// motion sweeps. By joint, with the bodies in bundles of `LANES`, so that a sweep's rates
    /// take a few vector FMAs per joint.
    joint_levers: Vec<Vec<Lanes>>,
    /// Per joint (left arm, then right): continuous, so loaded modulo 2π.
    continuous: Vec<bool>,
    /// Per group, its arm.
    group_arm: Vec<usize>,
    /// Unique to this compilation (robot, world and held objects), so that what a workspace
    /// remembers of an earlier check is never applied to another world.
    generation: u64,
}

/// Source of [`LaneModel::generation`].
static GENERATIONS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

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
    /// In a motion sweep (between [`LaneModel::begin_sweep`] and [`LaneModel::end_sweep`]), lane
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
    /// Per arm, set for the checks of a motion sweep or a single check that hold the arm at one
    /// configuration: its frames, bounds and boxes are still those of the last check (so it is not
    /// placed again), and its tests against the world, the torso and itself are known to pass (so
    /// they are skipped). Its pairs with the other arm and its held object are always tested.
    keep_placed: [bool; 2],
    skip_own: [bool; 2],
    /// Per arm, the last configuration a check proved free of all but the other arm, and whether
    /// the arm's frames, bounds and boxes are still placed at it (no check has moved it since).
    arm_clear: [Option<ArmClear>; 2],
    placed_clear: [bool; 2],
    /// After a check: pairs (indices into the checker's pairs) that some lanes must settle with
    /// that pair's exact test alone.
    pub suspect_pairs: Vec<(usize, Mask)>,
    /// After a check: (moving body, primitive) hits that some lanes must settle exactly; primitives
    /// are the obstacles, then the torso's parts.
    pub suspect_primitives: Vec<(usize, usize, Mask)>,
}

/// The kernel's verdict for a block: a bit per lane.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LaneVerdict {
    pub definite: Mask,
    /// Lanes the whole f64 check must settle.
    pub suspect: Mask,
    /// Lanes that only `LaneData::suspect_pairs` and `suspect_primitives` leave open.
    pub pairs_open: Mask,
}

impl LaneModel {
    pub(super) fn new(checker: &CollisionChecker, groups: usize) -> LaneModel {
        let robot = &checker.robot;
        let chains = [LaneChain::new(&robot.arms[0].chain), LaneChain::new(&robot.arms[1].chain)];
        let f = |x: f64| x as f32;
        let (mut cluster_local, mut cluster_radius, mut cluster_spheres) = (Vec::new(), Vec::new(), Vec::new());
        let mut body_levers = Vec::new();
        let bodies: Vec<LaneBody> = checker
            .moving
            .iter()
            .zip(&checker.group_of)
            .map(|(m, &group)| {
                let first_cluster = cluster_local.len();
                for (spheres, bound) in &m.clusters {
                    cluster_local.push(std::array::from_fn(|i| f(bound.centre[i])));
                    cluster_radius.push(f(bound.radius) + LANE_MARGIN);
                    cluster_spheres.push(spheres.clone());
                }
                let body = &checker.bodies[m.body];
                let parts = m
                    .parts
                    .iter()
                    .map(|(offset, primitive)| {
                        let (shape, centre) = LaneShape::new(primitive);
                        LanePart { offset: FixedTransform::new(&offset.compose(&Frame::from_translation(centre))), shape }
                    })
                    .collect();
                let chain = &robot.arms[m.arm].chain;
                let centre = body.bound.centre;
                let extent = Extent { radial: centre.x.hypot(centre.y) + body.bound.radius, full: centre.norm() + body.bound.radius };
                let levers: Vec<f32> = (0..chain.dof()).map(|k| if k <= m.joint { f(lever(chain, k, m.joint, extent)) } else { 0.0 }).collect();
                body_levers.push((m.arm, levers));
                LaneBody {
                    arm: m.arm,
                    joint: m.joint,
                    group,
                    is_gripper: body.is_gripper,
                    bound: std::array::from_fn(|i| f(body.bound.centre[i])),
                    bound_radius: f(body.bound.radius) + LANE_MARGIN,
                    deep: f(body.sphere_error) + 3.0 * LANE_MARGIN,
                    clusters: first_cluster..cluster_local.len(),
                    parts,
                }
            })
            .collect();
        let sphere_local = (0..checker.radius.len()).map(|i| [f(checker.local_x[i]), f(checker.local_y[i]), f(checker.local_z[i])]).collect();
        let sphere_radius = checker.radius.iter().map(|&r| f(r) + LANE_MARGIN).collect();
        // How far any point of the robot or a held object can be from the world origin.
        let reach = robot
            .arms
            .iter()
            .enumerate()
            .map(|(arm, a)| {
                let links: f64 = a.chain.joints.iter().map(|j| j.pre.translation.norm()).sum();
                let bodies = checker
                    .moving
                    .iter()
                    .filter(|m| m.arm == arm)
                    .map(|m| checker.bodies[m.body].bound.centre.norm() + checker.bodies[m.body].bound.radius)
                    .fold(0.0, f64::max);
                let object = checker.attached[arm].as_ref().map_or(0.0, |o| a.chain.tcp_offset.translation.norm() + o.bound.centre.norm() + o.bound.radius);
                a.chain.base_pose.translation.norm() + links + bodies.max(object)
            })
            .fold(0.0, f64::max);
        // World obstacles first, then the torso's parts.
        let mut primitives: Vec<LanePrimitive> = checker.obstacles.iter().map(|o| LanePrimitive::new(o, reach)).collect();
        primitives.extend(checker.static_parts.iter().map(|(_, part)| LanePrimitive::new(part, reach)));
        let world = checker.obstacles.len();
        let mut group_primitive_bodies = vec![Vec::new(); groups * primitives.len()];
        for (index, body) in bodies.iter().enumerate() {
            for p in 0..world {
                group_primitive_bodies[body.group * primitives.len() + p].push(index);
            }
            for &s in &checker.static_checks[index] {
                group_primitive_bodies[body.group * primitives.len() + world + s].push(index);
            }
        }
        let mut group_pairs: Vec<GroupPairs> = Vec::new();
        for (pair, &(a, b)) in checker.self_pairs.iter().enumerate() {
            let key = (bodies[a].group.min(bodies[b].group), bodies[a].group.max(bodies[b].group));
            let kind = match checker.pair_table_of[pair] {
                Some(table) => PairKind::Table(table),
                None if bodies[a].arm == bodies[b].arm => PairKind::SameArm,
                None => PairKind::Cross,
            };
            match group_pairs.iter_mut().find(|g| g.groups == key) {
                Some(g) => g.pairs.push((a, b, pair, kind)),
                None => group_pairs.push(GroupPairs { groups: key, pairs: vec![(a, b, pair, kind)] }),
            }
        }
        let objects = std::array::from_fn(|arm| {
            checker.attached[arm].as_ref().map(|object| {
                let chain = &robot.arms[arm].chain;
                let last = chain.dof() - 1;
                // The bound's centre in the last joint's frame, where the levers are measured.
                let centre = chain.tcp_offset.transform_point(&object.bound.centre);
                let extent = Extent { radial: centre.x.hypot(centre.y) + object.bound.radius, full: centre.norm() + object.bound.radius };
                LaneObject {
                    bound: std::array::from_fn(|i| f(object.bound.centre[i])),
                    radius: f(object.bound.radius) + LANE_MARGIN,
                    levers: (0..chain.dof()).map(|k| f(lever(chain, k, last, extent))).collect(),
                }
            })
        });
        let split = robot.arms[0].chain.dof();
        let joint_levers = (0..split + robot.arms[1].chain.dof())
            .map(|j| {
                let (arm, k) = if j < split { (0, j) } else { (1, j - split) };
                let levers: Vec<f32> = body_levers.iter().map(|(body_arm, levers)| if *body_arm == arm { levers[k] } else { 0.0 }).collect();
                levers.chunks(LANES).map(|chunk| Lanes(std::array::from_fn(|l| chunk.get(l).copied().unwrap_or(0.0)))).collect()
            })
            .collect();
        let group_members: Vec<Vec<usize>> = (0..groups).map(|g| (0..bodies.len()).filter(|&b| bodies[b].group == g).collect()).collect();
        let group_arm = group_members.iter().map(|members| members.first().map_or(0, |&b| bodies[b].arm)).collect();
        LaneModel {
            group_members,
            joint_levers,
            split,
            chains,
            bodies,
            sphere_local,
            sphere_radius,
            cluster_local,
            cluster_radius,
            cluster_spheres,
            groups,
            primitives,
            group_primitive_bodies,
            group_pairs,
            pair_tables: checker.pair_tables.clone(),
            objects,
            continuous: robot.arms.iter().flat_map(|arm| arm.chain.joints.iter().map(|j| j.continuous)).collect(),
            group_arm,
            generation: GENERATIONS.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
        }
    }

    pub fn data(&self) -> LaneData {
        let point = [Lanes::ZERO; 3];
        LaneData {
            q: vec![Lanes::ZERO; self.dof()],
            frames: [vec![LaneFrame::ZERO; self.chains[0].dof()], vec![LaneFrame::ZERO; self.chains[1].dof()]],
            bound_centre: vec![point; self.bodies.len()],
            group_lower: vec![point; self.groups],
            group_upper: vec![point; self.groups],
            world: vec![point; self.sphere_radius.len()],
            placed: vec![false; self.bodies.len()],
            cluster_world: vec![point; self.cluster_local.len()],
            cluster_placed: vec![false; self.cluster_local.len()],
            object_centre: [point; 2],
            half_width: Lanes::ZERO,
            sweeping: false,
            sweep_rates: vec![0.0; self.dof()],
            body_rates: vec![Lanes::ZERO; self.bodies.len().div_ceil(LANES)],
            object_rates: [0.0; 2],
            margin: vec![Lanes::ZERO; self.bodies.len()],
            object_margin: [Lanes::ZERO; 2],
            keep_placed: [false; 2],
            skip_own: [false; 2],
            arm_clear: [None, None],
            placed_clear: [false; 2],
            suspect_pairs: Vec::new(),
            suspect_primitives: Vec::new(),
        }
    }

    pub fn dof(&self) -> usize {
        self.split + self.chains[1].dof()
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

    /// Starts a sweep of the segment from `start` to `end`: until [`LaneModel::end_sweep`], each
    /// check widens every test by the most the bodies move within `data.half_width` of the lanes'
    /// configurations, so that a free lane proves that whole stretch of the segment free.
    pub fn begin_sweep(&self, data: &mut LaneData, start: &[f64], end: &[f64]) {
        for ((rate, a), b) in data.sweep_rates.iter_mut().zip(start).zip(end) {
            // Rounded up, so that f32 never shrinks the motion.
            *rate = ((b - a).abs() * (1.0 + 1e-6)) as f32;
        }
        data.body_rates.iter_mut().for_each(|rate| *rate = Lanes::ZERO);
        for (levers, &rate) in self.joint_levers.iter().zip(&data.sweep_rates) {
            for (body_rate, lever) in data.body_rates.iter_mut().zip(levers) {
                *body_rate = lever.mul_add(Lanes::splat(rate), *body_rate);
            }
        }
        let offset = |arm: usize| if arm == 0 { 0 } else { self.split };
        for arm in 0..2 {
            let rates = &data.sweep_rates[offset(arm)..];
            data.object_rates[arm] = self.objects[arm].as_ref().map_or(0.0, |object| object.levers.iter().zip(rates).map(|(lever, rate)| lever * rate).sum());
        }
        data.sweeping = true;
    }

    /// For the next checks, of arms that hold one configuration in every lane (`still[arm]`, its
    /// joints at `q_arms[arm]`: a motion sweep's arm that does not move, or a single check's):
    /// skips their own tests (world, torso, themselves) where an earlier check in this workspace
    /// proved that configuration free of them, in this model and `mode`, and their placement too
    /// where no check has moved them since. [`LaneModel::release_arms`] or
    /// [`LaneModel::end_sweep`] ends it.
    pub fn recall_clear_arms(&self, data: &mut LaneData, still: [bool; 2], q_arms: [&[f64]; 2], mode: CheckMode) {
        for arm in 0..2 {
            data.skip_own[arm] = still[arm]
                && data.arm_clear[arm]
                    .as_ref()
                    .is_some_and(|clear| clear.generation == self.generation && clear.exact == (mode == CheckMode::Exact) && clear.q == q_arms[arm]);
            data.keep_placed[arm] = data.skip_own[arm] && data.placed_clear[arm];
        }
    }

    /// After a sweep's first check: arms that do not move keep their placement for the rest.
    pub fn keep_arms_placed(&self, data: &mut LaneData, still: [bool; 2]) {
        data.keep_placed = still;
    }

    /// Ends [`LaneModel::recall_clear_arms`] and [`LaneModel::keep_arms_placed`]: every arm is
    /// placed and tested again.
    pub fn release_arms(&self, data: &mut LaneData) {
        data.keep_placed = [false; 2];
        data.skip_own = [false; 2];
    }

    /// After checks found free configurations that hold `still` arms at `q_arms` in every lane
    /// (placed there by the last check): remembers each such arm as free of all but the other arm
    /// at its configuration.
    pub fn remember_clear_arms(&self, data: &mut LaneData, still: [bool; 2], q_arms: [&[f64]; 2], mode: CheckMode) {
        for arm in (0..2).filter(|&arm| still[arm]) {
            let clear = data.arm_clear[arm].get_or_insert_with(|| ArmClear { generation: 0, exact: false, q: Vec::new() });
            clear.generation = self.generation;
            clear.exact = mode == CheckMode::Exact;
            clear.q.clear();
            clear.q.extend_from_slice(q_arms[arm]);
            // The last check placed the arm there, or kept it there.
            data.placed_clear[arm] = true;
        }
    }

    /// Ends a sweep: checks are of the lanes' configurations alone again.
    pub fn end_sweep(&self, data: &mut LaneData) {
        data.sweeping = false;
        self.release_arms(data);
        data.half_width = Lanes::ZERO;
        data.margin.iter_mut().for_each(|m| *m = Lanes::ZERO);
        data.object_margin = [Lanes::ZERO; 2];
    }

    /// Checks the configurations in `data.q`. With `stop_at_first`, returns as soon as one lane
    /// is definitely in collision (the other lanes' verdicts are then incomplete).
    pub fn check(&self, data: &mut LaneData, mode: CheckMode, stop_at_first: bool) -> LaneVerdict {
        let (left, right) = data.q.split_at(self.split);
        if !data.keep_placed[0] {
            self.chains[0].forward_kinematics(left, &mut data.frames[0]);
            data.placed_clear[0] = false;
        }
        if !data.keep_placed[1] {
            self.chains[1].forward_kinematics(right, &mut data.frames[1]);
            data.placed_clear[1] = false;
        }
        if data.sweeping {
            for (margin, rate) in data.margin.iter_mut().zip(data.body_rates.iter().flat_map(|bundle| bundle.0)) {
                *margin = data.half_width * Lanes::splat(rate);
            }
            for arm in 0..2 {
                data.object_margin[arm] = data.half_width * Lanes::splat(data.object_rates[arm]);
            }
        }
        self.place_bounds(data);
        data.suspect_pairs.clear();
        data.suspect_primitives.clear();
        let exact = mode == CheckMode::Exact;
        let (mut definite, mut suspect) = (LaneMask::NONE, LaneMask::NONE);
        let count = self.primitives.len();
        'checks: {
            for group in 0..self.groups {
                if data.skip_own[self.group_arm[group]] {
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
                            data.suspect_primitives.push((b, p, open.bits()));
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
                if self.group_arm[ga] == self.group_arm[gb] && data.skip_own[self.group_arm[ga]] {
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
                            let range = if table.arm == 0 { 0..self.split } else { self.split..self.dof() };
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
                        data.suspect_pairs.push((pair, hits.bits()));
                    }
                }
            }
            for arm in 0..2 {
                if let Some(object) = &self.objects[arm] {
                    suspect |= self.object_near(data, arm, object);
                }
            }
        }
        data.placed.iter_mut().for_each(|p| *p = false);
        data.cluster_placed.iter_mut().for_each(|p| *p = false);
        let (definite, suspect) = (definite.bits(), (suspect & !definite).bits());
        let pairs_open = data
            .suspect_pairs
            .iter()
            .map(|(_, lanes)| lanes)
            .chain(data.suspect_primitives.iter().map(|(_, _, lanes)| lanes))
            .fold(0, |mask, lanes| mask | lanes)
            & !definite
            & !suspect;
        LaneVerdict { definite, suspect, pairs_open }
    }

    /// Links' bounding spheres and the groups' boxes, from the joint frames.
    fn place_bounds(&self, data: &mut LaneData) {
        // A group's box is accumulated in registers and stored once.
        for (group, members) in self.group_members.iter().enumerate() {
            if data.keep_placed[self.group_arm[group]] {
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
            if let Some(object) = &self.objects[arm] {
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
    fn object_near(&self, data: &LaneData, arm: usize, object: &LaneObject) -> LaneMask {
        let centre = &data.object_centre[arm];
        let radius = Lanes::splat(object.radius) + data.object_margin[arm];
        let mut near = LaneMask::NONE;
        for primitive in &self.primitives {
            near |= primitive.hits(centre, radius);
        }
        for (b, body) in self.bodies.iter().enumerate() {
            if !(body.arm == arm && body.is_gripper) {
                near |= spheres_overlap(centre, &data.bound_centre[b], radius + Lanes::splat(body.bound_radius) + data.margin[b]);
            }
        }
        if let Some(other) = &self.objects[1 - arm] {
            near |= spheres_overlap(centre, &data.object_centre[1 - arm], radius + Lanes::splat(other.radius) + data.object_margin[1 - arm]);
        }
        near
    }
}

/// `p` in the frame `frame`: Rᵀ (p − t), lane by lane.
#[inline(always)]
fn to_local(frame: &LaneFrame, p: &Point) -> Point {
    let mut local = [Lanes::ZERO; 3];
    for (i, out) in local.iter_mut().enumerate() {
        let axis = &frame.axes[i];
        for l in 0..LANES {
            let (dx, dy, dz) = (p[0].0[l] - frame.t[0].0[l], p[1].0[l] - frame.t[1].0[l], p[2].0[l] - frame.t[2].0[l]);
            out.0[l] = axis[0].0[l].mul_add(dx, axis[1].0[l].mul_add(dy, axis[2].0[l] * dz));
        }
    }
    local
}

/// Lanes where spheres centred at `a` and `b` touch, `reach` being the sum of their radii.
#[inline(always)]
fn spheres_overlap(a: &Point, b: &Point, reach: Lanes) -> LaneMask {
    let mut out = [0u32; LANES];
    for (l, slot) in out.iter_mut().enumerate() {
        let (dx, dy, dz) = (a[0].0[l] - b[0].0[l], a[1].0[l] - b[1].0[l], a[2].0[l] - b[2].0[l]);
        *slot = if dx.mul_add(dx, dy.mul_add(dy, dz * dz)) <= reach.0[l] * reach.0[l] { u32::MAX } else { 0 };
    }
    LaneMask::from_flags(out)
}

/// Lanes where the lane box [lower, upper] overlaps the fixed box [p_lower, p_upper].
#[inline(always)]
fn boxes_overlap(lower: &Point, upper: &Point, p_lower: &[f32; 3], p_upper: &[f32; 3]) -> LaneMask {
    let mut out = [0u32; LANES];
    for (l, slot) in out.iter_mut().enumerate() {
        // Bitwise, not short-circuit, so that the loop stays one vector compare per axis.
        let inside = (lower[0].0[l] <= p_upper[0])
            & (lower[1].0[l] <= p_upper[1])
            & (lower[2].0[l] <= p_upper[2])
            & (upper[0].0[l] >= p_lower[0])
            & (upper[1].0[l] >= p_lower[1])
            & (upper[2].0[l] >= p_lower[2]);
        *slot = if inside { u32::MAX } else { 0 };
    }
    LaneMask::from_flags(out)
}

#[inline(always)]
fn lane_boxes_overlap(lower_a: &Point, upper_a: &Point, lower_b: &Point, upper_b: &Point) -> LaneMask {
    let mut out = [0u32; LANES];
    for (l, slot) in out.iter_mut().enumerate() {
        let overlap = |i: usize| (lower_a[i].0[l] <= upper_b[i].0[l]) & (lower_b[i].0[l] <= upper_a[i].0[l]);
        *slot = if overlap(0) & overlap(1) & overlap(2) { u32::MAX } else { 0 };
    }
    LaneMask::from_flags(out)
}
