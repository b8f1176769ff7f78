//! Collision queries for a dual-arm configuration: both arms against each other, the torso and
//! the world, with held objects.
//!
//! *Fast* mode tests the conservative sphere models against exact primitives and each other: it
//! never misses a collision, and may report one where spheres overlap but the true geometry does
//! not. Sphere hits between two links of the same arm are confirmed on the true geometry even in
//! fast mode, since neighbours across a joint face each other with their sphere-capped ends. *Exact* mode confirms each sphere hit with an exact distance query (parry) on the true
//! geometry, so it reports a collision only where the geometry is within `EXACT_MARGIN`.

use std::sync::Arc;

use nalgebra::Vector3;
use parry3d_f64::shape::SharedShape;

use super::acm::AllowedCollisions;
use super::distance_grid::{cached_grid, DistanceGridSettings};
use super::environment::Obstacle;
use super::lanes::{LaneData, LaneModel, LaneVerdict};
use super::pair_table::{body_distance, cached_pair_tables, Extent, PairTable, PairTableSettings};
use super::robot_model::{bound_of, object_spheres, Anchor, CollisionBody};
use super::shapes::{one_inside_other, parry_pose, Primitive};
use super::spheres::{cluster_spheres, Sphere};
use crate::kinematics::{forward_kinematics, ChainData};
use crate::math::Frame;
use crate::model::Robot;
use crate::vector::Lanes;
use crate::{Error, Result};

const GROUPS_PER_ARM: usize = 3;

/// Most spheres per cluster of a link's cover.
const SPHERE_CLUSTER: usize = 16;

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

/// Which checks a query runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Scope {
    /// Only the bodies of this arm (with the static robot and, if `world`, the obstacles).
    pub arm: Option<usize>,
    pub world: bool,
}

impl Scope {
    pub const ALL: Scope = Scope { arm: None, world: true };

    /// One arm against itself and the torso: what the reachability map leaves out.
    pub fn arm_self(arm: usize) -> Scope {
        Scope { arm: Some(arm), world: false }
    }
}

/// One side of a collision.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Part {
    Body(usize),
    Obstacle(usize),
    /// The object held by this arm.
    Object(usize),
}

/// An object held by a gripper: it moves with the TCP, may touch its own gripper, and
/// collides with everything else, the other arm included.
#[derive(Clone)]
pub struct AttachedObject {
    pub name: String,
    pub shape: Primitive,
    pub object_in_tcp: Frame,
    /// Spheres in the TCP frame.
    pub spheres: Vec<Sphere>,
    pub bound: Sphere,
    pub sphere_error: f64,
    pub(super) parry: (SharedShape, Frame),
}

#[derive(Clone)]
pub(super) struct MovingBody {
    pub(super) body: usize,
    pub(super) arm: usize,
    pub(super) joint: usize,
    pub(super) spheres: std::ops::Range<usize>,
    /// The spheres in clusters (see [`cluster_spheres`]): ranges of `spheres`, with bounds in the
    /// anchor frame.
    pub(super) clusters: Vec<(std::ops::Range<usize>, Sphere)>,
    pub(super) parry_parts: Vec<(SharedShape, Frame)>,
    /// The same parts with each mesh replaced by its convex hull: a hull holds its mesh, so its
    /// distance bounds the true one from below, and GJK on it costs microseconds where a mesh
    /// pair costs tens. The clearance tables are built on them.
    pub(super) hull_parts: Vec<(SharedShape, Frame)>,
    /// True geometry, placed in the anchor frame, for sphere-against-shape tests.
    pub(super) parts: Vec<(Frame, Primitive)>,
}

/// The checker: immutable once built (obstacles and held objects are set before queries, through
/// the setters, which compile them for the kernel). Its parts are read through accessors.
#[derive(Clone)]
pub struct CollisionChecker {
    pub(super) robot: Arc<Robot>,
    pub(super) bodies: Vec<CollisionBody>,
    pub(super) acm: AllowedCollisions,
    pub(super) obstacles: Vec<Obstacle>,
    /// Static robot bodies' parts as obstacles, with the body each comes from.
    pub(super) static_parts: Vec<(usize, Obstacle)>,
    pub(super) moving: Vec<MovingBody>,
    /// Sphere centres in their anchor joint frame, and radii (structure of arrays).
    pub(super) local_x: Vec<f64>,
    pub(super) local_y: Vec<f64>,
    pub(super) local_z: Vec<f64>,
    pub(super) radius: Vec<f64>,
    /// Moving body pairs that are checked (indices into `moving`).
    pub(super) self_pairs: Vec<(usize, usize)>,
    /// Clearance tables of same-arm pairs near each other, and each checked pair's table.
    pub(super) pair_tables: Arc<Vec<PairTable>>,
    pub(super) pair_table_of: Vec<Option<usize>>,
    /// Per moving body: the static parts it is checked against.
    pub(super) static_checks: Vec<Vec<usize>>,
    /// Per moving body: its group, arm × 3 + stage (shoulder, elbow, wrist and hand); pairs across
    /// the arms are culled group against group before body against body.
    pub(super) group_of: Vec<usize>,
    pub(super) attached: [Option<AttachedObject>; 2],
    /// Per joint (left arm, then right): the values a check takes (see
    /// [`CollisionChecker::check_joint_values`]).
    value_bounds: Vec<(f64, f64)>,
    /// The same robot, world and held objects, compiled for the batch kernel; rebuilt whenever
    /// obstacles or held objects change. Boxed, like the workspace's lane data: their 32-byte
    /// alignment would not survive being embedded in memory that Python allocates.
    lanes: Option<Box<LaneModel>>,
}

