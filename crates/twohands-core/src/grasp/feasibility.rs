//! The paper's SampleGrasps(A, T) and Algorithm 2, GraspGeneration(A, T_S, T_G): which grasps an
//! arm can take with a collision-free IK when the object is at a pose, and which it can take at
//! two poses, best manipulability at the second first.
//!
//! Collision checking comes in as a predicate over the arm's joint values, so that the caller
//! decides what the arm must clear (the world, the other arm where it stands, the object held
//! at the grasp) without this module knowing the collision scene.

use super::candidate::Grasp;
use crate::ik::{IkSolver, IkWorkspace};
use crate::kinematics::{forward_kinematics, manipulability, ChainData};
use crate::math::Frame;
use nalgebra::Vector3;

/// One grasp an arm can take: the arm's joint values and their manipulability.
#[derive(Clone, Debug, PartialEq)]
pub struct GraspSolution {
    pub grasp: usize,
    pub q: Vec<f64>,
    pub manipulability: f64,
}

/// Why grasps were left out, counted.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct GraspRejections {
    /// The arm cannot put its TCP at the grasp pose.
    pub no_ik: usize,
    /// Those grasps' ids: out of reach at this object pose whatever else is in the world.
    pub unreachable: Vec<usize>,
    /// It can, but every solution found collides.
    pub in_collision: usize,
}

impl GraspRejections {
    pub fn add(&mut self, other: &GraspRejections) {
        self.no_ik += other.no_ik;
        self.unreachable.extend_from_slice(&other.unreachable);
        self.in_collision += other.in_collision;
    }
}

/// Which of a grasp's collision-free IK solutions it keeps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SolutionChoice {
    /// The one nearest the seed (the arm's home, where its paths start and end): shorter paths.
    NearestSeed,
    /// The one of highest manipulability.
    Manipulability,
}

#[derive(Clone, Debug, PartialEq)]
pub struct GraspSampling {
    /// Distinct collision-free IK solutions gathered per grasp before the best is kept.
    pub solutions_per_grasp: usize,
    /// IK solutions checked per grasp before it counts as colliding: a redundant arm offers
    /// hundreds along its self-motion, nearest the seed first, and a grasp whose first few dozen
    /// all collide is rarely worth the rest.
    pub max_checked_solutions: usize,
    /// A solution whose joints all lie within this distance [m] of where they were in a solution
    /// found colliding is passed over unchecked: the arm's links are where they were, so it
    /// collides alike. The analytic solver offers every branch at the seed's swivel angle first
    /// and the swivel angles nearest it next, which put the links in the same places; without
    /// this the checked solutions crowd into a few degrees of the self-motion, and grasps that
    /// are free elsewhere along it count as colliding.
    pub min_posture_distance: f64,
    /// Solutions passed over before the grasp counts as colliding: once the self-motion's
    /// distinct postures have been checked, the solver's finer scan offers only their neighbours.
    pub max_skipped_solutions: usize,
    /// Which of the solutions found a grasp keeps; the grasps are ranked by the kept solution's
    /// manipulability either way (Algorithm 2).
    pub solution_choice: SolutionChoice,
}

impl Default for GraspSampling {
    fn default() -> Self {
        Self {
            solutions_per_grasp: 3,
            max_checked_solutions: 16,
            min_posture_distance: 0.04,
            max_skipped_solutions: 128,
            solution_choice: SolutionChoice::NearestSeed,
        }
    }
}

