//! The collision model of the shipped robot: sphere cover, ACM, and fast/exact agreement.

use std::path::PathBuf;
use std::sync::Arc;

use twohands_core::collision::{self, AcmSettings, CheckMode, CollisionChecker, DisableReason, Obstacle, Primitive, SphereModelSettings, TriangleMesh};
use twohands_core::kinematics::Threads;
use twohands_core::math::Frame;
use twohands_core::model::Robot;

fn shipped() -> Arc<Robot> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../python/twohands/robots/dual_lwa4d");
    Arc::new(Robot::from_files(None, &dir.join("robot.yaml"), &[]).unwrap())
}

fn no_meshes(path: &std::path::Path, _: [f64; 3]) -> twohands_core::Result<TriangleMesh> {
    panic!("the shipped robot has no meshes, asked for {}", path.display())
}

fn checker() -> CollisionChecker {
    let robot = shipped();
    let (bodies, acm, _) = collision::build_collision_model(&robot, &SphereModelSettings::default(), &AcmSettings { samples: 5000, seed: 0 }, &no_meshes, None, &[]).unwrap();
    let mut checker = CollisionChecker::new(robot, bodies, acm).unwrap();
    checker.set_obstacles(vec![Obstacle::new("table", Primitive::Box { half: [0.35, 0.5, 0.36] }, Frame::from_translation([0.75, 0.45, 0.36])).unwrap()]);
    checker
}

#[test]
fn acm_disables_adjacent_and_closed_fingers() {
    let checker = checker();
    assert!(checker.acm.count(DisableReason::Adjacent) >= 16);
    assert!(checker.acm.is_disabled("left_finger_1_link", "left_finger_2_link"));
    assert!(!checker.acm.is_disabled("left_gripper_palm", "right_gripper_palm"));
    assert!(checker.sphere_count() > 20);
}

#[test]
fn home_is_free_and_exact_agrees_with_fast_when_free() {
    let checker = checker();
    let robot = &checker.robot;
    let mut q = robot.arms[0].home.clone();
    q.extend_from_slice(&robot.arms[1].home);
    let mut data = checker.data();
    assert_eq!(checker.all_collisions(&mut data, &q, CheckMode::Exact), vec![], "home must be collision-free");
    // Random configurations: exact ⊆ fast.
    let n = 3000;
    let mut configurations = Vec::new();
    let mut seed = 11u64;
    for _ in 0..n {
        for arm in &robot.arms {
            for j in 0..7 {
                seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                let u = (seed >> 11) as f64 / (1u64 << 53) as f64;
                configurations.push(arm.chain.lower[j] + (arm.chain.upper[j] - arm.chain.lower[j]) * u);
            }
        }
    }
    let mut fast = vec![false; n];
    let mut exact = vec![false; n];
    collision::check_batch(&checker, &configurations, CheckMode::Fast, Threads::All, &mut fast).unwrap();
    collision::check_batch(&checker, &configurations, CheckMode::Exact, Threads::All, &mut exact).unwrap();
    assert!(exact.iter().zip(&fast).all(|(e, f)| !e || *f), "exact found a collision that fast missed");
    let (nf, ne) = (fast.iter().filter(|x| **x).count(), exact.iter().filter(|x| **x).count());
    assert!(ne > 100 && nf >= ne, "fast {nf} exact {ne}");
}

/// Cost probe, run by hand: `cargo test --release --test collision probe -- --ignored --nocapture`
/// under `perf stat -e cycles,instructions` (counts that do not depend on the machine's load).
#[test]
#[ignore]
fn probe_check_cost() {
    let checker = checker();
    let robot = &checker.robot;
    let mut seed = 5u64;
    let mut free = Vec::new();
    let mut data = checker.data();
    while free.len() < 2000 * 14 {
        let mut q = Vec::new();
        for arm in &robot.arms {
            for j in 0..7 {
                seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                let u = (seed >> 11) as f64 / (1u64 << 53) as f64;
                q.push(arm.chain.lower[j] + (arm.chain.upper[j] - arm.chain.lower[j]) * u);
            }
        }
        if checker.first_collision(&mut data, &q, CheckMode::Exact).is_none() {
            free.extend(q);
        }
    }
    let start = std::time::Instant::now();
    let mut hits = 0;
    for _ in 0..100 {
        for q in free.chunks_exact(14) {
            hits += checker.first_collision(&mut data, q, CheckMode::Fast).is_some() as usize;
        }
    }
    println!("fast check of a free configuration: {:.0} ns ({hits} fast hits of 200000)", start.elapsed().as_nanos() as f64 / 200_000.0);
}