/// The values of joint `j` of `chain` that a check takes: within a turn of its limits for a
/// limited revolute joint, within ±1e9 for the others (continuous joints are taken modulo 2π in
/// f64, which that keeps exact to about 1e-7 rad).
fn joint_value_bounds(chain: &crate::model::ArmChain, j: usize) -> (f64, f64) {
    const FAR: f64 = 1e9;
    if chain.joints[j].prismatic || chain.joints[j].continuous {
        (-FAR, FAR)
    } else {
        (chain.lower[j] - std::f64::consts::TAU, chain.upper[j] + std::f64::consts::TAU)
    }
}

/// Workspace for one thread.
#[derive(Clone, Debug)]
pub struct CheckerData {
    chains: [ChainData; 2],
    /// The configuration of the last placement, per arm, continuous joints within [−π, π].
    q_arms: [Vec<f64>; 2],
    world_x: Vec<f64>,
    world_y: Vec<f64>,
    world_z: Vec<f64>,
    pub(super) bounds: Vec<(Vector3<f64>, f64)>,
    /// Whether a body's spheres are placed for the current query: they are placed on first use,
    /// so bodies that the bounding-sphere tests rule out never cost a transform.
    placed: Vec<bool>,
    /// World bounds of all spheres of each arm (held object included).
    arm_lower: [Vector3<f64>; 2],
    arm_upper: [Vector3<f64>; 2],
    pub(super) objects: [Vec<Sphere>; 2],
    pub(super) object_bounds: [(Vector3<f64>, f64); 2],
    /// World bounds of each body group: lower and upper corners.
    group_lower: [Vector3<f64>; 2 * GROUPS_PER_ARM],
    group_upper: [Vector3<f64>; 2 * GROUPS_PER_ARM],
    pub lanes: Box<LaneData>,
    /// Motion checks' queue of segment stretches still to certify.
    pub(super) stretches: Vec<(usize, usize)>,
    /// Scratch for the pieces of stretches that go to the front of that queue.
    pub(super) stretch_pieces: Vec<(usize, usize)>,
}

impl CollisionChecker {
    /// A checker with clearance tables of the default size (see [`PairTableSettings`]).
    pub fn new(robot: Arc<Robot>, bodies: Vec<CollisionBody>, acm: AllowedCollisions) -> Result<Self> {
        Self::with_pair_tables(robot, bodies, acm, Some(&PairTableSettings::default()))
    }

