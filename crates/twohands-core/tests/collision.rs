//! The collision model of the shipped robot: sphere cover, ACM, and fast/exact agreement.

use std::path::PathBuf;
use std::sync::Arc;

use twohands_core::collision::{
    self, AcmSettings, AttachedObject, CheckMode, CollisionChecker, DisableReason, MotionCheck, Obstacle, Primitive, SphereModelSettings, TriangleMesh,
};
use twohands_core::math::Frame;
use twohands_core::model::{ArmId, Robot};
use twohands_core::parallel::Threads;

fn shipped() -> Arc<Robot> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../python/twohands/robots/dual_lwa4d");
    Arc::new(Robot::from_files(None, &dir.join("robot.yaml"), &[]).unwrap())
}

fn no_meshes(path: &std::path::Path, _: [f64; 3]) -> twohands_core::Result<TriangleMesh> {
    panic!("the shipped robot has no meshes, asked for {}", path.display())
}

fn checker() -> CollisionChecker {
    let robot = shipped();
    let (bodies, acm, _) =
        collision::build_collision_model(&robot, &SphereModelSettings::default(), &AcmSettings { samples: 5000, seed: 0 }, &no_meshes, None, &[]).unwrap();
    let mut checker = CollisionChecker::build(robot, bodies, acm).unwrap();
    checker.set_obstacles(vec![Obstacle::new("table", Primitive::Box { half: [0.35, 0.5, 0.36] }, Frame::from_translation([0.75, 0.45, 0.36])).unwrap()]);
    checker
}

#[test]
fn acm_disables_adjacent_pairs_and_keeps_the_open_fingers() {
    let checker = checker();
    assert!(checker.scene().acm().count(DisableReason::Adjacent) >= 16);
    // The model holds the jaws open (as a plan moves them): the fingers are apart, and checked.
    assert!(!checker.scene().acm().is_disabled("left_finger_1_link", "left_finger_2_link"));
    assert!(!checker.scene().acm().is_disabled("left_gripper_palm", "right_gripper_palm"));
    assert!(checker.scene().sphere_count() > 20);
}