/// The largest joint difference between `a` and `b`.
fn max_joint_difference(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

/// Whether the joint origins of `a` all lie within `distance` of those of `b` (points in order).
fn same_posture(a: &[Vector3<f64>], b: &[Vector3<f64>], distance: f64) -> bool {
    a.iter().zip(b).all(|(p, r)| (p - r).norm_squared() <= distance * distance)
}

/// SampleGrasps(A, T): for each grasp of `grasps`, the collision-free IK solution of highest
/// manipulability with the object at `object_pose`, or why there is none. `is_free` says whether
/// the arm at given joint values clears what it must; `seed` steers the IK.
pub fn sample_grasps(
    solver: &dyn IkSolver,
    grasps: &[Grasp],
    object_pose: &Frame,
    seed: &[f64],
    sampling: &GraspSampling,
    is_free: &mut dyn FnMut(&Grasp, &[f64]) -> bool,
    rejections: &mut GraspRejections,
) -> Vec<GraspSolution> {
    let chain = solver.chain();
    let mut workspace = IkWorkspace::new(chain);
    let mut kinematics = ChainData::new(chain);
    let mut q_out = vec![0.0; chain.dof()];
    let mut out = Vec::new();
    // Joint origins of the solutions found colliding, dof points each (kept across grasps).
    let mut colliding: Vec<Vector3<f64>> = Vec::new();
    let mut posture = vec![Vector3::zeros(); chain.dof()];
    for grasp in grasps {
        let target = grasp.tcp_pose(object_pose);
        let mut found: Vec<Vec<f64>> = Vec::new();
        colliding.clear();
        let mut offered = 0usize;
        let mut skipped = 0usize;
        let wanted = sampling.solutions_per_grasp.max(1);
        let dof = chain.dof();
        let mut accept = |q: &[f64]| {
            if found.iter().any(|f| max_joint_difference(f, q) < 1e-3) {
                return false;
            }
            forward_kinematics(chain, &mut kinematics, q);
            for (point, frame) in posture.iter_mut().zip(&kinematics.joint_frames) {
                *point = frame.translation;
            }
            if colliding.chunks(dof).any(|c| same_posture(&posture, c, sampling.min_posture_distance)) {
                skipped += 1;
                // Ending the search is accepting; what was found is in `found`.
                return skipped >= sampling.max_skipped_solutions;
            }
            offered += 1;
            if is_free(grasp, q) {
                found.push(q.to_vec());
            } else {
                colliding.extend_from_slice(&posture);
            }
            // Accepting ends the search; what was found is in `found`.
            found.len() >= wanted || offered >= sampling.max_checked_solutions.max(1)
        };
        // The outcome itself does not matter: `found` holds what was accepted, and `offered`
        // tells an unreachable grasp from a colliding one.
        let _ = solver.solve_into(&mut workspace, &target, seed, grasp.id as u64, &mut accept, &mut q_out);
        if found.is_empty() {
            if offered > 0 {
                rejections.in_collision += 1;
            } else {
                rejections.no_ik += 1;
                rejections.unreachable.push(grasp.id);
            }
            continue;
        }
        let score = |q: &[f64], kinematics: &mut ChainData| match sampling.solution_choice {
            SolutionChoice::NearestSeed => -max_joint_difference(q, seed),
            SolutionChoice::Manipulability => manipulability(chain, kinematics, q),
        };
        let best = found.into_iter().map(|q| (score(&q, &mut kinematics), q)).max_by(|a, b| a.0.total_cmp(&b.0)).expect("found is not empty").1;
        out.push(GraspSolution { grasp: grasp.id, manipulability: manipulability(chain, &mut kinematics, &best), q: best });
    }
    out
}

/// A grasp an arm can take at both poses of Algorithm 2.
#[derive(Clone, Debug, PartialEq)]
pub struct GraspPair {
    pub grasp: usize,
    pub at_start: GraspSolution,
    pub at_goal: GraspSolution,
}

/// Algorithm 2's last steps: the grasps valid at both poses (G_S ∩ G_G), sorted by the
/// manipulability at the goal pose, highest first (ties by grasp id, for determinism).
pub fn intersect_by_goal_manipulability(at_start: Vec<GraspSolution>, at_goal: Vec<GraspSolution>) -> Vec<GraspPair> {
    let mut pairs: Vec<GraspPair> = at_start
        .into_iter()
        .filter_map(|s| at_goal.iter().find(|g| g.grasp == s.grasp).map(|g| GraspPair { grasp: s.grasp, at_goal: g.clone(), at_start: s }))
        .collect();
    pairs.sort_by(|a, b| b.at_goal.manipulability.total_cmp(&a.at_goal.manipulability).then(a.grasp.cmp(&b.grasp)));
    pairs
}

#[cfg(test)]
mod tests {
    use super::*;

    fn solution(grasp: usize, manipulability: f64) -> GraspSolution {
        GraspSolution { grasp, q: vec![grasp as f64], manipulability }
    }

    #[test]
    fn algorithm_2_intersects_and_sorts_by_the_goal() {
        let at_start = vec![solution(0, 0.9), solution(1, 0.1), solution(3, 0.5), solution(4, 0.2)];
        let at_goal = vec![solution(1, 0.3), solution(2, 0.8), solution(3, 0.4), solution(4, 0.3)];
        let pairs = intersect_by_goal_manipulability(at_start, at_goal);
        let order: Vec<usize> = pairs.iter().map(|p| p.grasp).collect();
        assert_eq!(order, vec![3, 1, 4], "grasp 0 has no goal solution, grasp 2 no start one; ties go by id");
        assert_eq!(pairs[0].at_start.manipulability, 0.5);
    }
}