    /// A checker; `tables: None` builds no clearance tables (same-arm pairs then always go to the
    /// sphere and exact tests), as the ACM sampler does for its throwaway checker.
    pub fn with_pair_tables(robot: Arc<Robot>, bodies: Vec<CollisionBody>, acm: AllowedCollisions, tables: Option<&PairTableSettings>) -> Result<Self> {
        let mut static_parts = Vec::new();
        let mut moving = Vec::new();
        let (mut local_x, mut local_y, mut local_z, mut radius) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for (index, body) in bodies.iter().enumerate() {
            match body.anchor {
                Anchor::Static => {
                    for (k, (origin, shape)) in body.parts.iter().enumerate() {
                        let pose = body.offset.compose(origin);
                        let mut part = Obstacle::new(&format!("{}[{k}]", body.name), shape.clone(), pose)?;
                        // The torso never moves: a mesh part's distance grid is built once.
                        part.grid = cached_grid(&part, &DistanceGridSettings::default());
                        static_parts.push((index, part));
                    }
                }
                Anchor::Arm { arm, joint } => {
                    let start = radius.len();
                    // Stored cluster by cluster, so that each cluster is a range of the arrays.
                    let mut clusters = Vec::new();
                    for members in cluster_spheres(&body.spheres, SPHERE_CLUSTER) {
                        let first = radius.len();
                        for &i in &members {
                            let s = &body.spheres[i];
                            local_x.push(s.centre.x);
                            local_y.push(s.centre.y);
                            local_z.push(s.centre.z);
                            radius.push(s.radius);
                        }
                        let members: Vec<Sphere> = members.iter().map(|&i| body.spheres[i]).collect();
                        clusters.push((first..radius.len(), bound_of(&members)));
                    }
                    let mut parry_parts = Vec::new();
                    for (origin, shape) in &body.parts {
                        let (parry, convention) = shape.to_parry()?;
                        parry_parts.push((parry, body.offset.compose(origin).compose(&convention)));
                    }
                    let parts = body.parts.iter().map(|(origin, shape)| (body.offset.compose(origin), shape.clone())).collect();
                    let hull_parts = parry_parts
                        .iter()
                        .zip(&body.parts)
                        .map(|((shape, local), (_, primitive))| match primitive {
                            Primitive::Mesh(mesh) => {
                                let points: Vec<_> = mesh.vertices.iter().map(|v| parry3d_f64::math::Vector::new(v[0], v[1], v[2])).collect();
                                (SharedShape::convex_hull(&points).unwrap_or_else(|| shape.clone()), *local)
                            }
                            _ => (shape.clone(), *local),
                        })
                        .collect();
                    moving.push(MovingBody { body: index, arm, joint, spheres: start..radius.len(), clusters, parry_parts, hull_parts, parts });
                }
            }
        }
        let mut self_pairs = Vec::new();
        for a in 0..moving.len() {
            for b in a + 1..moving.len() {
                if !acm.is_disabled(&bodies[moving[a].body].name, &bodies[moving[b].body].name) {
                    self_pairs.push((a, b));
                }
            }
        }
        let static_checks = moving
            .iter()
            .map(|m| {
                static_parts.iter().enumerate().filter(|(_, (owner, _))| !acm.is_disabled(&bodies[m.body].name, &bodies[*owner].name)).map(|(i, _)| i).collect()
            })
            .collect();
        let group_of = moving
            .iter()
            .map(|m| {
                let dof = robot.arms[m.arm].chain.dof().max(1);
                m.arm * GROUPS_PER_ARM + (m.joint * GROUPS_PER_ARM / dof).min(GROUPS_PER_ARM - 1)
            })
            .collect();
        let extents: Vec<Extent> = moving
            .iter()
            .map(|m| {
                let reach = |f: &dyn Fn(usize) -> f64| m.spheres.clone().map(|i| f(i) + radius[i]).fold(0.0, f64::max);
                Extent {
                    radial: reach(&|i| local_x[i].hypot(local_y[i])),
                    full: reach(&|i| (local_x[i] * local_x[i] + local_y[i] * local_y[i] + local_z[i] * local_z[i]).sqrt()),
                }
            })
            .collect();
        let pair_tables = tables.map_or_else(|| Arc::new(Vec::new()), |settings| cached_pair_tables(&robot, &moving, &self_pairs, &extents, settings));
        let pair_table_of = self_pairs.iter().map(|&(a, b)| pair_tables.iter().position(|t| (t.a, t.b) == (a, b) || (t.a, t.b) == (b, a))).collect();
        let value_bounds = robot.arms.iter().flat_map(|arm| (0..arm.chain.dof()).map(|j| joint_value_bounds(&arm.chain, j))).collect();
        let mut checker = Self {
            value_bounds,
            lanes: None,
            pair_tables,
            pair_table_of,
            group_of,
            robot,
            bodies,
            acm,
            obstacles: Vec::new(),
            static_parts,
            moving,
            local_x,
            local_y,
            local_z,
            radius,
            self_pairs,
            static_checks,
            attached: [None, None],
        };
        checker.compile();
        Ok(checker)
    }

    pub(super) fn compile(&mut self) {
        self.lanes = Some(Box::new(LaneModel::new(self, 2 * GROUPS_PER_ARM)));
    }

    /// The batch kernel's model (compiled by every constructor and setter).
    pub fn lane_model(&self) -> &LaneModel {
        self.lanes.as_ref().expect("compiled by CollisionChecker::new")
    }

    pub fn dof(&self) -> usize {
        self.robot.arms[0].chain.dof() + self.robot.arms[1].chain.dof()
    }

    pub fn robot(&self) -> &Arc<Robot> {
        &self.robot
    }

    /// The robot's links with their collision models.
    pub fn bodies(&self) -> &[CollisionBody] {
        &self.bodies
    }

    pub fn acm(&self) -> &AllowedCollisions {
        &self.acm
    }

    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// The object held by `arm` (0 left, 1 right), if any.
    pub fn attached(&self, arm: usize) -> Option<&AttachedObject> {
        self.attached.get(arm).and_then(Option::as_ref)
    }

    pub fn sphere_count(&self) -> usize {
        self.radius.len()
    }

    pub fn self_pair_count(&self) -> usize {
        self.self_pairs.len()
    }