#[test]
fn home_is_free_and_exact_agrees_with_fast_when_free() {
    let checker = checker();
    let robot = checker.robot();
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
    let robot = checker.robot();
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

/// The checker of [`checker`], with the default scene's cart as well, and optionally a bottle in
/// the left hand, so that held objects take part in the motion checks.
fn scene_checker(holding: bool) -> CollisionChecker {
    let mut checker = checker();
    let mut obstacles = checker.scene().obstacles().to_vec();
    obstacles.push(Obstacle::new("cart", Primitive::Box { half: [0.3, 0.3, 0.3] }, Frame::from_translation([0.2, -0.8, 0.3])).unwrap());
    checker.set_obstacles(obstacles);
    if holding {
        checker
            .attach(ArmId::Left, "bottle", Primitive::Cylinder { radius: 0.035, half_length: 0.1 }, Frame::from_translation([0.0, 0.0, 0.05]), 0.005)
            .unwrap();
    }
    checker
}

/// A planner's three layers over one scene: the object in the left hand, in both (the exchange),
/// in the right hand. Each is made from the shared scene in microseconds: under 1% of building
/// the checker even when the build finds its clearance tables and grids in the process's caches.
#[test]
fn layers_of_held_objects_cost_under_a_percent_of_a_build() {
    let robot = shipped();
    let (bodies, acm, _) =
        collision::build_collision_model(&robot, &SphereModelSettings::default(), &AcmSettings { samples: 5000, seed: 0 }, &no_meshes, None, &[]).unwrap();
    let checker = CollisionChecker::build(robot.clone(), bodies.clone(), acm.clone()).unwrap();
    let mut build = f64::INFINITY;
    for _ in 0..3 {
        let start = std::time::Instant::now();
        std::hint::black_box(CollisionChecker::build(robot.clone(), bodies.clone(), acm.clone()).unwrap());
        build = build.min(start.elapsed().as_secs_f64());
    }
    let bottle = Arc::new(
        AttachedObject::new("bottle", Primitive::Cylinder { radius: 0.035, half_length: 0.1 }, Frame::from_translation([0.0, 0.0, 0.05]), 0.005).unwrap(),
    );
    let mut layer = f64::INFINITY;
    for _ in 0..20 {
        let start = std::time::Instant::now();
        for _ in 0..50 {
            std::hint::black_box(checker.holding(ArmId::Left, bottle.clone()));
        }
        layer = layer.min(start.elapsed().as_secs_f64() / 50.0);
    }
    println!("build {:.2} ms, layer {:.2} us", build * 1e3, layer * 1e6);
    assert!(layer < 0.01 * build, "a layer took {:.1} us, a build {:.2} ms", layer * 1e6, build * 1e3);
    let left = checker.holding(ArmId::Left, bottle.clone());
    assert!(Arc::ptr_eq(left.scene(), checker.scene()), "layers share the scene");
}

/// Layers side by side, checked in one workspace in turn, give what checkers that attach the
/// same objects give, and leave the checker they were made from with empty hands.
#[test]
fn layers_side_by_side_agree_with_attached_objects() {
    let base = scene_checker(false);
    let robot = base.robot().clone();
    let cylinder = Primitive::Cylinder { radius: 0.035, half_length: 0.12 };
    let (in_left, in_right) = (Frame::from_translation([0.0, 0.0, 0.08]), Frame::from_translation([0.0, 0.0, 0.1]));
    let object = |pose: Frame| Arc::new(AttachedObject::new("bottle", cylinder.clone(), pose, 0.005).unwrap());
    let layers = [
        base.holding(ArmId::Left, object(in_left)),
        base.holding(ArmId::Left, object(in_left)).holding(ArmId::Right, object(in_right)),
        base.holding(ArmId::Left, object(in_left)).holding(ArmId::Right, object(in_right)).without(ArmId::Left),
    ];
    let attached: Vec<CollisionChecker> = [(true, false), (true, true), (false, true)]
        .iter()
        .map(|&(left, right)| {
            let mut checker = scene_checker(false);
            if left {
                checker.attach(ArmId::Left, "bottle", cylinder.clone(), in_left, 0.005).unwrap();
            }
            if right {
                checker.attach(ArmId::Right, "bottle", cylinder.clone(), in_right, 0.005).unwrap();
            }
            checker
        })
        .collect();
    let mut shared = base.data();
    let mut own = base.data();
    let mut differs = [0usize; 3];
    for q in mixed_configurations(&robot, 1500, 21) {
        for (k, (layer, reference)) in layers.iter().zip(&attached).enumerate() {
            for mode in [CheckMode::Fast, CheckMode::Exact] {
                let verdict = layer.in_collision(&mut shared, &q, mode);
                assert_eq!(verdict, reference.in_collision(&mut own, &q, mode), "layer {k}, {mode:?} at {q:?}");
                assert_eq!(verdict, reference.first_collision(&mut own, &q, mode).is_some(), "layer {k}, {mode:?} against the f64 checker");
                differs[k] += (verdict != base.in_collision(&mut shared, &q, mode)) as usize;
            }
        }
    }
    // The objects change verdicts (else the comparison above proves nothing).
    assert!(differs.iter().all(|&n| n > 20), "configurations whose verdicts the objects change: {differs:?}");
    assert!(base.attached(ArmId::Left).is_none() && base.attached(ArmId::Right).is_none());
}

/// Both arms at home: the left arm's joints, then the right arm's.
fn both_homes(robot: &Robot) -> Vec<f64> {
    [&robot.arms[0].home[..], &robot.arms[1].home[..]].concat()
}

fn lcg(seed: u64) -> impl FnMut() -> f64 {
    let mut seed = seed;
    move || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[test]
fn motion_checks_equal_checking_every_state() {
    for holding in [false, true] {
        let checker = scene_checker(holding);
        let robot = checker.robot().clone();
        let mut data = checker.data();
        let mut next = lcg(21);
        let home = both_homes(&robot);
        for mode in [CheckMode::Fast, CheckMode::Exact] {
            let (mut hits, mut free, mut scratch) = (0, 0, Vec::new());
            let (mut starts, mut ends, mut expected) = (Vec::new(), Vec::new(), Vec::new());
            for case in 0..300 {
                // Segments from near home outward, of mixed lengths, so that both outcomes occur.
                let scale = [0.2, 0.6, 1.5][case % 3];
                let start: Vec<f64> = home.iter().map(|h| h + scale * 0.3 * (next() - 0.5)).collect();
                let end: Vec<f64> = start.iter().map(|s| s + scale * (next() - 0.5)).collect();
                let step = 0.01;
                let (checked, swept) = collision::check_motion(&checker, &mut data, &start, &end, &MotionCheck::discrete(step, mode), &mut scratch);
                let span = start.iter().zip(&end).map(|(a, b)| (b - a).abs()).fold(0.0, f64::max);
                let steps = (span / step).ceil().max(1.0) as usize;
                let brute = (0..=steps).any(|k| {
                    let t = k as f64 / steps as f64;
                    let q: Vec<f64> = start.iter().zip(&end).map(|(a, b)| a + (b - a) * t).collect();
                    checker.first_collision(&mut data, &q, mode).is_some()
                });
                assert_eq!(swept, brute, "holding {holding}, {mode:?}, case {case}");
                assert!(checked <= steps + 1 && (swept || checked == steps + 1), "{checked} of {} states", steps + 1);
                if brute {
                    hits += 1
                } else {
                    free += 1
                }
                starts.extend_from_slice(&start);
                ends.extend_from_slice(&end);
                expected.push(brute);
            }
            assert!(hits > 40 && free > 40, "holding {holding}, {mode:?}: hits {hits} free {free}");
            for threads in [Threads::Count(1), Threads::All] {
                let mut flags = vec![false; expected.len()];
                collision::check_motions(&checker, &starts, &ends, &MotionCheck::discrete(0.01, mode), threads, &mut flags).unwrap();
                assert_eq!(flags, expected, "holding {holding}, {mode:?}: batched motions disagree");
            }
        }
    }
}

/// Whether any state of the segment collides, checked state by state.
fn brute_motion(checker: &CollisionChecker, data: &mut collision::CheckerData, start: &[f64], end: &[f64], step: f64, mode: CheckMode) -> bool {
    let span = start.iter().zip(end).map(|(a, b)| (b - a).abs()).fold(0.0, f64::max);
    let steps = (span / step).ceil().max(1.0) as usize;
    (0..=steps).any(|k| {
        let t = k as f64 / steps as f64;
        let q: Vec<f64> = start.iter().zip(end).map(|(a, b)| a + (b - a) * t).collect();
        checker.first_collision(data, &q, mode).is_some()
    })
}

/// Segments that move one arm only, runs of them with the other arm held at one configuration
/// (which motion checks place once and check against the world once per run): the same verdicts
/// as checking every state, also when the held arm itself collides, when other checks run in
/// between, when the world changes under a workspace that remembers it free, and when a held
/// object sits in the still hand.
#[test]
fn one_arm_motions_equal_checking_every_state() {
    for holding in [false, true] {
        let mut checker = scene_checker(holding);
        let robot = checker.robot().clone();
        let split = robot.arms[0].chain.dof();
        let mut data = checker.data();
        let mut next = lcg(31);
        let home = both_homes(&robot);
        let (mut scratch, mut hits, mut free, mut still_hits) = (Vec::new(), 0, 0, 0);
        for mode in [CheckMode::Fast, CheckMode::Exact] {
            for run in 0..40 {
                let moving = run % 2;
                let moving_joints = if moving == 0 { 0..split } else { split..home.len() };
                // The still arm, now and then far enough out to meet the table or the cart.
                let spread = if run % 5 == 4 { 2.5 } else { 0.6 };
                let held: Vec<f64> = home.iter().map(|h| h + spread * (next() - 0.5)).collect();
                for _ in 0..8 {
                    let mut start = held.clone();
                    let mut end = held.clone();
                    for j in moving_joints.clone() {
                        start[j] = home[j] + 0.8 * (next() - 0.5);
                        end[j] = start[j] + 1.2 * (next() - 0.5);
                    }
                    let (_, swept) = collision::check_motion(&checker, &mut data, &start, &end, &MotionCheck::discrete(0.01, mode), &mut scratch);
                    let brute = brute_motion(&checker, &mut data, &start, &end, 0.01, mode);
                    assert_eq!(swept, brute, "holding {holding}, {mode:?}, run {run}");
                    if brute {
                        hits += 1
                    } else {
                        free += 1
                    }
                    let still_only = checker.first_collision(&mut data, &[&held[..split], &start[split..]].concat(), mode).is_some() && moving == 1;
                    still_hits += still_only as usize;
                    // A check elsewhere in between moves both arms in the workspace's kernel.
                    if next() < 0.5 {
                        let elsewhere: Vec<f64> = home.iter().map(|h| h + 0.6 * (next() - 0.5)).collect();
                        checker.in_collision(&mut data, &elsewhere, mode);
                    }
                }
            }
        }
        assert!(hits > 60 && free > 60 && still_hits > 0, "holding {holding}: hits {hits} free {free} still arm hits {still_hits}");
        // A run proven free, then a box where the still arm's hand is: the same workspace must
        // not trust what it remembers of the old world.
        let held: Vec<f64> = home.clone();
        let mut start = held.clone();
        let mut end = held.clone();
        start[0] += 0.1;
        end[0] -= 0.1;
        let (_, before) = collision::check_motion(&checker, &mut data, &start, &end, &MotionCheck::discrete(0.01, CheckMode::Fast), &mut scratch);
        assert!(!before, "home moves must be free");
        let hand = checker
            .world_spheres(&mut data, &held)
            .into_iter()
            .find(|(name, _, _)| name.starts_with("right_gripper_palm"))
            .expect("the right palm has spheres")
            .1;
        let mut obstacles = checker.scene().obstacles().to_vec();
        obstacles.push(Obstacle::new("post", Primitive::Box { half: [0.05; 3] }, Frame::from_translation([hand.x, hand.y, hand.z])).unwrap());
        checker.set_obstacles(obstacles);
        let (_, after) = collision::check_motion(&checker, &mut data, &start, &end, &MotionCheck::discrete(0.01, CheckMode::Fast), &mut scratch);
        assert!(after, "holding {holding}: a box on the still hand went unseen");
    }
}

/// Single checks that hold one arm at one configuration while the other moves, as collision-free
/// IK does (the workspace then checks the held arm once): the f64 checker's verdicts, with batches,
/// motions and changes of the world in between, in both modes, with and without a held object.
#[test]
fn single_checks_holding_one_arm_agree_with_the_f64_checker() {
    for holding in [false, true] {
        let mut checker = scene_checker(holding);
        let robot = checker.robot().clone();
        let split = robot.arms[0].chain.dof();
        let mut data = checker.data();
        let mut next = lcg(41);
        let home = both_homes(&robot);
        let (mut hits, mut free, mut scratch) = (0, 0, Vec::new());
        for mode in [CheckMode::Fast, CheckMode::Exact] {
            for run in 0..60 {
                let held_arm = run % 2;
                let spread = if run % 4 == 3 { 2.5 } else { 0.8 };
                let held: Vec<f64> = home.iter().map(|h| h + spread * (next() - 0.5)).collect();
                for k in 0..25 {
                    let mut q = held.clone();
                    let moving = if held_arm == 0 { split..q.len() } else { 0..split };
                    for j in moving {
                        q[j] = home[j] + 2.0 * (next() - 0.5);
                    }
                    let fast = checker.in_collision(&mut data, &q, mode);
                    let reference = checker.first_collision(&mut data, &q, mode).is_some();
                    assert_eq!(fast, reference, "holding {holding}, {mode:?}, run {run}, check {k}");
                    if reference {
                        hits += 1
                    } else {
                        free += 1
                    }
                    match k % 9 {
                        // Other kernel work in between moves both arms in the workspace.
                        4 => {
                            let mut out = [false; 3];
                            let batch: Vec<f64> = (0..3 * home.len()).map(|i| home[i % home.len()] + 0.5 * (next() - 0.5)).collect();
                            collision::check_batch(&checker, &batch, mode, Threads::Count(1), &mut out).unwrap();
                        }
                        7 => {
                            let end: Vec<f64> = q.iter().map(|v| v + 0.2 * (next() - 0.5)).collect();
                            collision::check_motion(&checker, &mut data, &q, &end, &MotionCheck::discrete(0.01, mode), &mut scratch);
                        }
                        _ => {}
                    }
                }
            }
        }
        assert!(hits > 300 && free > 300, "holding {holding}: hits {hits} free {free}");
        // The left arm proven free at home; a batch places it elsewhere; then the right arm
        // reaches into it at home: the workspace must place the left arm again to see that.
        let touching = (0..20_000).find_map(|_| {
            let mut q = home.clone();
            for j in split..q.len() {
                q[j] = home[j] + 2.5 * (next() - 0.5);
            }
            // Only contacts across the arms, so that nothing else could flag it.
            let pairs = checker.all_collisions(&mut data, &q, CheckMode::Exact);
            let across = |&(a, b): &(collision::Part, collision::Part)| {
                let (a, b) = (checker.part_name(a), checker.part_name(b));
                (a.starts_with("left_") && b.starts_with("right_")) || (a.starts_with("right_") && b.starts_with("left_"))
            };
            (!pairs.is_empty() && pairs.iter().all(across)).then_some(q)
        });
        let touching = touching.expect("a right arm configuration that reaches into the left arm at home");
        assert!(!checker.in_collision(&mut data, &home, CheckMode::Fast));
        // A motion of the left arm elsewhere, in the same workspace (which remembers the right
        // arm, still there, but not the left one).
        let (mut elsewhere, mut further) = (home.clone(), home.clone());
        for (j, turn) in [(0, 1.5), (1, 0.8), (3, 1.0)] {
            elsewhere[j] += turn;
            further[j] += turn + 0.1;
        }
        collision::check_motion(&checker, &mut data, &elsewhere, &further, &MotionCheck::discrete(0.01, CheckMode::Fast), &mut scratch);
        assert!(checker.in_collision(&mut data, &touching, CheckMode::Fast), "holding {holding}: the left arm was not placed again");
        // Proven free, then a box around the held arm's hand.
        assert!(!checker.in_collision(&mut data, &home, CheckMode::Fast));
        let hand = checker
            .world_spheres(&mut data, &home)
            .into_iter()
            .find(|(name, _, _)| name.starts_with("left_gripper_palm"))
            .expect("the left palm has spheres")
            .1;
        let mut obstacles = checker.scene().obstacles().to_vec();
        obstacles.push(Obstacle::new("post", Primitive::Box { half: [0.05; 3] }, Frame::from_translation([hand.x, hand.y, hand.z])).unwrap());
        checker.set_obstacles(obstacles);
        assert!(checker.in_collision(&mut data, &home, CheckMode::Fast), "holding {holding}: a box on the held hand went unseen");
    }
}

/// A lane that a sweep leaves free proves every configuration of its stretch free, including
/// configurations between the segment's states (the bound is on the whole joint box).
#[test]
fn swept_lanes_only_clear_stretches_without_collisions() {
    for holding in [false, true] {
        let checker = scene_checker(holding);
        let (cleared, mean_half_width) = check_swept_lanes(&checker);
        println!("holding {holding}: {cleared} lanes cleared, mean half-width {mean_half_width:.3}");
        if holding {
            // The held object's bound keeps most of these stretches open (and the wide ones
            // all): the test below aims at the stretches where only that bound matters.
            assert!(cleared > 200, "holding: only {cleared} lanes cleared");
        } else {
            assert!(cleared > 600, "only {cleared} lanes cleared");
            assert!(mean_half_width > 0.01, "cleared stretches are too narrow to test the bound");
        }
    }
}

/// Sweeps random stretches and checks every cleared one at random configurations of its joint
/// box; returns the lanes cleared and their mean half-width.
fn check_swept_lanes(checker: &CollisionChecker) -> (usize, f64) {
    let robot = checker.robot().clone();
    let mut data = checker.data();
    let mut next = lcg(5);
    let home = both_homes(&robot);
    let (mut cleared, mut widths) = (0, 0.0);
    for _ in 0..1000 {
        let start: Vec<f64> = home.iter().map(|h| h + 0.8 * (next() - 0.5)).collect();
        let end: Vec<f64> = start.iter().map(|s| s + 0.4 * (next() - 0.5)).collect();
        let middles: Vec<f64> = (0..8).map(|_| next()).collect();
        let halves: Vec<f64> = (0..8).map(|_| 0.3 * next() * next()).collect();
        let open = sweep_lanes(checker, &mut data, &start, &end, &middles, &halves);
        for l in (0..8).filter(|l| open >> l & 1 == 0) {
            cleared += 1;
            widths += halves[l];
            for _ in 0..20 {
                // Any point of the joint box around the middle, not only on the segment.
                // Mostly corners of the box, where the links move farthest.
                let q: Vec<f64> = (0..checker.dof())
                    .map(|j| start[j] + (end[j] - start[j]) * middles[l] + (end[j] - start[j]).abs() * halves[l] * if next() < 0.5 { -1.0 } else { 1.0 })
                    .collect();
                assert!(checker.first_collision(&mut data, &q, CheckMode::Fast).is_none(), "cleared lane collides at {q:?}");
            }
        }
    }
    (cleared, widths / cleared.max(1) as f64)
}

/// Sweeps lane `l` of the segment `start`→`end` over the joint box centred at `middles[l]` (a
/// fraction of the segment), of half-width `halves[l]` (a fraction of each joint's motion);
/// returns the mask of lanes the kernel leaves open (a lane outside it is certified free).
fn sweep_lanes(checker: &CollisionChecker, data: &mut collision::CheckerData, start: &[f64], end: &[f64], middles: &[f64], halves: &[f64]) -> u64 {
    let mut sweep = checker.lane_model().sweep(checker.held().lanes(), data, start, end, CheckMode::Fast);
    let lanes = &mut sweep.data().lanes;
    lanes.half_width = twohands_core::vector::Lanes(std::array::from_fn(|l| halves[l] as f32));
    for j in 0..checker.dof() {
        lanes.q[j] = twohands_core::vector::Lanes(std::array::from_fn(|l| (start[j] + (end[j] - start[j]) * middles[l]) as f32));
    }
    let verdict = sweep.check(false);
    (verdict.definite | verdict.suspect | verdict.open).into()
}

/// Sweeps whose joint box holds a configuration where only a held ball collides (with the
/// table, the cart, the torso or the other arm), found at the edge of that contact, while the
/// box's middle is free: the widening of the ball's bound over the box (its sweep margin) is what
/// keeps such a lane open, and none may be cleared. The ball is its own bound, and it is held
/// 25 cm beyond the TCP so that the gripper's own margin seldom reaches what it touches.
#[test]
fn swept_lanes_keep_open_boxes_where_only_the_held_object_collides() {
    let mut checker = scene_checker(false);
    checker.attach(ArmId::Left, "ball", Primitive::Sphere { radius: 0.04 }, Frame::from_translation([0.0, 0.0, 0.25]), 0.005).unwrap();
    let robot = checker.robot().clone();
    let mut data = checker.data();
    let mut next = lcg(17);
    let home = both_homes(&robot);
    let only_the_ball = |data: &mut collision::CheckerData, q: &[f64]| {
        let pairs = checker.all_collisions(data, q, CheckMode::Fast);
        !pairs.is_empty() && pairs.iter().all(|(a, b)| matches!(a, collision::Part::Object(_)) || matches!(b, collision::Part::Object(_)))
    };
    let (mut contacts, mut tested) = (0, 0);
    for _ in 0..400_000 {
        if contacts == 300 {
            break;
        }
        let contact: Vec<f64> = home.iter().map(|h| h + 2.0 * (next() - 0.5)).collect();
        if !only_the_ball(&mut data, &contact) {
            continue;
        }
        // Out of the contact along `motion`, to the last configuration that still touches.
        let motion: Vec<f64> = contact.iter().map(|_| 0.4 * (next() - 0.5)).collect();
        let at = |t: f64| -> Vec<f64> { contact.iter().zip(&motion).map(|(c, m)| c + m * t).collect() };
        let Some(free) = (1..=10).map(|k| k as f64 * 0.1).find(|&t| checker.first_collision(&mut data, &at(t), CheckMode::Fast).is_none()) else { continue };
        let (mut touching, mut clear) = (0.0, free);
        for _ in 0..40 {
            let t = 0.5 * (touching + clear);
            if only_the_ball(&mut data, &at(t)) {
                touching = t;
            } else {
                clear = t;
            }
        }
        if !only_the_ball(&mut data, &at(touching)) {
            continue;
        }
        contacts += 1;
        // The segment `motion` long with the edge of the contact at its middle; each lane's box
        // is centred `offset` beyond the edge, on the free side, and is just wide enough to hold it.
        let start = at(touching - 0.5);
        let end = at(touching + 0.5);
        let offsets: Vec<f64> = (0..8).map(|_| 0.3 * next() * next()).collect();
        let middles: Vec<f64> = offsets.iter().map(|o| 0.5 + o).collect();
        let halves: Vec<f64> = offsets.iter().map(|o| o * 1.01).collect();
        let open = sweep_lanes(&checker, &mut data, &start, &end, &middles, &halves);
        for l in 0..8 {
            if checker.first_collision(&mut data, &at(touching + offsets[l]), CheckMode::Fast).is_some() {
                continue;
            }
            tested += 1;
            assert!(
                open >> l & 1 == 1,
                "a lane whose box holds a contact of the held ball alone was cleared: box from {start:?} to {end:?} at {}, half-width {}",
                middles[l],
                halves[l]
            );
        }
    }
    println!("{contacts} contacts of the held ball alone, {tested} boxes with a free middle");
    assert!(contacts == 300 && tested > 1000, "{contacts} contacts, {tested} boxes tested");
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
        .map(|_| {
            robot
                .arms
                .iter()
                .flat_map(|arm| {
                    (0..arm.chain.dof())
                        .map(|j| arm.chain.sample_lower[j] + (arm.chain.sample_upper[j] - arm.chain.sample_lower[j]) * next())
                        .collect::<Vec<_>>()
                })
                .collect()
        })
        .collect()
}

#[test]
fn kernel_never_clears_what_the_f64_checker_flags() {
    let checker = checker();
    let robot = checker.robot().clone();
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
    let robot = checker.robot().clone();
    assert!(checker.scene().pair_tables().len() >= 6, "tables for the links across elbow and wrist joints");
    let mut data = checker.data();
    let (mut certified, mut checked) = (0, 0);
    for q in mixed_configurations(&robot, 20_000, 9) {
        let split = robot.arms[0].chain.dof();
        for table in checker.scene().pair_tables() {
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

/// In a sweep, a table certifies a lane only if the pair is apart over the lane's whole joint box;
/// without one, the lane path agrees with the scalar lookup.
#[test]
fn swept_clearance_tables_only_certify_pairs_apart_over_the_box() {
    use twohands_core::vector::{Lanes, LANES};
    let checker = checker();
    let robot = checker.robot().clone();
    let split = robot.arms[0].chain.dof();
    let mut data = checker.data();
    let mut next = lcg(17);
    let (mut swept, mut boxes) = (0, 0);
    let configurations = mixed_configurations(&robot, 4000, 3);
    for block in configurations.chunks(LANES) {
        let rates: Vec<f32> = (0..checker.dof()).map(|_| (0.5 * next()) as f32).collect();
        let half_width = Lanes(std::array::from_fn(|_| (0.4 * next() * next()) as f32));
        for table in checker.scene().pair_tables() {
            let range = if table.arm == 0 { 0..split } else { split..checker.dof() };
            let q_arm: Vec<Lanes> = range.clone().map(|j| Lanes(std::array::from_fn(|l| block[l % block.len()][j] as f32))).collect();
            let single = table.certifies_lanes(&q_arm, None).bits();
            let sweep = table.certifies_lanes(&q_arm, Some((&half_width, &rates[range.clone()]))).bits();
            for l in 0..LANES {
                let q = &block[l % block.len()];
                let q32: Vec<f64> = q.iter().map(|&x| x as f32 as f64).collect();
                assert_eq!(single >> l & 1 == 1, table.certifies(&q32[range.clone()]), "lane and scalar lookups disagree");
                boxes += 1;
                if sweep >> l & 1 == 0 {
                    continue;
                }
                swept += 1;
                for _ in 0..10 {
                    // Corners of the box, where the links move farthest.
                    let p: Vec<f64> =
                        q32.iter().zip(&rates).map(|(x, r)| x + (*r as f64) * half_width.0[l] as f64 * if next() < 0.5 { -1.0 } else { 1.0 }).collect();
                    let distance = checker.pair_distance(&mut data, &p, table.a, table.b);
                    assert!(distance > 0.0, "swept certification of a pair at distance {distance}");
                }
            }
        }
    }
    assert!(swept * 2 > boxes, "sweeps certify {swept} of {boxes}");
}

/// A continuous joint far from zero (turned ten million times, where f32 steps by 4 rad): the kernel takes
/// its value modulo 2π, so f32 keeps its precision and never clears a collision the f64 checker
/// finds.
#[test]
fn continuous_joints_far_from_zero_are_checked_modulo_a_turn() {
    let mut robot = (*shipped()).clone();
    robot.arms[0].chain.joints[6].continuous = true;
    robot.arms[0].chain.joints[4].continuous = true;
    let robot = Arc::new(robot);
    let (bodies, acm, _) =
        collision::build_collision_model(&robot, &SphereModelSettings::default(), &AcmSettings { samples: 5000, seed: 0 }, &no_meshes, None, &[]).unwrap();
    let mut checker = CollisionChecker::build(robot.clone(), bodies, acm).unwrap();
    checker.set_obstacles(vec![Obstacle::new("table", Primitive::Box { half: [0.35, 0.5, 0.36] }, Frame::from_translation([0.75, 0.45, 0.36])).unwrap()]);
    let turns = std::f64::consts::TAU * 10_000_000.0;
    assert_checked_modulo_a_turn(&checker, &[(4, turns), (6, -turns)]);
}

/// Revolute joints with limits, given values a whole turn outside them: the links are where they
/// were, and the kernel checks them there, in single checks and batches. Farther out a value is
/// refused, naming it and the joint.
#[test]
fn limited_joints_a_turn_outside_their_limits_are_checked_where_their_links_are() {
    let checker = checker();
    let turn = std::f64::consts::TAU;
    assert_checked_modulo_a_turn(&checker, &[(0, turn), (3, -turn), (9, turn)]);
    let mut q = both_homes(checker.robot());
    q[2] = 1e7 * turn;
    let error = collision::check_batch(&checker, &q, CheckMode::Fast, Threads::Count(1), &mut [false]).unwrap_err().to_string();
    assert!(error.contains("configurations[0, 2]") && error.contains("more than a turn outside") && error.contains("left_arm_3_joint"), "{error}");
    let error = checker.scene().check_configuration(&q).unwrap_err().to_string();
    assert!(error.contains("q[2]"), "{error}");
    q[2] = checker.robot().arms[0].chain.upper[2] + 6.0;
    checker.scene().check_configuration(&q).unwrap();
}

/// Obstacles kilometres across (a floor as a box, its top among the arms): the kernel's f32
/// round-off grows with them, and the kernel still never clears a contact the f64 checker finds.
#[test]
fn huge_obstacles_are_checked_as_exactly_as_small_ones() {
    let mut checker = checker();
    let robot = checker.robot().clone();
    let configurations = mixed_configurations(&robot, 4000, 21);
    for half in [1.0, 1e3, 1e5, 1e6] {
        checker.set_obstacles(vec![Obstacle::new("floor", Primitive::Box { half: [half; 3] }, Frame::from_translation([0.0, 0.0, 0.5 - half])).unwrap()]);
        let mut data = checker.data();
        let rows: Vec<f64> = configurations.concat();
        let mut batch = vec![false; configurations.len()];
        collision::check_batch(&checker, &rows, CheckMode::Fast, Threads::Count(1), &mut batch).unwrap();
        let mut touching = 0;
        for (q, flagged) in configurations.iter().zip(&batch) {
            let truth = checker.first_collision(&mut data, q, CheckMode::Exact).is_some();
            touching += truth as usize;
            assert!(!truth || (*flagged && checker.in_collision(&mut data, q, CheckMode::Exact)), "a floor {half} m across cleared at {q:?}");
        }
        assert!(touching > 1000, "{touching} configurations touch the floor");
    }
}

/// A robot far from the world's origin (its arms' bases moved together, the torso left behind):
/// the kernel's f32 coordinates round in proportion, and it still never clears a contact between
/// the arms that the f64 checker finds.
#[test]
fn robots_far_from_the_origin_are_checked_as_exactly_as_near_ones() {
    for distance in [0.0, 1e2, 1e4] {
        let mut robot = (*shipped()).clone();
        for arm in &mut robot.arms {
            arm.chain.base_pose.translation += nalgebra::Vector3::new(distance, 0.6 * distance, 0.0);
        }
        let robot = Arc::new(robot);
        let (bodies, acm, _) =
            collision::build_collision_model(&robot, &SphereModelSettings::default(), &AcmSettings { samples: 2000, seed: 0 }, &no_meshes, None, &[]).unwrap();
        let checker = CollisionChecker::build(robot.clone(), bodies, acm).unwrap();
        let mut data = checker.data();
        let (mut touching, mut cleared) = (0, 0);
        for q in mixed_configurations(&robot, 4000, 23) {
            if checker.first_collision(&mut data, &q, CheckMode::Exact).is_some() {
                touching += 1;
                cleared += !checker.in_collision(&mut data, &q, CheckMode::Exact) as usize;
            }
        }
        println!("{distance} m: {touching} touching, {cleared} cleared");
        assert!(touching > 500 && cleared == 0, "{distance} m away: {cleared} of {touching} contacts cleared");
    }
}

/// Configurations with joints shifted by `shifts` (joint, offset by whole turns) collide where
/// the unshifted ones do, for the kernel (single checks and batches: never clearing a collision,
/// and agreeing on 99%) and for the f64 checker (always).
fn assert_checked_modulo_a_turn(checker: &CollisionChecker, shifts: &[(usize, f64)]) {
    let mut data = checker.data();
    let (mut colliding, mut agree) = (0, 0);
    let configurations = mixed_configurations(checker.robot(), 5000, 13);
    let mut far_rows = Vec::new();
    for q in &configurations {
        let mut far = q.clone();
        for &(joint, offset) in shifts {
            far[joint] += offset;
        }
        let truth = checker.first_collision(&mut data, q, CheckMode::Fast).is_some();
        let kernel = checker.in_collision(&mut data, &far, CheckMode::Fast);
        assert!(kernel || !truth, "cleared a collision at {far:?}");
        // The f64 checker looks its clearance tables up with the joints wrapped, too.
        assert_eq!(checker.first_collision(&mut data, &far, CheckMode::Fast).is_some(), truth, "f64 checker at {far:?}");
        colliding += truth as usize;
        agree += (kernel == truth) as usize;
        far_rows.extend(far);
    }
    println!("{colliding} colliding, {agree} agree");
    assert!(colliding > 500 && agree * 100 >= configurations.len() * 99, "{colliding} colliding, {agree} agree");
    let mut batch = vec![false; configurations.len()];
    collision::check_batch(checker, &far_rows, CheckMode::Fast, Threads::Count(1), &mut batch).unwrap();
    for (q, flagged) in configurations.iter().zip(&batch) {
        assert!(*flagged || checker.first_collision(&mut data, q, CheckMode::Fast).is_none(), "a batch cleared a collision at {q:?} shifted");
    }
}

/// A concave world mesh (a shelf of six thin boards) gets a distance grid, and checks against it
/// agree with checks against the same boards as boxes: the boards are too thin to hold a link, so
/// surface and solid contact coincide.
#[test]
fn world_mesh_with_grid_agrees_with_its_boxes() {
    let boards = [
        ([0.02, 0.8, 0.9], [0.85, 0.0, 0.75]),
        ([0.35, 0.02, 0.9], [0.675, 0.4, 0.75]),
        ([0.35, 0.02, 0.9], [0.675, -0.4, 0.75]),
        ([0.35, 0.8, 0.02], [0.675, 0.0, 0.3]),
        ([0.35, 0.8, 0.02], [0.675, 0.0, 0.75]),
        ([0.35, 0.8, 0.02], [0.675, 0.0, 1.2]),
    ];
    let (mut vertices, mut triangles) = (Vec::new(), Vec::new());
    for (size, centre) in boards {
        let base = vertices.len() as u32;
        for corner in 0..8 {
            vertices.push(std::array::from_fn(|i| centre[i] + if corner >> i & 1 == 0 { -size[i] / 2.0 } else { size[i] / 2.0 }));
        }
        for [a, b, c] in [[0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6], [0, 1, 4], [1, 5, 4], [2, 6, 3], [3, 6, 7], [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5]] {
            triangles.push([base + a, base + b, base + c]);
        }
    }
    let mesh = TriangleMesh::new(vertices, triangles);
    let mut with_mesh = checker();
    with_mesh.set_obstacles(vec![Obstacle::new("shelf", Primitive::Mesh(Arc::new(mesh)), Frame::from_translation([0.0, 0.0, 0.0])).unwrap()]);
    assert!(with_mesh.scene().obstacles()[0].grid.is_some(), "a world mesh gets a distance grid");
    let mut with_boxes = checker();
    with_boxes.set_obstacles(
        boards
            .iter()
            .enumerate()
            .map(|(i, (size, centre))| {
                Obstacle::new(&format!("board {i}"), Primitive::Box { half: size.map(|s| s / 2.0) }, Frame::from_translation(*centre)).unwrap()
            })
            .collect(),
    );
    let configurations: Vec<f64> = mixed_configurations(with_mesh.robot(), 3000, 29).concat();
    let count = configurations.len() / with_mesh.dof();
    let run = |checker: &CollisionChecker, mode| {
        let mut flags = vec![false; count];
        collision::check_batch(checker, &configurations, mode, Threads::All, &mut flags).unwrap();
        flags
    };
    let (mesh_fast, mesh_exact, boxes_exact) = (run(&with_mesh, CheckMode::Fast), run(&with_mesh, CheckMode::Exact), run(&with_boxes, CheckMode::Exact));
    let differ = mesh_exact.iter().zip(&boxes_exact).filter(|(m, b)| m != b).count();
    assert_eq!(differ, 0, "exact checks against the mesh and against its boxes disagree on {differ} of {count} configurations");
    assert!(mesh_exact.iter().zip(&mesh_fast).all(|(e, f)| !e || *f), "fast mode missed a contact with the mesh");
    let hits = mesh_exact.iter().filter(|h| **h).count();
    assert!(hits > 300 && hits < count - 300, "{hits} of {count} in contact");
}

#[test]
fn new_obstacles_keep_the_held_objects() {
    let mut checker = checker();
    checker.attach(ArmId::Right, "ball", Primitive::Sphere { radius: 0.01 }, Frame::from_translation([0.0, 0.0, 0.3]), 0.005).unwrap();
    checker.set_obstacles(vec![]);
    assert_eq!(checker.attached(ArmId::Right).map(|o| o.name.clone()), Some("ball".to_string()));
    assert!(checker.attached(ArmId::Left).is_none());
}

#[test]
fn an_object_moved_to_another_grasp_is_the_object_fitted_there() {
    let shape = Primitive::Cylinder { radius: 0.035, half_length: 0.14 };
    let base = collision::AttachedObject::new("bottle", shape.clone(), Frame::from_translation([0.0, 0.0, 0.1]), 0.005).unwrap();
    let at = Frame::from_xyz_rpy([0.02, -0.01, 0.12], [0.3, -1.2, 0.7]);
    let moved = base.held_at(at);
    let fitted = collision::AttachedObject::new("bottle", shape, at, 0.005).unwrap();
    assert_eq!(moved.spheres.len(), fitted.spheres.len());
    for (m, f) in moved.spheres.iter().zip(&fitted.spheres) {
        assert!((m.centre - f.centre).norm() < 1e-9 && (m.radius - f.radius).abs() < 1e-12, "{m:?} vs {f:?}");
    }
    let (mp, fp) = (moved.parry.1, fitted.parry.1);
    assert!((mp.translation - fp.translation).norm() < 1e-9 && (mp.rotation - fp.rotation).norm() < 1e-9);
    assert!((moved.bound.centre - fitted.bound.centre).norm() < 1e-9);
    // And the checker agrees on both, configuration by configuration.
    let robot = shipped();
    let plain = checker();
    let (a, b) = (plain.holding(ArmId::Left, Arc::new(moved)), plain.holding(ArmId::Left, Arc::new(fitted)));
    let (mut da, mut db) = (a.data(), b.data());
    for q in mixed_configurations(&robot, 400, 5) {
        assert_eq!(a.in_collision(&mut da, &q, CheckMode::Exact), b.in_collision(&mut db, &q, CheckMode::Exact));
    }
}

/// The closed fingers a holding hand carries sit where the model's own kinematics put the finger
/// links with the jaws at the grasp width: every corner of each finger box, placed by the URDF
/// chain with the finger joints closed, lies in the closed fingers' spheres, in the TCP frame.
#[test]
fn closed_fingers_cover_the_finger_links_at_the_grasp_width() {
    let checker = checker();
    let robot = checker.robot().clone();
    let model = &robot.model;
    for arm in ArmId::BOTH {
        let arm_model = robot.arm_by_id(arm);
        let gripper = arm_model.gripper.as_ref().unwrap();
        for width in [0.0, 0.03, 0.07] {
            let fingers = checker.scene().closed_fingers(arm, width).unwrap();
            assert_eq!(fingers.parts.len(), 2, "two finger boxes move as the jaws close");
            let mut q = robot.full_configuration(None, None).unwrap();
            for (&joint, value) in gripper.finger_joints.iter().zip(gripper.finger_values(width)) {
                q[model.joints[joint].q_index.unwrap()] = value;
            }
            let mut poses = Vec::new();
            model.link_poses(&q, &mut poses).unwrap();
            let tcp_inverse = poses[model.link_id(&arm_model.tcp_link).unwrap()].inverse();
            let mut centres = Vec::new();
            for &joint in &gripper.finger_joints {
                let link = model.joints[joint].child_link;
                let geometry = &model.links[link].collision[0];
                let twohands_core::model::Shape::Box { size } = geometry.shape else { panic!("finger boxes") };
                let in_tcp = tcp_inverse.compose(&poses[link]).compose(&geometry.origin);
                centres.push(in_tcp.translation);
                for corner in 0..8 {
                    let local = nalgebra::Vector3::from_fn(|i, _| if corner >> i & 1 == 0 { -size[i] / 2.0 } else { size[i] / 2.0 });
                    let p = in_tcp.transform_point(&local);
                    assert!(fingers.spheres.iter().any(|s| (s.centre - p).norm() <= s.radius + 1e-9), "{arm:?} width {width}: corner {p:?} uncovered");
                }
            }
            // The finger boxes' inner faces stand `width` apart.
            let gap = (centres[0] - centres[1]).norm() - 0.015;
            assert!((gap - width).abs() < 1e-9, "{arm:?}: inner faces {gap} apart at width {width}");
            assert!(fingers.parts.iter().all(|(_, pose)| centres.iter().any(|c| (pose.translation - c).norm() < 1e-9)));
        }
    }
}

/// A held object kept clear by a clearance collides with the other arm exactly where the other
/// arm comes closer than the clearance (measured on the true object), and no longer with the
/// world or its holder's arm, which stand still around it.
#[test]
fn a_held_object_kept_clear_keeps_the_other_arm_that_far_off() {
    use twohands_core::kinematics::{forward_kinematics, ChainData};
    let table = checker();
    let mut plain = table.clone();
    plain.set_obstacles(vec![]);
    let robot = plain.robot().clone();
    let mut q = robot.arms[0].home.clone();
    q.extend_from_slice(&robot.arms[1].home);
    let tcp = |arm: usize| {
        let chain = &robot.arms[arm].chain;
        let mut data = ChainData::new(chain);
        forward_kinematics(chain, &mut data, &q[arm * 7..arm * 7 + 7]);
        data.tcp
    };
    let (left_tcp, right_tcp) = (tcp(0), tcp(1));
    let mut measured = 0;
    // A ball in the left hand, placed in front of the right hand's fingers at several distances.
    for reach in [0.03, 0.05, 0.08] {
        let at_world = right_tcp.transform_point(&nalgebra::Vector3::new(0.0, 0.0, reach));
        let object = AttachedObject::new(
            "ball",
            Primitive::Sphere { radius: 0.01 },
            Frame::from_translation(left_tcp.inverse().transform_point(&at_world).into()),
            0.002,
        )
        .unwrap();
        // The ball's distance to the right arm, measured with parry on each placed part.
        let right = &robot.arms[1].chain;
        let mut chain_data = ChainData::new(right);
        forward_kinematics(right, &mut chain_data, &q[7..]);
        let ball = parry3d_f64::shape::Ball::new(0.01);
        let ball_pose = collision::parry_pose(&Frame::from_translation(at_world.into()));
        let distance = plain
            .scene()
            .moving()
            .iter()
            .filter(|m| m.arm == 1)
            .flat_map(|m| m.parry_parts.iter().map(move |(shape, local)| (m.joint, shape, local)))
            .map(|(joint, shape, local)| {
                let pose = collision::parry_pose(&chain_data.joint_frames[joint].compose(local));
                parry3d_f64::query::distance(&ball_pose, &ball, &pose, shape.as_ref()).unwrap().distance
            })
            .fold(f64::INFINITY, f64::min);
        if distance < 0.002 {
            continue;
        }
        measured += 1;
        for (clearance, collides) in [(distance - 0.001, false), (distance + 0.001, true)] {
            let kept_clear = plain.holding(ArmId::Left, Arc::new(object.kept_clear_by(clearance)));
            let mut data = kept_clear.data();
            for mode in [CheckMode::Exact, CheckMode::Fast] {
                if mode == CheckMode::Fast && !collides {
                    continue; // the sphere models may refuse what is just clear
                }
                assert_eq!(kept_clear.in_collision(&mut data, &q, mode), collides, "{reach} m: {distance} m off, clearance {clearance} m, {mode:?}");
            }
        }
    }
    assert!(measured >= 2, "the ball came nearest the right arm {measured} times");
    // Sunk in the table (the world), the kept-clear ball is not checked against it.
    let below = left_tcp.inverse().transform_point(&nalgebra::Vector3::new(0.75, 0.45, 0.5));
    let sunk = AttachedObject::new("ball", Primitive::Sphere { radius: 0.01 }, Frame::from_translation(below.into()), 0.002).unwrap();
    let (mut plain_data, kept) = (table.data(), table.holding(ArmId::Left, Arc::new(sunk.kept_clear_by(0.005))));
    assert!(table.holding(ArmId::Left, Arc::new(sunk)).in_collision(&mut plain_data, &q, CheckMode::Exact));
    assert!(!kept.in_collision(&mut kept.data(), &q, CheckMode::Exact));
}
