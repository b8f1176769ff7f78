//! The collision scene: everything the checks read that does not change during a plan. The
//! robot's bodies (static ones as exact primitives, moving ones as sphere covers and true
//! shapes), the allowed-collision matrix, the pairs it keeps, the clearance tables, the distance
//! grids and the world's obstacles. Immutable once built and shared (`Arc`) by every checker
//! built on it: what does change (held objects) lives in layers above (docs/collision.md).

use std::sync::Arc;

use super::acm::AllowedCollisions;
use super::bodies::{MovingBody, SphereArrays};
use super::distance_grid::DistanceGridSettings;
use super::environment::Obstacle;
use super::pair_table::{cached_pair_tables, PairTable, PairTableSettings};
use super::robot_model::{Anchor, CollisionBody};
use crate::model::{ArmChain, ArmId, DualLayout, Robot};
use crate::{Error, Result};

/// Body groups per arm (shoulder, elbow, wrist and hand): pairs across the arms are culled group
/// against group before body against body.
pub const GROUPS_PER_ARM: usize = 3;

#[derive(Clone)]
pub struct CollisionScene {
    robot: Arc<Robot>,
    layout: DualLayout,
    bodies: Vec<CollisionBody>,
    acm: AllowedCollisions,
    obstacles: Vec<Obstacle>,
    /// Static robot bodies' parts as obstacles, with the body each comes from.
    static_parts: Vec<(usize, Obstacle)>,
    moving: Vec<MovingBody>,
    spheres: SphereArrays,
    /// Moving body pairs that are checked (indices into `moving`).
    self_pairs: Vec<(usize, usize)>,
    /// Clearance tables of same-arm pairs near each other, and each checked pair's table.
    pair_tables: Arc<Vec<PairTable>>,
    pair_table_of: Vec<Option<usize>>,
    /// Per moving body: the static parts it is checked against.
    static_checks: Vec<Vec<usize>>,
    /// Per moving body: the world obstacles it is checked against (all but those its gripper may
    /// touch).
    obstacle_checks: Vec<Vec<usize>>,
    /// Per moving body: its group, arm × [`GROUPS_PER_ARM`] + stage.
    group_of: Vec<usize>,
    /// Per joint (left arm, then right): the values a check takes (see
    /// [`CollisionScene::check_joint_values`]).
    value_bounds: Vec<(f64, f64)>,
}

/// The values of joint `j` of `chain` that a check takes: within a turn of its limits for a
/// limited revolute joint, within ±1e9 for the others (continuous joints are taken modulo 2π in
/// f64, which that keeps exact to about 1e-7 rad).
fn joint_value_bounds(chain: &ArmChain, j: usize) -> (f64, f64) {
    const FAR: f64 = 1e9;
    if chain.joints[j].prismatic || chain.joints[j].continuous {
        (-FAR, FAR)
    } else {
        (chain.lower[j] - std::f64::consts::TAU, chain.upper[j] + std::f64::consts::TAU)
    }
}

impl CollisionScene {
    /// A scene without obstacles, with clearance tables of the default size (see
    /// [`PairTableSettings`]).
    pub fn new(robot: Arc<Robot>, bodies: Vec<CollisionBody>, acm: AllowedCollisions) -> Result<Self> {
        Self::with_pair_tables(robot, bodies, acm, Some(&PairTableSettings::default()))
    }

