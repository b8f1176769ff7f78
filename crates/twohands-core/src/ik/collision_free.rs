//! Collision-free IK: solutions that clear the world, the other arm at a given configuration,
//! and the held objects, ranked by manipulability or by distance to a seed.

use super::{IkFailure, IkSolver, IkWorkspace};
use crate::collision::{CheckMode, CheckerData, CollisionChecker};
use crate::kinematics::{manipulability, ChainData};
use crate::math::Frame;
use crate::{Error, Result};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ranking {
    /// Highest Yoshikawa manipulability first.
    Manipulability,
    /// Closest (Euclidean, joint space) to the seed first.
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

#[derive(Clone, Debug)]
pub struct RankedSolution {
    pub q: Vec<f64>,
    pub manipulability: f64,
    pub seed_distance: f64,
}

/// Solutions closer than this (joint-space norm) count as one.
const DISTINCT: f64 = 1e-3;

/// Up to `max_solutions` collision-free solutions of arm `arm` for `target`, best first.
/// `other_q` is the other arm's configuration; `mode` the collision mode used.
#[allow(clippy::too_many_arguments)]
pub fn collision_free_solutions(
    solver: &dyn IkSolver,
    checker: &CollisionChecker,
    data: &mut CheckerData,
    workspace: &mut IkWorkspace,
    arm: usize,
    target: &Frame,
    other_q: &[f64],
    seed: &[f64],
    ranking: Ranking,
    max_solutions: usize,
    mode: CheckMode,
    stream: u64,
) -> std::result::Result<Vec<RankedSolution>, IkFailure> {
    let chain = solver.chain();
    let split = checker.robot().arms[0].chain.dof();
    let dof = chain.dof();
    let mut full = vec![0.0; checker.dof()];
    let (own, other) = if arm == 0 { (0..split, split..full.len()) } else { (split..full.len(), 0..split) };
    full[other].copy_from_slice(other_q);
    let mut found: Vec<Vec<f64>> = Vec::new();
    let mut kinematics = ChainData::new(chain);
    let wanted = max_solutions.max(1);
    let mut accept = |q: &[f64]| {
        if found.iter().any(|f| f.iter().zip(q).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt() < DISTINCT) {
            return false;
        }
        full[own.clone()].copy_from_slice(q);
        if !checker.in_collision(data, &full, mode) {
            found.push(q.to_vec());
        }
        // Keep searching until enough distinct collision-free solutions are in hand.
        found.len() >= wanted
    };
    let mut q_out = vec![0.0; dof];
    let outcome = solver.solve_into(workspace, target, seed, stream, &mut accept, &mut q_out);
    if found.is_empty() {
        return Err(match outcome {
            Err(failure) => failure,
            Ok(_) => IkFailure::NotFound { best_position_error: f64::NAN, best_orientation_error: f64::NAN, rejected: 0 },
        });
    }
    let mut ranked: Vec<RankedSolution> = found
        .into_iter()
        .map(|q| RankedSolution {
            manipulability: manipulability(chain, &mut kinematics, &q),
            seed_distance: q.iter().zip(seed).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt(),
            q,
        })
        .collect();
    match ranking {
        Ranking::Manipulability => ranked.sort_by(|a, b| b.manipulability.total_cmp(&a.manipulability)),
        Ranking::SeedDistance => ranked.sort_by(|a, b| a.seed_distance.total_cmp(&b.seed_distance)),
    }
    Ok(ranked)
}