    /// Exact distance between moving bodies `a` and `b` (indices as in [`PairTable`]) at `q`.
    pub fn pair_distance(&self, data: &mut CheckerData, q: &[f64], a: usize, b: usize) -> f64 {
        self.place(data, q);
        let (ma, mb) = (&self.moving[a], &self.moving[b]);
        body_distance(ma, &self.link_pose(data, ma), mb, &self.link_pose(data, mb))
    }

    /// The clearance tables of near same-arm pairs.
    pub fn pair_tables(&self) -> &[PairTable] {
        &self.pair_tables
    }

    /// Replaces the world's obstacles. Mesh obstacles get distance grids
    /// ([`DistanceGridSettings::world`], built once per mesh in a process), which clear most
    /// sphere tests against them without a mesh query.
    pub fn set_obstacles(&mut self, mut obstacles: Vec<Obstacle>) {
        for obstacle in obstacles.iter_mut().filter(|o| o.grid.is_none()) {
            obstacle.grid = cached_grid(obstacle, &DistanceGridSettings::world());
        }
        self.obstacles = obstacles;
        self.compile();
    }

    /// Attaches `shape` to the gripper of `arm`, placed at `object_in_tcp` in the TCP frame.
    pub fn attach(&mut self, arm: usize, name: &str, shape: Primitive, object_in_tcp: Frame, max_error: f64) -> Result<()> {
        if arm > 1 {
            return Err(Error::invalid("arm", format!("expected 0 (left) or 1 (right), got {arm}")));
        }
        shape.validate(&format!("object '{name}'"))?;
        let (spheres, sphere_error) = object_spheres(&shape, &object_in_tcp, max_error);
        let (parry, convention) = shape.to_parry()?;
        self.attached[arm] = Some(AttachedObject {
            name: name.to_string(),
            bound: bound_of(&spheres),
            spheres,
            sphere_error,
            parry: (parry, object_in_tcp.compose(&convention)),
            shape,
            object_in_tcp,
        });
        self.compile();
        Ok(())
    }

    pub fn detach(&mut self, arm: usize) {
        if arm < 2 {
            self.attached[arm] = None;
            self.compile();
        }
    }

    pub fn data(&self) -> CheckerData {
        let n = self.radius.len();
        CheckerData {
            chains: [ChainData::new(&self.robot.arms[0].chain), ChainData::new(&self.robot.arms[1].chain)],
            q_arms: [vec![0.0; self.robot.arms[0].chain.dof()], vec![0.0; self.robot.arms[1].chain.dof()]],
            world_x: vec![0.0; n],
            world_y: vec![0.0; n],
            world_z: vec![0.0; n],
            bounds: vec![(Vector3::zeros(), 0.0); self.moving.len()],
            placed: vec![false; self.moving.len()],
            arm_lower: [Vector3::zeros(); 2],
            arm_upper: [Vector3::zeros(); 2],
            objects: [Vec::new(), Vec::new()],
            object_bounds: [(Vector3::zeros(), 0.0); 2],
            group_lower: [Vector3::zeros(); 2 * GROUPS_PER_ARM],
            group_upper: [Vector3::zeros(); 2 * GROUPS_PER_ARM],
            lanes: Box::new(self.lane_model().data()),
            stretches: Vec::new(),
            stretch_pieces: Vec::new(),
        }
    }

    /// Whether `q` collides (the caller checks `q`): the batch kernel with every lane holding
    /// `q`, and the f64 checker only where the kernel's hit needs settling. An arm at the
    /// configuration of this workspace's last free check of it (collision-free IK holds the other
    /// arm still over many checks) is neither placed nor tested against the world, the torso and
    /// itself again (see [`LaneModel::recall_clear_arms`]).
    pub fn in_collision(&self, data: &mut CheckerData, q: &[f64], mode: CheckMode) -> bool {
        let model = self.lane_model();
        for (j, (lanes, &value)) in data.lanes.q.iter_mut().zip(q).enumerate() {
            *lanes = Lanes::splat(model.lane_value(j, value));
        }
        let (left, right) = q.split_at(self.robot.arms[0].chain.dof());
        model.recall_clear_arms(&mut data.lanes, [true; 2], [left, right], mode);
        let verdict = model.check(&mut data.lanes, mode, true);
        model.release_arms(&mut data.lanes);
        let collides = verdict.definite != 0 || (verdict.suspect | verdict.pairs_open != 0 && self.settle(data, q, &verdict, 0, mode));
        if !collides {
            model.remember_clear_arms(&mut data.lanes, [true; 2], [left, right], mode);
        }
        collides
    }

