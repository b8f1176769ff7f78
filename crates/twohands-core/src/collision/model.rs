//! Building a robot's collision model: sphere models plus the sampled allowed-collision matrix.

use std::collections::HashMap;
use std::sync::Arc;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::acm::{structural, AllowedCollisions, DisableReason};
use super::checker::CollisionChecker;
use super::robot_model::{collision_bodies, Anchor, CollisionBody, MeshLoader, SphereModelSettings};
use super::scene::CollisionScene;
use super::spheres::Sphere;
use crate::model::Robot;
use crate::Result;

/// Samples at or above this fraction in collision make a pair "always" colliding (MoveIt's 95%).
pub const ALWAYS_FRACTION: f64 = 0.95;

#[derive(Clone, Copy, Debug)]
pub struct AcmSettings {
    pub samples: usize,
    pub seed: u64,
}

impl Default for AcmSettings {
    fn default() -> Self {
        Self { samples: 20_000, seed: 0 }
    }
}

/// What is cached per robot: the spheres (slow to fit) and the ACM (slow to sample).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CollisionModelCache {
    pub format_version: u32,
    pub robot_hash: String,
    pub max_error: f64,
    pub gripper_max_error: f64,
    /// Per body name: spheres as [x, y, z, r] in the anchor frame, and the measured error.
    pub spheres: HashMap<String, (Vec<[f64; 4]>, f64)>,
    pub acm: AllowedCollisions,
}

pub const CACHE_FORMAT_VERSION: u32 = 5;

/// Per body pair: samples in contact exactly, and samples whose sphere models overlap.
type PairCounts = HashMap<(usize, usize), [usize; 2]>;

fn uniform_configuration(robot: &Robot, rng: &mut ChaCha8Rng, q: &mut Vec<f64>) {
    q.clear();
    for arm in &robot.arms {
        for j in 0..arm.chain.dof() {
            q.push(arm.chain.sample_lower[j] + (arm.chain.sample_upper[j] - arm.chain.sample_lower[j]) * rng.random::<f64>());
        }
    }
}

