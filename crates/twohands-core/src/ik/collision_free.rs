//! Collision-free IK: solutions that clear the world, the other arm at a given configuration,
//! and the held objects, ranked by manipulability or by distance to a seed.

use rayon::prelude::*;

use super::{IkFailure, IkSolver, IkWorkspace};
use crate::collision::{CheckMode, CheckerData, CollisionChecker};
use crate::kinematics::{manipulability, ChainData};
use crate::math::Frame;
use crate::model::ArmId;
use crate::parallel::{pool, Threads};
use crate::{Error, Result};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ranking {
    /// Highest Yoshikawa manipulability first.
    Manipulability,
    /// Closest to the seed first, by the joint-space metric (the largest joint difference, as
    /// in `planning::JointSpace`).
    SeedDistance,
}

impl Ranking {
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "manipulability" => Ok(Ranking::Manipulability),
            "seed_distance" | "distance" => Ok(Ranking::SeedDistance),
            other => Err(Error::invalid("ranking", format!("expected 'manipulability' or 'seed_distance', got '{other}'"))),
        }
    }
}

/// How collision-free solutions are searched for and ranked.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CollisionFreeSettings {
    pub ranking: Ranking,
    /// Distinct collision-free solutions to collect (at least one).
    pub max_solutions: usize,
    pub mode: CheckMode,
}

/// One arm's IK problem among the two arms: `arm` to `target`, the other arm held at `other_q`.
#[derive(Clone, Copy, Debug)]
pub struct ArmTarget<'a> {
    pub arm: ArmId,
    pub target: &'a Frame,
    pub other_q: &'a [f64],
    pub seed: &'a [f64],
    /// The random stream of the solver's restarts.
    pub stream: u64,
}

#[derive(Clone, Debug)]
pub struct RankedSolution {
    pub q: Vec<f64>,
    pub manipulability: f64,
    pub seed_distance: f64,
}

/// Solutions closer than this (joint-space distance) count as one.
const DISTINCT: f64 = 1e-3;

/// The joint-space distance: the largest joint difference (the metric of motion steps).
fn joint_distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

/// Up to `settings.max_solutions` collision-free solutions of `problem`, best first. The caller
/// checks `problem.other_q` against the checker ([`crate::collision::CollisionScene::check_joint_values`]).
pub fn collision_free_solutions(
    solver: &dyn IkSolver,
    checker: &CollisionChecker,
    data: &mut CheckerData,
    workspace: &mut IkWorkspace,
    problem: &ArmTarget<'_>,
    settings: &CollisionFreeSettings,
) -> std::result::Result<Vec<RankedSolution>, IkFailure> {
    let chain = solver.chain();
    let layout = checker.scene().layout();
    let mut full = vec![0.0; layout.dof()];
    layout.set_arm(&mut full, problem.arm.other(), problem.other_q);
    let mut found: Vec<Vec<f64>> = Vec::new();
    let mut kinematics = ChainData::new(chain);
    let wanted = settings.max_solutions.max(1);
    let mut accept = |q: &[f64]| {
        if found.iter().any(|f| joint_distance(f, q) < DISTINCT) {
            return false;
        }
        layout.set_arm(&mut full, problem.arm, q);
        if !checker.in_collision(data, &full, settings.mode) {
            found.push(q.to_vec());
        }
        // Keep searching until enough distinct collision-free solutions are in hand.
        found.len() >= wanted
    };
    let mut q_out = vec![0.0; chain.dof()];
    let outcome = solver.solve_into(workspace, problem.target, problem.seed, problem.stream, &mut accept, &mut q_out);
    if found.is_empty() {
        return Err(match outcome {
            Err(failure) => failure,
            Ok(_) => IkFailure::NotFound { best_position_error: f64::NAN, best_orientation_error: f64::NAN, rejected: 0 },
        });
    }
    let mut ranked: Vec<RankedSolution> = found
        .into_iter()
        .map(|q| RankedSolution { manipulability: manipulability(chain, &mut kinematics, &q), seed_distance: joint_distance(&q, problem.seed), q })
        .collect();
    match settings.ranking {
        Ranking::Manipulability => ranked.sort_by(|a, b| b.manipulability.total_cmp(&a.manipulability)),
        Ranking::SeedDistance => ranked.sort_by(|a, b| a.seed_distance.total_cmp(&b.seed_distance)),
    }
    Ok(ranked)
}

/// Targets per rayon task: a collision-free solve takes tens of microseconds.
const ROWS_PER_TASK: usize = 8;

/// The best collision-free solution of `arm` for each of `targets`, the other arm at `other_q`,
/// from `seeds` (one row of the arm's joints per target): written into `solutions` (a row per
/// target, NaN where none was found) and `success`. Target i draws its restarts from stream i,
/// so the results do not depend on `threads`. `other_q` is checked against the checker.
#[allow(clippy::too_many_arguments)]
pub fn collision_free_batch(
    solver: &dyn IkSolver,
    checker: &CollisionChecker,
    arm: ArmId,
    targets: &[Frame],
    other_q: &[f64],
    seeds: &[f64],
    settings: &CollisionFreeSettings,
    threads: Threads,
    solutions: &mut [f64],
    success: &mut [bool],
) -> Result<()> {
    let layout = checker.scene().layout();
    let dof = layout.arm_dof(arm);
    let rows = targets.len();
    if seeds.len() != rows * dof {
        return Err(Error::shape("seeds", format!("({rows}, {dof}): one seed per target"), format!("{} values", seeds.len())));
    }
    if solutions.len() != rows * dof || success.len() != rows {
        return Err(Error::shape(
            "solutions",
            format!("{rows} × {dof} values and {rows} flags"),
            format!("{} values and {} flags", solutions.len(), success.len()),
        ));
    }
    checker.scene().check_joint_values("other_q", other_q, layout.range(arm.other()).start)?;
    let solve_rows = |first: usize, out: &mut [f64], flags: &mut [bool]| {
        let (mut data, mut workspace) = (checker.data(), solver.workspace());
        for (k, (out, ok)) in out.chunks_exact_mut(dof).zip(flags.iter_mut()).enumerate() {
            let i = first + k;
            let problem = ArmTarget { arm, target: &targets[i], other_q, seed: &seeds[i * dof..(i + 1) * dof], stream: i as u64 };
            match collision_free_solutions(solver, checker, &mut data, &mut workspace, &problem, settings) {
                Ok(found) => {
                    out.copy_from_slice(&found[0].q);
                    *ok = true;
                }
                Err(_) => {
                    out.fill(f64::NAN);
                    *ok = false;
                }
            }
        }
    };
    let parallel = |solutions: &mut [f64], success: &mut [bool]| {
        solutions
            .par_chunks_mut(ROWS_PER_TASK * dof)
            .zip(success.par_chunks_mut(ROWS_PER_TASK))
            .enumerate()
            .for_each(|(task, (out, flags))| solve_rows(task * ROWS_PER_TASK, out, flags));
    };
    match threads {
        Threads::Count(1) => solve_rows(0, solutions, success),
        Threads::All => parallel(solutions, success),
        Threads::Count(n) => pool(n).install(|| parallel(solutions, success)),
    }
    Ok(())
}