    /// Settles lane `lane` of the kernel's last `verdict` for configuration `q` (that lane's):
    /// the whole f64 check for a suspect lane, the exact test of the open pairs alone otherwise.
    pub fn settle(&self, data: &mut CheckerData, q: &[f64], verdict: &LaneVerdict, lane: usize, mode: CheckMode) -> bool {
        if verdict.suspect >> lane & 1 == 1 {
            return self.first_collision(data, q, mode).is_some();
        }
        if verdict.pairs_open >> lane & 1 == 0 {
            return false;
        }
        self.place(data, q);
        let exact = mode == CheckMode::Exact;
        let world = self.obstacles.len();
        let open = std::mem::take(&mut data.lanes.suspect_primitives);
        let primitive_hit = open.iter().any(|&(body, p, lanes)| {
            let obstacle = if p < world { &self.obstacles[p] } else { &self.static_parts[p - world].1 };
            lanes >> lane & 1 == 1 && self.body_obstacle_collides(data, &self.moving[body], body, obstacle, exact)
        });
        data.lanes.suspect_primitives = open;
        if primitive_hit {
            return true;
        }
        let open = std::mem::take(&mut data.lanes.suspect_pairs);
        let hit = open.iter().any(|&(pair, lanes)| lanes >> lane & 1 == 1 && self.self_pair_collides(data, pair, exact));
        data.lanes.suspect_pairs = open;
        hit
    }

    pub fn check_configuration(&self, q: &[f64]) -> Result<()> {
        if q.len() != self.dof() {
            return Err(Error::shape("q", format!("{} values (left arm then right arm)", self.dof()), q.len().to_string()));
        }
        self.check_joint_values("q", q, 0)
    }

    /// Checks joint values that a check will take: `values[i]` is joint `first + i` (left arm,
    /// then right), or, with `first` = 0, rows of `dof` values. Each must be finite, and a
    /// revolute joint with limits within a turn of them. The batch kernel holds joints in f32,
    /// exact to the cover's margins up to about 30 rad; a continuous joint is taken modulo 2π
    /// there, and a limited one more than a turn outside its limits is not a pose the arm takes
    /// (nor one the kernel could place exactly once it is thousands of turns out).
    pub fn check_joint_values(&self, field: &str, values: &[f64], first: usize) -> Result<()> {
        match self.bad_joint_value(values, first) {
            None => Ok(()),
            Some((i, problem)) => Err(Error::invalid(format!("{field}[{i}]"), problem)),
        }
    }

    /// The first of `values` that [`CollisionChecker::check_joint_values`] refuses, and why.
    pub(super) fn bad_joint_value(&self, values: &[f64], first: usize) -> Option<(usize, String)> {
        let outside = |values: &[f64], bounds: &[(f64, f64)]| values.iter().zip(bounds).position(|(v, &(lower, upper))| !(*v >= lower && *v <= upper));
        let i = if first == 0 {
            values.chunks(self.dof()).enumerate().find_map(|(row, values)| outside(values, &self.value_bounds).map(|k| row * self.dof() + k))
        } else {
            outside(values, &self.value_bounds[first..])
        }?;
        if !values[i].is_finite() {
            return Some((i, format!("must be finite, got {}", values[i])));
        }
        let joint = (first + i) % self.dof();
        let split = self.robot.arms[0].chain.dof();
        let (chain, k) = if joint < split { (&self.robot.arms[0].chain, joint) } else { (&self.robot.arms[1].chain, joint - split) };
        Some((i, format!("{} is more than a turn outside the limits [{}, {}] of joint '{}'", values[i], chain.lower[k], chain.upper[k], chain.joint_names[k])))
    }

    /// Places every sphere for configuration `q` (left joints, then right joints).
    #[inline]
    pub(super) fn place(&self, data: &mut CheckerData, q: &[f64]) {
        let split = self.robot.arms[0].chain.dof();
        forward_kinematics(&self.robot.arms[0].chain, &mut data.chains[0], &q[..split]);
        forward_kinematics(&self.robot.arms[1].chain, &mut data.chains[1], &q[split..]);
        // Continuous joints brought into [−π, π], the span of the clearance tables.
        for (arm, values) in [&q[..split], &q[split..]].into_iter().enumerate() {
            for ((slot, &value), joint) in data.q_arms[arm].iter_mut().zip(values).zip(&self.robot.arms[arm].chain.joints) {
                *slot = if joint.continuous { crate::math::wrap_to_pi(value) } else { value };
            }
        }
        data.arm_lower = [Vector3::repeat(f64::INFINITY); 2];
        data.arm_upper = [Vector3::repeat(f64::NEG_INFINITY); 2];
        data.placed.iter_mut().for_each(|p| *p = false);
        data.group_lower = [Vector3::repeat(f64::INFINITY); 2 * GROUPS_PER_ARM];
        data.group_upper = [Vector3::repeat(f64::NEG_INFINITY); 2 * GROUPS_PER_ARM];
        for ((m, bound), &group) in self.moving.iter().zip(data.bounds.iter_mut()).zip(&self.group_of) {
            let frame = &data.chains[m.arm].joint_frames[m.joint];
            let b = &self.bodies[m.body].bound;
            *bound = (frame.transform_point(&b.centre), b.radius);
            let reach = Vector3::repeat(bound.1);
            let (lower, upper) = (bound.0 - reach, bound.0 + reach);
            data.arm_lower[m.arm] = data.arm_lower[m.arm].inf(&lower);
            data.arm_upper[m.arm] = data.arm_upper[m.arm].sup(&upper);
            data.group_lower[group] = data.group_lower[group].inf(&lower);
            data.group_upper[group] = data.group_upper[group].sup(&upper);
        }
        for arm in 0..2 {
            data.objects[arm].clear();
            if let Some(object) = &self.attached[arm] {
                let tcp = data.chains[arm].tcp;
                data.objects[arm].extend(object.spheres.iter().map(|s| Sphere { centre: tcp.transform_point(&s.centre), radius: s.radius }));
                data.object_bounds[arm] = (tcp.transform_point(&object.bound.centre), object.bound.radius);
                let reach = Vector3::repeat(data.object_bounds[arm].1);
                data.arm_lower[arm] = data.arm_lower[arm].inf(&(data.object_bounds[arm].0 - reach));
                data.arm_upper[arm] = data.arm_upper[arm].sup(&(data.object_bounds[arm].0 + reach));
            }
        }
    }