/// Samples configurations and disables the pairs that always collide (exact geometry) or never
/// come near (their sphere models never overlap).
pub fn sample_allowed_collisions(robot: &Arc<Robot>, bodies: &[CollisionBody], settings: &AcmSettings) -> Result<AllowedCollisions> {
    let mut acm = structural(robot, bodies);
    let checker = CollisionChecker::new(Arc::new(CollisionScene::with_pair_tables(robot.clone(), bodies.to_vec(), acm.clone(), None)?));
    let chunks = settings.samples.div_ceil(256);
    let counts = (0..chunks)
        .into_par_iter()
        .map(|chunk| {
            let mut rng = ChaCha8Rng::seed_from_u64(settings.seed ^ (chunk as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
            let mut data = checker.data();
            let mut q = Vec::new();
            let mut counts = PairCounts::new();
            for _ in 0..256.min(settings.samples - chunk * 256) {
                uniform_configuration(robot, &mut rng, &mut q);
                checker.robot_contacts(&mut data, &q, &mut |a, b, touching| {
                    let entry = counts.entry((a.min(b), a.max(b))).or_default();
                    entry[0] += touching as usize;
                    entry[1] += 1;
                });
            }
            counts
        })
        .reduce(PairCounts::new, |mut a, b| {
            for (k, v) in b {
                let entry = a.entry(k).or_default();
                entry[0] += v[0];
                entry[1] += v[1];
            }
            a
        });
    for a in 0..bodies.len() {
        for b in a + 1..bodies.len() {
            if bodies[a].anchor == Anchor::Static && bodies[b].anchor == Anchor::Static {
                continue;
            }
            if acm.is_disabled(&bodies[a].name, &bodies[b].name) {
                continue;
            }
            let [hits, sphere_hits] = counts.get(&(a, b)).copied().unwrap_or([0, 0]);
            // Uniform samples rarely bring the two arms' links together, yet handovers do exactly
            // that: pairs across the arms are never disabled for want of a sampled collision.
            let across_arms = matches!((bodies[a].anchor, bodies[b].anchor), (Anchor::Arm { arm: x, .. }, Anchor::Arm { arm: y, .. }) if x != y);
            // "Never" needs a margin, not just no contact: a pair that touches in a few of 10,000
            // configurations often shows none in the sample. The sphere models cover each body
            // with up to `max_error` to spare, so a pair whose models never overlapped stayed
            // that far apart in every sample; one whose models did overlap stays checked.
            // A hand (what the last arm joint moves) is what a plan drives into the corners that
            // uniform samples rarely visit (next to the head, the torso, its own folded arm), so
            // its pairs stay checked too.
            let hand = |body: &CollisionBody| match body.anchor {
                Anchor::Arm { arm, joint } => body.is_gripper || joint + 1 == robot.arm_by_id(arm).chain.dof(),
                Anchor::Static => false,
            };
            // The torso, head and base are where arms fold and reach over; a rare contact there
            // is as real as a frequent one, and each such pair costs a sphere test against fixed
            // geometry, so arm-against-static pairs stay checked as well.
            let against_static = bodies[a].anchor == Anchor::Static || bodies[b].anchor == Anchor::Static;
            if sphere_hits == 0 && !across_arms && !against_static && !hand(&bodies[a]) && !hand(&bodies[b]) {
                acm.disable(&bodies[a].name, &bodies[b].name, DisableReason::Never);
            } else if hits as f64 >= ALWAYS_FRACTION * settings.samples as f64 {
                acm.disable(&bodies[a].name, &bodies[b].name, DisableReason::Always);
            }
        }
    }
    acm.samples = settings.samples;
    acm.seed = settings.seed;
    Ok(acm)
}

/// Bodies and ACM from scratch, or from a cache built for the same robot and settings.
pub fn build_collision_model(
    robot: &Arc<Robot>,
    sphere_settings: &SphereModelSettings,
    acm_settings: &AcmSettings,
    load_mesh: MeshLoader,
    cache: Option<&CollisionModelCache>,
    extra_disabled: &[(String, String)],
) -> Result<(Vec<CollisionBody>, AllowedCollisions, CollisionModelCache)> {
    let usable = cache.filter(|c| {
        c.format_version == CACHE_FORMAT_VERSION
            && c.robot_hash == robot.hash
            && c.max_error == sphere_settings.max_error
            && c.gripper_max_error == sphere_settings.gripper_max_error
            && c.acm.samples == acm_settings.samples
            && c.acm.seed == acm_settings.seed
    });
    let (bodies, mut acm) = match usable {
        Some(cache) => {
            // Geometry and anchors are cheap to recompute; take only the spheres from the cache.
            let mut bodies = collision_bodies(robot, &SphereModelSettings { max_error: 1.0, gripper_max_error: 1.0 }, load_mesh)?;
            for body in &mut bodies {
                if let Some((spheres, error)) = cache.spheres.get(&body.name) {
                    body.spheres = spheres.iter().map(|s| Sphere { centre: nalgebra::Vector3::new(s[0], s[1], s[2]), radius: s[3] }).collect();
                    body.bound = super::robot_model::bound_of(&body.spheres);
                    body.sphere_error = *error;
                }
            }
            (bodies, cache.acm.clone())
        }
        None => {
            let bodies = collision_bodies(robot, sphere_settings, load_mesh)?;
            let acm = sample_allowed_collisions(robot, &bodies, acm_settings)?;
            (bodies, acm)
        }
    };
    let cache = CollisionModelCache {
        format_version: CACHE_FORMAT_VERSION,
        robot_hash: robot.hash.clone(),
        max_error: sphere_settings.max_error,
        gripper_max_error: sphere_settings.gripper_max_error,
        spheres: bodies
            .iter()
            .map(|b| (b.name.clone(), (b.spheres.iter().map(|s| [s.centre.x, s.centre.y, s.centre.z, s.radius]).collect(), b.sphere_error)))
            .collect(),
        acm: acm.clone(),
    };
    for (a, b) in extra_disabled {
        acm.disable(a, b, DisableReason::User);
    }
    Ok((bodies, acm, cache))
}