    /// A scene without obstacles; `tables: None` builds no clearance tables (same-arm pairs then
    /// always go to the sphere and exact tests), as the ACM sampler does for its throwaway one.
    pub fn with_pair_tables(robot: Arc<Robot>, bodies: Vec<CollisionBody>, acm: AllowedCollisions, tables: Option<&PairTableSettings>) -> Result<Self> {
        let mut static_parts = Vec::new();
        let mut moving = Vec::new();
        let mut spheres = SphereArrays::default();
        for (index, body) in bodies.iter().enumerate() {
            match body.anchor {
                Anchor::Static => {
                    for (k, (origin, shape)) in body.parts.iter().enumerate() {
                        let pose = body.offset.compose(origin);
                        // The torso never moves: a mesh part's distance grid is built once.
                        let part = Obstacle::new(&format!("{}[{k}]", body.name), shape.clone(), pose)?.with_grid(&DistanceGridSettings::default());
                        static_parts.push((index, part));
                    }
                }
                Anchor::Arm { arm, joint } => moving.push(MovingBody::new(index, body, arm.index(), joint, &mut spheres)?),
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
        let extents: Vec<_> = moving.iter().map(|m| spheres.extent(m.spheres.clone())).collect();
        let pair_tables = tables.map_or_else(|| Arc::new(Vec::new()), |settings| cached_pair_tables(&robot, &moving, &self_pairs, &extents, settings));
        let pair_table_of = self_pairs.iter().map(|&(a, b)| pair_tables.iter().position(|t| (t.a, t.b) == (a, b) || (t.a, t.b) == (b, a))).collect();
        let value_bounds = robot.arms.iter().flat_map(|arm| (0..arm.chain.dof()).map(|j| joint_value_bounds(&arm.chain, j))).collect();
        Ok(Self {
            layout: robot.layout(),
            value_bounds,
            pair_tables,
            pair_table_of,
            group_of,
            robot,
            bodies,
            acm,
            obstacles: Vec::new(),
            obstacle_checks: vec![Vec::new(); moving.len()],
            static_parts,
            moving,
            spheres,
            self_pairs,
            static_checks,
        })
    }

    /// The same scene with the world's obstacles replaced. Mesh obstacles get distance grids
    /// ([`DistanceGridSettings::world`], built once per mesh in a process), which clear most
    /// sphere tests against them without a mesh query.
    pub fn with_obstacles(&self, obstacles: Vec<Obstacle>) -> CollisionScene {
        let obstacles: Vec<Obstacle> = obstacles.into_iter().map(|o| if o.grid.is_none() { o.with_grid(&DistanceGridSettings::world()) } else { o }).collect();
        let obstacle_checks = self
            .moving
            .iter()
            .map(|m| {
                let gripper = self.bodies[m.body].is_gripper.then_some(ArmId::BOTH[m.arm]);
                (0..obstacles.len()).filter(|&o| gripper.is_none() || obstacles[o].touchable_by != gripper).collect()
            })
            .collect();
        CollisionScene { obstacles, obstacle_checks, ..self.clone() }
    }

    /// The same robot narrowed to `arm` against itself and the torso (what
    /// [`super::Scope::arm_self`] checks): no obstacles, and only that arm's pairs and torso parts.
    pub fn narrowed_to_arm_self(&self, arm: ArmId) -> CollisionScene {
        let in_scope = |m: &MovingBody| m.arm == arm.index();
        let kept: Vec<bool> = self.self_pairs.iter().map(|&(a, b)| in_scope(&self.moving[a]) && in_scope(&self.moving[b])).collect();
        let mut narrowed = CollisionScene { obstacles: Vec::new(), obstacle_checks: vec![Vec::new(); self.moving.len()], ..self.clone() };
        narrowed.self_pairs = self.self_pairs.iter().zip(&kept).filter(|(_, &keep)| keep).map(|(&pair, _)| pair).collect();
        narrowed.pair_table_of = self.pair_table_of.iter().zip(&kept).filter(|(_, &keep)| keep).map(|(&table, _)| table).collect();
        for (checks, m) in narrowed.static_checks.iter_mut().zip(&self.moving) {
            if !in_scope(m) {
                checks.clear();
            }
        }
        narrowed
    }

    pub fn robot(&self) -> &Arc<Robot> {
        &self.robot
    }

    /// Where each arm's joints sit in a configuration.
    pub fn layout(&self) -> DualLayout {
        self.layout
    }

    pub fn dof(&self) -> usize {
        self.layout.dof()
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

    /// The static robot bodies' parts, as obstacles, with the body each belongs to.
    pub fn static_parts(&self) -> &[(usize, Obstacle)] {
        &self.static_parts
    }

    /// The bodies that arm joints move.
    pub fn moving(&self) -> &[MovingBody] {
        &self.moving
    }

    /// Every moving body's spheres, in its anchor frame.
    pub fn spheres(&self) -> &SphereArrays {
        &self.spheres
    }

    pub fn sphere_count(&self) -> usize {
        self.spheres.len()
    }

    /// The moving body pairs that are checked (indices into [`CollisionScene::moving`]).
    pub fn self_pairs(&self) -> &[(usize, usize)] {
        &self.self_pairs
    }

    pub fn self_pair_count(&self) -> usize {
        self.self_pairs.len()
    }

    /// The clearance tables of near same-arm pairs.
    pub fn pair_tables(&self) -> &[PairTable] {
        &self.pair_tables
    }

    /// The same tables, to share (the kernel keeps them).
    pub fn shared_pair_tables(&self) -> &Arc<Vec<PairTable>> {
        &self.pair_tables
    }

    /// The clearance table of checked pair `pair`, if it has one.
    pub fn pair_table_of(&self, pair: usize) -> Option<usize> {
        self.pair_table_of[pair]
    }

    /// The world obstacles that moving body `index` is checked against (indices into
    /// [`CollisionScene::obstacles`]): all but those its gripper may touch.
    pub fn obstacle_checks(&self, index: usize) -> &[usize] {
        &self.obstacle_checks[index]
    }

    /// The static parts moving body `index` is checked against (indices into
    /// [`CollisionScene::static_parts`]).
    pub fn static_checks(&self, index: usize) -> &[usize] {
        &self.static_checks[index]
    }

    /// Per moving body, its group (arm × [`GROUPS_PER_ARM`] + stage).
    pub fn group_of(&self) -> &[usize] {
        &self.group_of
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

    /// The first of `values` that [`CollisionScene::check_joint_values`] refuses, and why.
    pub fn bad_joint_value(&self, values: &[f64], first: usize) -> Option<(usize, String)> {
        let dof = self.dof();
        let outside = |values: &[f64], bounds: &[(f64, f64)]| values.iter().zip(bounds).position(|(v, &(lower, upper))| !(*v >= lower && *v <= upper));
        let i = if first == 0 {
            values.chunks(dof).enumerate().find_map(|(row, values)| outside(values, &self.value_bounds).map(|k| row * dof + k))
        } else {
            outside(values, &self.value_bounds[first..])
        }?;
        if !values[i].is_finite() {
            return Some((i, format!("must be finite, got {}", values[i])));
        }
        let (arm, k) = self.layout.joint((first + i) % dof);
        let chain = &self.robot.arm_by_id(arm).chain;
        Some((i, format!("{} is more than a turn outside the limits [{}, {}] of joint '{}'", values[i], chain.lower[k], chain.upper[k], chain.joint_names[k])))
    }
}