    /// Places the spheres of moving body `index` (once per query).
    #[inline]
    pub(super) fn ensure_placed(&self, data: &mut CheckerData, index: usize) {
        if data.placed[index] {
            return;
        }
        data.placed[index] = true;
        let m = &self.moving[index];
        let frame = data.chains[m.arm].joint_frames[m.joint];
        let r = frame.rotation.as_slice(); // column-major
        let t = frame.translation;
        let range = m.spheres.clone();
        let (lx, ly, lz) = (&self.local_x[range.clone()], &self.local_y[range.clone()], &self.local_z[range.clone()]);
        let (wx, wy, wz) = (&mut data.world_x[range.clone()], &mut data.world_y[range.clone()], &mut data.world_z[range]);
        for k in 0..lx.len() {
            let (x, y, z) = (lx[k], ly[k], lz[k]);
            wx[k] = r[0] * x + r[3] * y + r[6] * z + t.x;
            wy[k] = r[1] * x + r[4] * y + r[7] * z + t.y;
            wz[k] = r[2] * x + r[5] * y + r[8] * z + t.z;
        }
    }

    #[inline]
    pub(super) fn sphere(&self, data: &CheckerData, i: usize) -> (Vector3<f64>, f64) {
        (Vector3::new(data.world_x[i], data.world_y[i], data.world_z[i]), self.radius[i])
    }

    pub(super) fn link_pose(&self, data: &CheckerData, m: &MovingBody) -> Frame {
        data.chains[m.arm].joint_frames[m.joint]
    }

