//! The collision kernel in Rust, without Python: the motions of `benches/bench_collision.py`
//! (default robot, table and cart, segments between free configurations at a 0.01 rad step),
//! single checks, the kernel alone (on a segment's states, on unrelated configurations, and its
//! forward kinematics), and batches, on one thread; each figure is the best of `REPS`
//! repeats (default 7; `MREPS` and `SREPS` set the motions' and single checks' own, which is
//! handy under `perf record`; `STEP` sets the motions' step, 0.01 rad by default). Compare two
//! builds by running them in turn, several times, on a quiet machine.
//! Run: `cargo bench -p twohands-core --bench collision_kernel [-- SEGMENTS LENGTH]`.
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use twohands_core::collision::{self, AcmSettings, CheckMode, CollisionChecker, MotionCheck, Obstacle, Primitive, SphereModelSettings, TriangleMesh};
use twohands_core::math::Frame;
use twohands_core::model::{ArmId, Robot};
use twohands_core::parallel::Threads;

fn no_meshes(path: &std::path::Path, _: [f64; 3]) -> twohands_core::Result<TriangleMesh> {
    panic!("no meshes {}", path.display())
}

fn main() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../python/twohands/robots/dual_lwa4d");
    let robot = Arc::new(Robot::from_files(None, &dir.join("robot.yaml"), &[]).unwrap());
    let (bodies, acm, _) = collision::build_collision_model(&robot, &SphereModelSettings::default(), &AcmSettings::default(), &no_meshes, None, &[]).unwrap();
    let build_start = Instant::now();
    let mut checker = CollisionChecker::build(robot.clone(), bodies.clone(), acm.clone()).unwrap();
    let first_build = build_start.elapsed().as_secs_f64();
    checker.set_obstacles(vec![
        Obstacle::new("table", Primitive::Box { half: [0.35, 0.5, 0.36] }, Frame::from_translation([0.75, 0.45, 0.36])).unwrap(),
        Obstacle::new("cart", Primitive::Box { half: [0.25, 0.2, 0.3] }, Frame::from_translation([0.15, -0.8, 0.3])).unwrap(),
    ]);
    let n = checker.dof();
    let mut seed = 5u64;
    let mut next = move || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let (lower, upper): (Vec<f64>, Vec<f64>) =
        robot.arms.iter().flat_map(|a| (0..a.chain.dof()).map(|j| (a.chain.lower[j], a.chain.upper[j])).collect::<Vec<_>>()).unzip();
    let mut data = checker.data();
    let (mut starts, mut ends) = (Vec::new(), Vec::new());
    // `cargo bench` passes `--bench`; the rest are the segment count and length.
    let arguments: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with("--")).collect();
    let count: usize = arguments.first().map_or(2000, |s| s.parse().expect("SEGMENTS: a count"));
    let length: f64 = arguments.get(1).map_or(0.2, |s| s.parse().expect("LENGTH: radians"));
    while starts.len() < count * n {
        let q: Vec<f64> = (0..n).map(|j| lower[j] + (upper[j] - lower[j]) * next()).collect();
        if checker.in_collision(&mut data, &q, CheckMode::Exact) {
            continue;
        }
        let d: Vec<f64> = (0..n).map(|_| 2.0 * next() - 1.0).collect();
        let m = d.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        let e: Vec<f64> = (0..n).map(|j| (q[j] + length * d[j] / m).clamp(lower[j], upper[j])).collect();
        if checker.in_collision(&mut data, &e, CheckMode::Exact) {
            continue;
        }
        starts.extend(q);
        ends.extend(e);
    }
    let mut flags = vec![false; count];
    let mut best = f64::INFINITY;
    let mut states = 0;
    let reps: usize = std::env::var("REPS").map_or(7, |s| s.parse().unwrap());
    let motion_reps: usize = std::env::var("MREPS").map_or(reps, |s| s.parse().unwrap());
    let step: f64 = std::env::var("STEP").map_or(0.01, |s| s.parse().expect("STEP: radians"));
    for _ in 0..motion_reps {
        let t = Instant::now();
        states = collision::check_motions(&checker, &starts, &ends, &MotionCheck::discrete(step, CheckMode::Fast), Threads::Count(1), &mut flags).unwrap();
        best = best.min(t.elapsed().as_secs_f64());
    }
    let flagged = flags.iter().filter(|f| **f).count();
    println!(
        "motions: {} segments, {} states, {} flagged, {:.1} ns/state, {:.0} ns/segment",
        count,
        states,
        flagged,
        best / states as f64 * 1e9,
        best / count as f64 * 1e9
    );
    // VAMP counts a segment's states as its L2 length times the robot's resolution (64 for its
    // Baxter, 32 for its Panda), rounded up to a multiple of its 8 lanes.
    for resolution in [64.0, 32.0] {
        let vamp_states: f64 = (0..count)
            .map(|i| {
                let length = (0..n).map(|j| (ends[i * n + j] - starts[i * n + j]).powi(2)).sum::<f64>().sqrt();
                (length * resolution / 8.0).ceil().max(1.0) * 8.0
            })
            .sum();
        println!("  counted as VAMP counts at resolution {resolution}: {vamp_states:.0} states, {:.1} ns/state", best / vamp_states * 1e9);
    }
    // Continuous checks beside discrete ones, in each mode, on the same segments.
    for mode in [CheckMode::Fast, CheckMode::Exact] {
        let time = |motion: &MotionCheck, flags: &mut [bool]| {
            (0..motion_reps)
                .map(|_| {
                    let t = Instant::now();
                    collision::check_motions(&checker, &starts, &ends, motion, Threads::Count(1), flags).unwrap();
                    t.elapsed().as_secs_f64()
                })
                .fold(f64::INFINITY, f64::min)
        };
        let (mut discrete_flags, mut continuous_flags) = (vec![false; count], vec![false; count]);
        let discrete = time(&MotionCheck::discrete(step, mode), &mut discrete_flags);
        let continuous = time(&MotionCheck::continuous(step, mode, MotionCheck::DEPTH_TOLERANCE), &mut continuous_flags);
        let flagged = |flags: &[bool]| flags.iter().filter(|f| **f).count();
        println!(
            "  {mode:?}: discrete {:.0} ns/segment ({} flagged), continuous (depth tolerance {} m) {:.0} ns/segment ({} flagged): {:.2}x",
            discrete / count as f64 * 1e9,
            flagged(&discrete_flags),
            MotionCheck::DEPTH_TOLERANCE,
            continuous / count as f64 * 1e9,
            flagged(&continuous_flags),
            continuous / discrete
        );
    }
    for want in [false, true] {
        let (mut s2, mut e2) = (Vec::new(), Vec::new());
        for i in 0..count {
            if flags[i] == want {
                s2.extend_from_slice(&starts[i * n..(i + 1) * n]);
                e2.extend_from_slice(&ends[i * n..(i + 1) * n]);
            }
        }
        let k = s2.len() / n;
        if k == 0 {
            continue;
        }
        let mut f2 = vec![false; k];
        let mut best2 = f64::INFINITY;
        let mut st = 0;
        for _ in 0..motion_reps {
            let t = Instant::now();
            st = collision::check_motions(&checker, &s2, &e2, &MotionCheck::discrete(step, CheckMode::Fast), Threads::Count(1), &mut f2).unwrap();
            best2 = best2.min(t.elapsed().as_secs_f64());
        }
        println!("  {} segments colliding={want}: {:.0} ns/segment, {:.1} ns/state ({} states)", k, best2 / k as f64 * 1e9, best2 / st as f64 * 1e9, st);
    }
    // One arm moving, the other held still for runs of 10 segments (the paper's transit and
    // transfer paths), the same lengths.
    {
        let split = robot.arms[0].chain.dof();
        let (mut s1, mut e1) = (Vec::new(), Vec::new());
        let mut run = 0;
        while s1.len() < count * n {
            let held = &starts[(run % count) * n..(run % count + 1) * n];
            let moving = run % 2;
            let joints = if moving == 0 { 0..split } else { split..n };
            let mut made = 0;
            let mut tries = 0;
            while made < 10 && tries < 1000 && s1.len() < count * n {
                tries += 1;
                let mut q = held.to_vec();
                for j in joints.clone() {
                    q[j] = lower[j] + (upper[j] - lower[j]) * next();
                }
                if checker.in_collision(&mut data, &q, CheckMode::Exact) {
                    continue;
                }
                let d: Vec<f64> = (0..n).map(|j| if joints.contains(&j) { 2.0 * next() - 1.0 } else { 0.0 }).collect();
                let m = d.iter().fold(0.0f64, |a, b| a.max(b.abs()));
                let e: Vec<f64> = (0..n).map(|j| if joints.contains(&j) { (q[j] + length * d[j] / m).clamp(lower[j], upper[j]) } else { q[j] }).collect();
                if checker.in_collision(&mut data, &e, CheckMode::Exact) {
                    continue;
                }
                s1.extend(q);
                e1.extend(e);
                made += 1;
            }
            run += 1;
        }
        let mut f1 = vec![false; count];
        let mut best1 = f64::INFINITY;
        let mut st = 0;
        for _ in 0..motion_reps {
            let t = Instant::now();
            st = collision::check_motions(&checker, &s1, &e1, &MotionCheck::discrete(step, CheckMode::Fast), Threads::Count(1), &mut f1).unwrap();
            best1 = best1.min(t.elapsed().as_secs_f64());
        }
        println!(
            "one arm moving: {} segments, {} states, {} flagged, {:.1} ns/state, {:.0} ns/segment",
            count,
            st,
            f1.iter().filter(|f| **f).count(),
            best1 / st as f64 * 1e9,
            best1 / count as f64 * 1e9
        );
    }
    // Single checks.
    let mut best = f64::INFINITY;
    let single_reps: usize = std::env::var("SREPS").map_or(reps, |s| s.parse().unwrap());
    for _ in 0..single_reps {
        let t = Instant::now();
        let mut hits = 0;
        for q in starts.chunks_exact(n) {
            hits += checker.in_collision(&mut data, q, CheckMode::Fast) as usize;
        }
        best = best.min(t.elapsed().as_secs_f64());
        assert!(hits < count);
    }
    println!("single fast free: {:.0} ns", best / count as f64 * 1e9);
    // Collision-free IK of the left arm (analytic), the right arm held at one configuration.
    {
        use twohands_core::ik::{collision_free_solutions, AnalyticSrsIk, ArmTarget, CollisionFreeSettings, IkSettings, IkSolver, Ranking};
        use twohands_core::kinematics::{forward_kinematics, ChainData};
        let split = robot.arms[0].chain.dof();
        let chain = &robot.arms[0].chain;
        let solver = AnalyticSrsIk::new(chain, IkSettings::default()).unwrap();
        let mut workspace = solver.workspace();
        let mut kinematics = ChainData::new(chain);
        let targets: Vec<Frame> = starts
            .chunks_exact(n)
            .take(1000)
            .map(|q| {
                forward_kinematics(chain, &mut kinematics, &q[..split]);
                kinematics.tcp
            })
            .collect();
        let (other, seed) = (&starts[split..n], &starts[..split]);
        let settings = CollisionFreeSettings { ranking: Ranking::Manipulability, max_solutions: 4, mode: CheckMode::Exact };
        let mut best = f64::INFINITY;
        let mut solved = 0;
        for _ in 0..single_reps.min(3) {
            solved = 0;
            let t = Instant::now();
            for target in &targets {
                let problem = ArmTarget { arm: ArmId::Left, target, other_q: other, seed, stream: 0 };
                solved += collision_free_solutions(&solver, &checker, &mut data, &mut workspace, &problem, &settings).is_ok() as usize;
            }
            best = best.min(t.elapsed().as_secs_f64());
        }
        println!("collision-free IK, left arm, 4 solutions: {:.1} us per target ({} of {} solved)", best / targets.len() as f64 * 1e6, solved, targets.len());
    }
    // Single checks holding the right arm still, as collision-free IK of the left arm does.
    {
        let split = robot.arms[0].chain.dof();
        let held: Vec<Vec<f64>> = starts.chunks_exact(n).map(|q| [&q[..split], &starts[split..n]].concat()).collect();
        let mut best = f64::INFINITY;
        let mut hits = 0;
        for _ in 0..single_reps {
            hits = 0;
            let t = Instant::now();
            for q in &held {
                hits += checker.in_collision(&mut data, q, CheckMode::Fast) as usize;
            }
            best = best.min(t.elapsed().as_secs_f64());
        }
        println!("single fast, right arm held: {:.0} ns ({} of {} collide)", best / count as f64 * 1e9, hits, count);
    }
    {
        use twohands_core::vector::Lanes;
        let model = checker.lane_model();
        let mut lanes = model.data();
        let blocks: Vec<Vec<Lanes>> = (0..count)
            .map(|i| {
                (0..n)
                    .map(|j| {
                        Lanes(std::array::from_fn(|l| {
                            let t = l as f64 / 7.0;
                            model.lane_value(j, starts[i * n + j] + t * (ends[i * n + j] - starts[i * n + j]))
                        }))
                    })
                    .collect()
            })
            .collect();
        // The same kernel on 8 unrelated configurations (rows of different segments), and the
        // forward kinematics alone, which every block pays.
        let scattered: Vec<Vec<Lanes>> =
            (0..count).map(|i| (0..n).map(|j| Lanes(std::array::from_fn(|l| model.lane_value(j, starts[((i + 97 * l) % count) * n + j])))).collect()).collect();
        let mut unrelated = f64::INFINITY;
        for _ in 0..reps {
            let t = Instant::now();
            for b in &scattered {
                lanes.q.copy_from_slice(b);
                std::hint::black_box(model.check(&mut lanes, checker.held().lanes(), CheckMode::Fast, false));
            }
            unrelated = unrelated.min(t.elapsed().as_secs_f64());
        }
        let split = robot.arms[0].chain.dof();
        let chains = [twohands_core::kinematics::LaneChain::new(&robot.arms[0].chain), twohands_core::kinematics::LaneChain::new(&robot.arms[1].chain)];
        let mut frames = [vec![twohands_core::kinematics::LaneFrame::ZERO; split], vec![twohands_core::kinematics::LaneFrame::ZERO; n - split]];
        let mut kinematics = f64::INFINITY;
        for _ in 0..reps {
            let t = Instant::now();
            for b in &blocks {
                chains[0].forward_kinematics(&b[..split], &mut frames[0]);
                chains[1].forward_kinematics(&b[split..], &mut frames[1]);
                std::hint::black_box(&frames);
            }
            kinematics = kinematics.min(t.elapsed().as_secs_f64());
        }
        let mut varying = f64::INFINITY;
        let mut same = f64::INFINITY;
        for _ in 0..reps {
            let t = Instant::now();
            for b in &blocks {
                lanes.q.copy_from_slice(b);
                std::hint::black_box(model.check(&mut lanes, checker.held().lanes(), CheckMode::Fast, false));
            }
            varying = varying.min(t.elapsed().as_secs_f64());
            let t = Instant::now();
            for _ in &blocks {
                lanes.q.copy_from_slice(&blocks[7]);
                std::hint::black_box(model.check(&mut lanes, checker.held().lanes(), CheckMode::Fast, false));
            }
            same = same.min(t.elapsed().as_secs_f64());
        }
        let mut kernel_only = f64::INFINITY;
        let mut open = 0;
        for _ in 0..reps {
            open = 0;
            let t = Instant::now();
            for q in starts.chunks_exact(n) {
                for (j, lane) in lanes.q.iter_mut().enumerate() {
                    *lane = Lanes::splat(model.lane_value(j, q[j]));
                }
                let v = model.check(&mut lanes, checker.held().lanes(), CheckMode::Fast, true);
                open += (v.open | v.suspect != 0) as usize;
            }
            kernel_only = kernel_only.min(t.elapsed().as_secs_f64());
        }
        println!("single kernel only: {:.0} ns, {:.1}% open", kernel_only / count as f64 * 1e9, open as f64 * 100.0 / count as f64);
        println!("kernel block: varying {:.0} ns, same block {:.0} ns", varying / count as f64 * 1e9, same / count as f64 * 1e9);
        println!(
            "kernel block of 8 unrelated configurations: {:.0} ns; lane forward kinematics of both arms: {:.0} ns",
            unrelated / count as f64 * 1e9,
            kinematics / count as f64 * 1e9
        );
    }
    let mut out = vec![false; count];
    let mut best = f64::INFINITY;
    for _ in 0..reps {
        let t = Instant::now();
        collision::check_batch(&checker, &starts, CheckMode::Fast, Threads::Count(1), &mut out).unwrap();
        best = best.min(t.elapsed().as_secs_f64());
    }
    println!("batch fast free: {:.0} ns/config", best / count as f64 * 1e9);
    // What a planner's layers cost next to the checker: the scene and its kernel model built
    // again (clearance tables and grids come from the process's caches, so this is the cheapest
    // build), against a layer holding a prepared object in one hand, and the object's preparation
    // (its sphere cover).
    let mut rebuild = f64::INFINITY;
    for _ in 0..5 {
        let t = Instant::now();
        std::hint::black_box(CollisionChecker::build(robot.clone(), bodies.clone(), acm.clone()).unwrap());
        rebuild = rebuild.min(t.elapsed().as_secs_f64());
    }
    let shape = Primitive::Cylinder { radius: 0.035, half_length: 0.14 };
    let object = Arc::new(collision::AttachedObject::new("bottle", shape.clone(), Frame::from_translation([0.0, 0.0, 0.05]), 0.005).unwrap());
    let (mut layer, mut prepare) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..reps {
        let t = Instant::now();
        for _ in 0..100 {
            std::hint::black_box(checker.holding(ArmId::Left, object.clone()));
        }
        layer = layer.min(t.elapsed().as_secs_f64() / 100.0);
        let t = Instant::now();
        std::hint::black_box(collision::AttachedObject::new("bottle", shape.clone(), Frame::from_translation([0.0, 0.0, 0.05]), 0.005).unwrap());
        prepare = prepare.min(t.elapsed().as_secs_f64());
    }
    println!(
        "checker: first build {:.0} ms, again {:.2} ms; layer holding an object in one hand {:.2} us ({:.3}% of the cheaper build), the object's sphere cover {:.0} us",
        first_build * 1e3,
        rebuild * 1e3,
        layer * 1e6,
        layer / rebuild * 100.0,
        prepare * 1e6
    );
}