#[test]
fn motion_checks_equal_checking_every_state() {
    let checker = checker();
    let robot = checker.robot.clone();
    let mut data = checker.data();
    let mut seed = 21u64;
    let mut next = || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut home = robot.arms[0].home.clone();
    home.extend_from_slice(&robot.arms[1].home);
    let (mut hits, mut free, mut scratch) = (0, 0, Vec::new());
    for case in 0..400 {
        // Segments from near home outward, of mixed lengths, so that both outcomes occur.
        let scale = [0.2, 0.6, 1.5][case % 3];
        let start: Vec<f64> = home.iter().map(|h| h + scale * 0.3 * (next() - 0.5)).collect();
        let end: Vec<f64> = start.iter().map(|s| s + scale * (next() - 0.5)).collect();
        let step = 0.01;
        let (_, swept) = collision::check_motion(&checker, &mut data, &start, &end, step, CheckMode::Fast, &mut scratch);
        let span = start.iter().zip(&end).map(|(a, b)| (b - a).abs()).fold(0.0, f64::max);
        let steps = (span / step).ceil().max(1.0) as usize;
        let brute = (0..=steps).any(|k| {
            let t = k as f64 / steps as f64;
            let q: Vec<f64> = start.iter().zip(&end).map(|(a, b)| a + (b - a) * t).collect();
            checker.first_collision(&mut data, &q, CheckMode::Fast).is_some()
        });
        assert_eq!(swept, brute, "case {case}");
        if brute { hits += 1 } else { free += 1 }
    }
    assert!(hits > 40 && free > 40, "hits {hits} free {free}");
}

/// Uniform configurations over the sampling limits: most collide, at every depth, so links sit at
/// every clearance from the table and from each other.
fn mixed_configurations(robot: &Robot, count: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut state = seed;
    let mut next = move || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..count)
        .map(|_| robot.arms.iter().flat_map(|arm| (0..arm.chain.dof()).map(|j| arm.chain.sample_lower[j] + (arm.chain.sample_upper[j] - arm.chain.sample_lower[j]) * next()).collect::<Vec<_>>()).collect())
        .collect()
}

#[test]
fn kernel_never_clears_what_the_f64_checker_flags() {
    let checker = checker();
    let robot = checker.robot.clone();
    let mut data = checker.data();
    for mode in [CheckMode::Fast, CheckMode::Exact] {
        let configurations = mixed_configurations(&robot, 20_000, 5);
        let flat: Vec<f64> = configurations.iter().flatten().copied().collect();
        let mut batch = vec![false; configurations.len()];
        collision::check_batch(&checker, &flat, mode, Threads::Count(1), &mut batch).unwrap();
        let (mut only_kernel, mut colliding) = (0, 0);
        for (q, &flagged) in configurations.iter().zip(&batch) {
            let scalar = checker.first_collision(&mut data, q, mode).is_some();
            assert!(flagged || !scalar, "{mode:?}: the kernel cleared a configuration the f64 checker flags: {q:?}");
            assert_eq!(checker.in_collision(&mut data, q, mode), flagged, "{mode:?}: single and batch disagree at {q:?}");
            only_kernel += (flagged && !scalar) as usize;
            colliding += scalar as usize;
        }
        // The kernel may flag a touch more (its f32 radii are 10 µm larger), never much more.
        assert!(only_kernel * 1000 <= configurations.len(), "{mode:?}: {only_kernel} extra flags");
        assert!(colliding > 2000 && colliding < 19_000, "{mode:?}: {colliding} colliding");
    }
}

#[test]
fn clearance_tables_only_certify_pairs_apart() {
    let checker = checker();
    let robot = checker.robot.clone();
    assert!(checker.pair_tables().len() >= 6, "tables for the links across elbow and wrist joints");
    let mut data = checker.data();
    let (mut certified, mut checked) = (0, 0);
    for q in mixed_configurations(&robot, 20_000, 9) {
        let split = robot.arms[0].chain.dof();
        for table in checker.pair_tables() {
            let q_arm = if table.arm == 0 { &q[..split] } else { &q[split..] };
            if table.certifies(q_arm) {
                certified += 1;
                let distance = checker.pair_distance(&mut data, &q, table.a, table.b);
                assert!(distance > 0.0, "certified apart at distance {distance}: {q:?}");
            }
            checked += 1;
        }
    }
    assert!(certified * 10 > checked * 7, "tables certify {certified} of {checked}");
}