    fn exact_body_obstacle(&self, data: &CheckerData, m: &MovingBody, obstacle: &Obstacle) -> bool {
        let anchor = self.link_pose(data, m);
        m.parry_parts.iter().any(|(shape, local)| exact_close(&anchor.compose(local), shape, &obstacle.parry_pose, &obstacle.parry))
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
            b.parry_parts.iter().any(|(sb, lb)| exact_close_poses(&pose_a, sa, &parry_pose(&pb.compose(lb)), sb))
        })
    }

    pub(super) fn object_pose(&self, data: &CheckerData, arm: usize) -> parry3d_f64::math::Pose {
        let object = self.attached[arm].as_ref().expect("attached");
        parry_pose(&data.chains[arm].tcp.compose(&object.parry.1))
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
        let error = self.bodies[m.body].sphere_error;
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
        let (ma, mb) = (&self.moving[a], &self.moving[b]);
        let (frame_a, frame_b) = (self.link_pose(data, ma), self.link_pose(data, mb));
        let near = |(c, r): (Vector3<f64>, f64), (d, s): (Vector3<f64>, f64)| (c - d).norm_squared() <= (r + s) * (r + s);
        ma.clusters.iter().any(|(spheres_a, bound_a)| {
            let cluster_a = (frame_a.transform_point(&bound_a.centre), bound_a.radius);
            // Clusters of a that miss b's bound skip b's clusters altogether.
            near(cluster_a, (cb, rb))
                && mb.clusters.iter().any(|(spheres_b, bound_b)| {
                    near(cluster_a, (frame_b.transform_point(&bound_b.centre), bound_b.radius))
                        && spheres_a.clone().any(|i| {
                            let (xi, yi, zi, ri) = (data.world_x[i], data.world_y[i], data.world_z[i], self.radius[i]);
                            spheres_b.clone().any(|j| {
                                let (dx, dy, dz, rr) = (data.world_x[j] - xi, data.world_y[j] - yi, data.world_z[j] - zi, self.radius[j] + ri);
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
        let (a, b) = self.self_pairs[pair];
        if let Some(table) = self.pair_table_of[pair] {
            let table = &self.pair_tables[table];
            if table.certifies(&data.q_arms[table.arm]) {
                return false;
            }
        }
        let confirm = exact || self.moving[a].arm == self.moving[b].arm;
        if !self.body_spheres_hit_body(data, a, b) {
            return false;
        }
        let (ma, mb) = (&self.moving[a], &self.moving[b]);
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
        let in_scope = |m: &MovingBody| scope.arm.is_none_or(|a| a == m.arm);
        let exact = mode == CheckMode::Exact;
        let near = [
            self.obstacles.iter().map(|o| o.bounds_overlap(&data.arm_lower[0], &data.arm_upper[0])).fold(0u64, |mask, hit| (mask << 1) | hit as u64),
            self.obstacles.iter().map(|o| o.bounds_overlap(&data.arm_lower[1], &data.arm_upper[1])).fold(0u64, |mask, hit| (mask << 1) | hit as u64),
        ];
        let count = self.obstacles.len();
        for (index, m) in self.moving.iter().enumerate() {
            if !in_scope(m) {
                continue;
            }
            for (o, obstacle) in self.obstacles.iter().enumerate() {
                // Bit (count − 1 − o) of the arm's mask: the obstacle overlaps the arm's bounds.
                if !scope.world || (count <= 64 && (near[m.arm] >> (count - 1 - o)) & 1 == 0) {
                    continue;
                }
                if self.body_obstacle_collides(data, m, index, obstacle, exact) {
                    return Some((Part::Body(m.body), Part::Obstacle(o)));
                }
            }
            for &s in &self.static_checks[index] {
                let (owner, part) = &self.static_parts[s];
                if self.body_obstacle_collides(data, m, index, part, exact) {
                    return Some((Part::Body(m.body), Part::Body(*owner)));
                }
            }
        }
        let arms_apart = (0..3).any(|a| data.arm_lower[0][a] > data.arm_upper[1][a] || data.arm_lower[1][a] > data.arm_upper[0][a]);
        for (pair, &(a, b)) in self.self_pairs.iter().enumerate() {
            let same_arm = self.moving[a].arm == self.moving[b].arm;
            if (arms_apart && !same_arm) || !in_scope(&self.moving[a]) || !in_scope(&self.moving[b]) {
                continue;
            }
            if !same_arm {
                let (ga, gb) = (self.group_of[a], self.group_of[b]);
                let apart = (0..3).any(|k| data.group_lower[ga][k] > data.group_upper[gb][k] || data.group_lower[gb][k] > data.group_upper[ga][k]);
                if apart {
                    continue;
                }
            }
            if self.self_pair_collides(data, pair, exact) {
                return Some((Part::Body(self.moving[a].body), Part::Body(self.moving[b].body)));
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

    fn object_collision(&self, data: &mut CheckerData, arm: usize, exact: bool) -> Option<(Part, Part)> {
        // Spheres of every body near the object, placed up front so the tests below can borrow.
        if self.attached[arm].is_some() {
            let (centre, radius) = data.object_bounds[arm];
            for index in 0..self.moving.len() {
                let (c, r) = data.bounds[index];
                if (c - centre).norm_squared() <= (r + radius) * (r + radius) {
                    self.ensure_placed(data, index);
                }
            }
        }
        let data: &CheckerData = data;
        let object = self.attached[arm].as_ref()?;
        let spheres = &data.objects[arm];
        let (bound_centre, bound_radius) = data.object_bounds[arm];
        let object_pose = || self.object_pose(data, arm);
        for (o, obstacle) in
            self.obstacles.iter().enumerate().map(|(o, ob)| (Part::Obstacle(o), ob)).chain(self.static_parts.iter().map(|(owner, ob)| (Part::Body(*owner), ob)))
        {
            if obstacle.touches_sphere(&bound_centre, bound_radius)
                && spheres.iter().any(|s| obstacle.touches_sphere(&s.centre, s.radius))
                && (!exact || exact_close_poses(&object_pose(), &object.parry.0, &obstacle.parry_pose, &obstacle.parry))
            {
                return Some((Part::Object(arm), o));
            }
        }
        for (index, m) in self.moving.iter().enumerate() {
            let body = &self.bodies[m.body];
            if m.arm == arm && body.is_gripper {
                continue;
            }
            let (c, r) = data.bounds[index];
            if (c - bound_centre).norm_squared() > (r + bound_radius).powi(2) {
                continue;
            }
            let hit = spheres.iter().any(|s| m.spheres.clone().any(|i| (self.sphere(data, i).0 - s.centre).norm() <= self.radius[i] + s.radius));
            if hit {
                let confirmed = !exact || {
                    let anchor = self.link_pose(data, m);
                    let pose = object_pose();
                    m.parry_parts.iter().any(|(shape, local)| exact_close_poses(&parry_pose(&anchor.compose(local)), shape, &pose, &object.parry.0))
                };
                if confirmed {
                    return Some((Part::Object(arm), Part::Body(m.body)));
                }
            }
        }
        // The two held objects against each other.
        if arm == 0 {
            if let Some(other) = &self.attached[1] {
                let hit = spheres.iter().any(|a| data.objects[1].iter().any(|b| (a.centre - b.centre).norm() <= a.radius + b.radius));
                if hit && (!exact || exact_close_poses(&object_pose(), &object.parry.0, &self.object_pose(data, 1), &other.parry.0)) {
                    return Some((Part::Object(0), Part::Object(1)));
                }
            }
        }
        None
    }

    /// Every colliding pair at `q` (for reports; slower than `first_collision`).
    pub fn all_collisions(&self, data: &mut CheckerData, q: &[f64], mode: CheckMode) -> Vec<(Part, Part)> {
        self.place(data, q);
        let exact = mode == CheckMode::Exact;
        let mut out = Vec::new();
        for (index, m) in self.moving.iter().enumerate() {
            for (o, obstacle) in self.obstacles.iter().enumerate() {
                if self.body_obstacle_collides(data, m, index, obstacle, exact) {
                    out.push((Part::Body(m.body), Part::Obstacle(o)));
                }
            }
            let mut owners = Vec::new();
            for &s in &self.static_checks[index] {
                let (owner, part) = &self.static_parts[s];
                if !owners.contains(owner) && self.body_obstacle_collides(data, m, index, part, exact) {
                    owners.push(*owner);
                    out.push((Part::Body(m.body), Part::Body(*owner)));
                }
            }
        }
        for (pair, &(a, b)) in self.self_pairs.iter().enumerate() {
            if self.self_pair_collides(data, pair, exact) {
                out.push((Part::Body(self.moving[a].body), Part::Body(self.moving[b].body)));
            }
        }
        for arm in 0..2 {
            if let Some(hit) = self.object_collision(data, arm, exact) {
                out.push(hit);
            }
        }
        out
    }

    pub fn part_name(&self, part: Part) -> String {
        match part {
            Part::Body(b) => self.bodies[b].name.clone(),
            Part::Obstacle(o) => self.obstacles[o].name.clone(),
            Part::Object(arm) => self.attached[arm].as_ref().map_or("object".into(), |o| o.name.clone()),
        }
    }

    /// World-frame spheres at `q`, for drawing and debugging: (body name, centre, radius).
    pub fn world_spheres(&self, data: &mut CheckerData, q: &[f64]) -> Vec<(String, Vector3<f64>, f64)> {
        self.place(data, q);
        for index in 0..self.moving.len() {
            self.ensure_placed(data, index);
        }
        let mut out = Vec::new();
        for m in &self.moving {
            for i in m.spheres.clone() {
                let (c, r) = self.sphere(data, i);
                out.push((self.bodies[m.body].name.clone(), c, r));
            }
        }
        for arm in 0..2 {
            if let Some(object) = &self.attached[arm] {
                out.extend(data.objects[arm].iter().map(|s| (object.name.clone(), s.centre, s.radius)));
            }
        }
        out
    }
}

fn exact_close(pose: &Frame, shape: &SharedShape, other_pose: &parry3d_f64::math::Pose, other: &SharedShape) -> bool {
    exact_close_poses(&parry_pose(pose), shape, other_pose, other)
}

/// The exact distance between two shapes where it is below `limit` (`limit` or more otherwise);
/// 0 for a pair parry cannot measure, so that a margin is never overstated.
/// A solid (closed) mesh holding the other shape is at distance 0 from it.
pub(super) fn bounded_distance(pa: &parry3d_f64::math::Pose, a: &SharedShape, pb: &parry3d_f64::math::Pose, b: &SharedShape, limit: f64) -> f64 {
    let d = surface_distance(pa, a, pb, b, limit);
    if d > 0.0 && one_inside_other(pa, a, pb, b) {
        0.0
    } else {
        d
    }
}

fn surface_distance(pa: &parry3d_f64::math::Pose, a: &SharedShape, pb: &parry3d_f64::math::Pose, b: &SharedShape, limit: f64) -> f64 {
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

/// Whether two shapes touch, counting a shape inside a solid (closed) mesh as touching it.
fn exact_close_poses(pa: &parry3d_f64::math::Pose, a: &SharedShape, pb: &parry3d_f64::math::Pose, b: &SharedShape) -> bool {
    surfaces_close(pa, a, pb, b) || one_inside_other(pa, a, pb, b)
}

fn surfaces_close(pa: &parry3d_f64::math::Pose, a: &SharedShape, pb: &parry3d_f64::math::Pose, b: &SharedShape) -> bool {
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
