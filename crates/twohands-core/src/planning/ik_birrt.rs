//! IK-BiRRT (Berenson, Diankov, Nishiwaki, Kagami and Kuffner, 2009): RRT-Connect between a
//! start configuration and a goal *region*. The goal tree has no single root: while planning,
//! goal configurations are drawn from the region (IK solutions of the valid grasp poses) and each
//! valid one becomes a new root, so the planner is free to pick whichever arm configuration of
//! the region connects first.
//!
//! ```text
//! Ta ← {q_start};  Tb ← {}
//! repeat
//!     if Tb is empty or rand() < p_goal:  q_goal ← SampleGoal();  if valid: Tb.AddRoot(q_goal)
//!     q_rand ← SampleConfiguration()
//!     if Extend(Ta, q_rand) ≠ Trapped:
//!         if Connect(Tb, q_new) = Reached:  return Path(Ta, Tb)
//!     Swap(Ta, Tb)
//! ```

use std::time::Instant;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::space::JointSpace;
use super::validity::MotionValidity;
use crate::{Error, Result};

/// Where the goal configurations come from: the planner asks for one at a time.
pub trait GoalRegion {
    /// Writes a goal configuration into `out` (the planner checks its validity), drawn with
    /// `rng`; `false` when this draw found none (an IK failure, say).
    fn sample_goal(&mut self, rng: &mut ChaCha8Rng, out: &mut [f64]) -> bool;
}

/// A goal region of given configurations, taken in turn.
pub struct GoalConfigurations {
    pub configurations: Vec<Vec<f64>>,
    next: usize,
}

impl GoalConfigurations {
    pub fn new(configurations: Vec<Vec<f64>>) -> Self {
        Self { configurations, next: 0 }
    }
}

impl GoalRegion for GoalConfigurations {
    fn sample_goal(&mut self, _: &mut ChaCha8Rng, out: &mut [f64]) -> bool {
        if self.configurations.is_empty() {
            return false;
        }
        out.copy_from_slice(&self.configurations[self.next % self.configurations.len()]);
        self.next += 1;
        true
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct IkBiRrtSettings {
    /// The longest step of an extension, in the joint space's metric [rad].
    pub range: f64,
    /// Chance per iteration of drawing a new goal configuration once the goal tree has one.
    pub goal_probability: f64,
    pub max_iterations: usize,
    /// Wall-clock limit [s].
    pub time_limit: f64,
    pub seed: u64,
}

impl Default for IkBiRrtSettings {
    fn default() -> Self {
        Self { range: 0.5, goal_probability: 0.1, max_iterations: 20_000, time_limit: 5.0, seed: 0 }
    }
}

impl IkBiRrtSettings {
    pub fn validate(&self) -> Result<()> {
        if !(self.range.is_finite() && self.range > 0.0) {
            return Err(Error::invalid("planner.range", format!("must be positive and finite, got {}", self.range)));
        }
        if !(0.0..=1.0).contains(&self.goal_probability) {
            return Err(Error::invalid("planner.goal_probability", format!("must be in [0, 1], got {}", self.goal_probability)));
        }
        if !(self.time_limit.is_finite() && self.time_limit > 0.0) {
            return Err(Error::invalid("planner.time_limit", format!("must be positive and finite (seconds), got {}", self.time_limit)));
        }
        Ok(())
    }
}

/// Why no path came back.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PathFailure {
    StartInvalid,
    /// The goal region gave no valid configuration.
    NoValidGoal,
    Timeout,
    IterationLimit,
}

impl PathFailure {
    pub fn describe(self) -> &'static str {
        match self {
            PathFailure::StartInvalid => "the start configuration collides",
            PathFailure::NoValidGoal => "no goal configuration is free of collisions",
            PathFailure::Timeout => "no path within the time limit",
            PathFailure::IterationLimit => "no path within the iteration limit",
        }
    }
}

/// What a planning call did, for reports.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PlannerStats {
    pub iterations: usize,
    pub goal_draws: usize,
    pub valid_goals: usize,
    pub tree_nodes: usize,
}

/// A tree of configurations, flat (node `i` is `nodes[i*dof..(i+1)*dof]`); roots have no parent.
struct Tree {
    dof: usize,
    nodes: Vec<f64>,
    parents: Vec<Option<usize>>,
}

impl Tree {
    fn new(dof: usize) -> Self {
        Self { dof, nodes: Vec::new(), parents: Vec::new() }
    }

    fn len(&self) -> usize {
        self.parents.len()
    }

    fn node(&self, i: usize) -> &[f64] {
        &self.nodes[i * self.dof..(i + 1) * self.dof]
    }

    fn add(&mut self, q: &[f64], parent: Option<usize>) -> usize {
        self.nodes.extend_from_slice(q);
        self.parents.push(parent);
        self.parents.len() - 1
    }

    /// The node nearest `q` by a linear scan (trees stay small: hundreds of nodes).
    fn nearest(&self, space: &JointSpace, q: &[f64]) -> usize {
        (0..self.len()).map(|i| (i, space.distance(self.node(i), q))).min_by(|a, b| a.1.total_cmp(&b.1)).map(|(i, _)| i).expect("a tree is never empty here")
    }

    /// The configurations from node `i` up to its root.
    fn to_root(&self, mut i: usize) -> Vec<Vec<f64>> {
        let mut out = vec![self.node(i).to_vec()];
        while let Some(parent) = self.parents[i] {
            out.push(self.node(parent).to_vec());
            i = parent;
        }
        out
    }
}

enum Extension {
    Reached(usize),
    Advanced(usize),
    Trapped,
}

struct Search<'a, V: MotionValidity> {
    space: &'a JointSpace,
    validity: &'a V,
    workspace: V::Workspace,
    range: f64,
    scratch: Vec<f64>,
}

impl<V: MotionValidity> Search<'_, V> {
    /// One step from the node of `tree` nearest `target` toward it, at most `range` long.
    fn extend(&mut self, tree: &mut Tree, target: &[f64]) -> Extension {
        let near = tree.nearest(self.space, target);
        let distance = self.space.distance(tree.node(near), target);
        let reached = distance <= self.range;
        if reached {
            self.scratch.copy_from_slice(target);
        } else {
            self.space.interpolate(tree.node(near), target, self.range / distance, &mut self.scratch);
        }
        if !self.validity.is_valid(&mut self.workspace, &self.scratch) || !self.validity.is_motion_valid(&mut self.workspace, tree.node(near), &self.scratch) {
            return Extension::Trapped;
        }
        let added = tree.add(&self.scratch, Some(near));
        if reached {
            Extension::Reached(added)
        } else {
            Extension::Advanced(added)
        }
    }

    /// Extends `tree` toward `target` until it gets there or is stopped.
    fn connect(&mut self, tree: &mut Tree, target: &[f64]) -> Extension {
        loop {
            match self.extend(tree, target) {
                Extension::Advanced(_) => continue,
                other => return other,
            }
        }
    }
}

/// A collision-free path from `start` to a configuration of `goals`, or why not.
pub fn ik_birrt<V: MotionValidity>(
    space: &JointSpace,
    validity: &V,
    start: &[f64],
    goals: &mut dyn GoalRegion,
    settings: &IkBiRrtSettings,
    stats: &mut PlannerStats,
) -> Result<std::result::Result<Vec<Vec<f64>>, PathFailure>> {
    settings.validate()?;
    let dof = space.dof();
    if start.len() != dof {
        return Err(Error::shape("start", format!("{dof} joint values"), format!("{} values", start.len())));
    }
    crate::error::check_finite("start", start)?;
    let mut search = Search { space, validity, workspace: validity.workspace(), range: settings.range, scratch: vec![0.0; dof] };
    if !validity.is_valid(&mut search.workspace, start) {
        return Ok(Err(PathFailure::StartInvalid));
    }
    let began = Instant::now();
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
    let (mut start_tree, mut goal_tree) = (Tree::new(dof), Tree::new(dof));
    start_tree.add(start, None);
    let (mut sample, mut goal) = (vec![0.0; dof], vec![0.0; dof]);
    // Trees swap roles each iteration; `start_first` says which one holds the start.
    let mut start_first = true;
    for iteration in 0..settings.max_iterations {
        stats.iterations = iteration + 1;
        if began.elapsed().as_secs_f64() > settings.time_limit {
            return Ok(Err(PathFailure::Timeout));
        }
        if goal_tree.len() == 0 || rng.random::<f64>() < settings.goal_probability {
            stats.goal_draws += 1;
            if goals.sample_goal(&mut rng, &mut goal) && validity.is_valid(&mut search.workspace, &goal) {
                stats.valid_goals += 1;
                goal_tree.add(&goal, None);
            }
            if goal_tree.len() == 0 {
                if stats.goal_draws >= 100 && stats.valid_goals == 0 {
                    return Ok(Err(PathFailure::NoValidGoal));
                }
                continue;
            }
        }
        space.sample(&mut rng, &mut sample);
        let (a, b) = if start_first { (&mut start_tree, &mut goal_tree) } else { (&mut goal_tree, &mut start_tree) };
        let new = match search.extend(a, &sample) {
            Extension::Trapped => None,
            Extension::Reached(i) | Extension::Advanced(i) => Some(i),
        };
        if let Some(new) = new {
            if let Extension::Reached(joined) = search.connect(b, a.node(new)) {
                stats.tree_nodes = start_tree.len() + goal_tree.len();
                let (start_end, goal_end) = if start_first { (new, joined) } else { (joined, new) };
                let mut path = start_tree.to_root(start_end);
                path.reverse();
                // The joined node repeats the target; skip the goal side's copy of it.
                path.extend(goal_tree.to_root(goal_end).into_iter().skip(1));
                return Ok(Ok(path));
            }
        }
        start_first = !start_first;
    }
    stats.tree_nodes = start_tree.len() + goal_tree.len();
    Ok(Err(PathFailure::IterationLimit))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit square with a wall across the middle, open at the top: x in [0.45, 0.55], y < 0.8.
    struct Wall;

    impl Wall {
        fn blocked(q: &[f64]) -> bool {
            (0.45..=0.55).contains(&q[0]) && q[1] < 0.8
        }
    }

    impl MotionValidity for Wall {
        type Workspace = ();
        fn workspace(&self) {}
        fn is_valid(&self, _: &mut (), q: &[f64]) -> bool {
            !Wall::blocked(q)
        }
        fn is_motion_valid(&self, _: &mut (), a: &[f64], b: &[f64]) -> bool {
            (0..=100).all(|i| {
                let t = i as f64 / 100.0;
                !Wall::blocked(&[a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t])
            })
        }
    }

    fn space() -> JointSpace {
        JointSpace::from_bounds(vec![0.0, 0.0], vec![1.0, 1.0])
    }

    #[test]
    fn finds_a_path_around_the_wall_to_one_of_the_goals() {
        let goals = vec![vec![0.9, 0.1], vec![0.5, 0.5]];
        let mut stats = PlannerStats::default();
        let settings = IkBiRrtSettings { range: 0.1, ..Default::default() };
        let path = ik_birrt(&space(), &Wall, &[0.1, 0.1], &mut GoalConfigurations::new(goals), &settings, &mut stats).unwrap().unwrap();
        assert_eq!(path[0], vec![0.1, 0.1]);
        assert_eq!(*path.last().unwrap(), vec![0.9, 0.1], "the only valid goal");
        assert!(path.windows(2).all(|w| Wall.is_motion_valid(&mut (), &w[0], &w[1])));
        assert!(path.iter().any(|q| q[1] >= 0.8), "the path goes over the wall");
        let again =
            ik_birrt(&space(), &Wall, &[0.1, 0.1], &mut GoalConfigurations::new(vec![vec![0.9, 0.1], vec![0.5, 0.5]]), &settings, &mut PlannerStats::default())
                .unwrap()
                .unwrap();
        assert_eq!(path, again, "the same seed gives the same path");
    }

    #[test]
    fn reports_why_it_failed() {
        let settings = IkBiRrtSettings::default();
        let mut stats = PlannerStats::default();
        let start_in_wall = ik_birrt(&space(), &Wall, &[0.5, 0.1], &mut GoalConfigurations::new(vec![vec![0.9, 0.1]]), &settings, &mut stats).unwrap();
        assert_eq!(start_in_wall, Err(PathFailure::StartInvalid));
        let goal_in_wall = ik_birrt(&space(), &Wall, &[0.1, 0.1], &mut GoalConfigurations::new(vec![vec![0.5, 0.1]]), &settings, &mut stats).unwrap();
        assert_eq!(goal_in_wall, Err(PathFailure::NoValidGoal));
        let error = ik_birrt(
            &space(),
            &Wall,
            &[0.1, 0.1],
            &mut GoalConfigurations::new(vec![]),
            &IkBiRrtSettings { time_limit: 0.0, ..Default::default() },
            &mut stats,
        )
        .unwrap_err();
        assert!(error.to_string().contains("planner.time_limit"), "{error}");
    }
}
