//! IK solvers on the shipped robot: round trips, limits, determinism, batch, errors.

use std::path::PathBuf;
use std::time::Instant;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use twohands_core::ik::{ik_batch, pose_errors, AnalyticSrsIk, IkFailure, IkSettings, IkSolver, NumericIk, Seeds};
use twohands_core::kinematics::{forward_kinematics, ChainData};
use twohands_core::math::Frame;
use twohands_core::model::ArmChain;
use twohands_core::model::Robot;
use twohands_core::parallel::Threads;

fn shipped_robot() -> Robot {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../python/twohands/robots/dual_lwa4d");
    Robot::from_files(None, &dir.join("robot.yaml"), &[]).expect("shipped robot loads")
}

fn random_configurations(chain: &ArmChain, count: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..count)
        .map(|_| (0..chain.dof()).map(|j| chain.sample_lower[j] + (chain.sample_upper[j] - chain.sample_lower[j]) * rng.random::<f64>()).collect())
        .collect()
}

fn targets_of(chain: &ArmChain, configurations: &[Vec<f64>]) -> Vec<Frame> {
    let mut data = ChainData::new(chain);
    configurations
        .iter()
        .map(|q| {
            forward_kinematics(chain, &mut data, q);
            data.tcp
        })
        .collect()
}

fn within_limits(chain: &ArmChain, q: &[f64]) -> bool {
    q.iter().enumerate().all(|(j, v)| *v >= chain.lower[j] && *v <= chain.upper[j])
}

/// Success rate and worst errors over the targets, checking every solution by FK and limits.
fn round_trip(solver: &dyn IkSolver, targets: &[Frame], seed: &[f64]) -> (f64, f64, f64) {
    let chain = solver.chain();
    let mut workspace = solver.workspace();
    let mut data = ChainData::new(chain);
    let mut q = vec![0.0; chain.dof()];
    let (mut solved, mut worst_position, mut worst_orientation) = (0usize, 0.0f64, 0.0f64);
    for (i, target) in targets.iter().enumerate() {
        if solver.solve_into(&mut workspace, target, seed, i as u64, &mut |_| true, &mut q).is_ok() {
            solved += 1;
            assert!(within_limits(chain, &q), "target {i}: {q:?} outside the limits");
            forward_kinematics(chain, &mut data, &q);
            let (p, r) = pose_errors(&data.tcp, target);
            worst_position = worst_position.max(p);
            worst_orientation = worst_orientation.max(r);
        }
    }
    (solved as f64 / targets.len() as f64, worst_position, worst_orientation)
}

#[test]
fn analytic_round_trip_on_both_arms() {
    let robot = shipped_robot();
    for arm in &robot.arms {
        let chain = &arm.chain;
        let solver = AnalyticSrsIk::new(chain, IkSettings::default()).expect("the LWA 4D is SRS");
        let targets = targets_of(chain, &random_configurations(chain, 20_000, 1));
        let start = Instant::now();
        let (rate, position, orientation) = round_trip(&solver, &targets, &arm.home);
        let elapsed = start.elapsed().as_secs_f64();
        println!(
            "analytic {}: success {:.4}%, worst {position:.2e} m {orientation:.2e} rad, {:.0} solves/s",
            arm.name,
            100.0 * rate,
            targets.len() as f64 / elapsed
        );
        assert!(rate >= 0.995, "success {rate}");
        assert!(position < 1e-9 && orientation < 1e-9);
    }
}

#[test]
fn analytic_returns_the_seed_when_the_target_is_its_own_pose() {
    let robot = shipped_robot();
    let chain = &robot.arms[0].chain;
    let solver = AnalyticSrsIk::new(chain, IkSettings::default()).unwrap();
    let configurations = random_configurations(chain, 2_000, 7);
    let targets = targets_of(chain, &configurations);
    let mut workspace = solver.workspace();
    let mut q = vec![0.0; 7];
    let mut same = 0;
    for (seed, target) in configurations.iter().zip(&targets) {
        solver.solve_into(&mut workspace, target, seed, 0, &mut |_| true, &mut q).expect("own pose is reachable");
        if q.iter().zip(seed).all(|(a, b)| (a - b).abs() < 1e-6) {
            same += 1;
        }
    }
    // The seed's own swivel angle and branch come first, so the seed itself comes back.
    assert!(same as f64 >= 0.995 * configurations.len() as f64, "{same} of {}", configurations.len());
}

#[test]
fn analytic_accept_predicate_moves_the_search_on() {
    let robot = shipped_robot();
    let chain = &robot.arms[0].chain;
    let solver = AnalyticSrsIk::new(chain, IkSettings::default()).unwrap();
    let target = targets_of(chain, &[robot.arms[0].home.clone()])[0];
    let mut calls = 0;
    let solution = solver
        .solve(&target, &robot.arms[0].home, &mut |q| {
            calls += 1;
            q[0] > 1.2 // rejects the seed's own solution (q1 = 0.74)
        })
        .unwrap()
        .expect("another swivel angle has q1 > 1.2");
    assert!(calls > 1 && solution.q[0] > 1.2);
    let none = solver.solve(&target, &robot.arms[0].home, &mut |_| false).unwrap();
    match none {
        Err(twohands_core::ik::IkFailure::NotFound { rejected, .. }) => assert!(rejected > 0),
        other => panic!("{other:?}"),
    }
}

#[test]
fn numeric_round_trip_on_the_default_robot() {
    let robot = shipped_robot();
    let arm = &robot.arms[1];
    let solver = NumericIk::new(&arm.chain, IkSettings::default()).unwrap();
    let targets = targets_of(&arm.chain, &random_configurations(&arm.chain, 3_000, 2));
    let start = Instant::now();
    let (rate, position, orientation) = round_trip(&solver, &targets, &arm.home);
    println!(
        "numeric {}: success {:.3}%, worst {position:.2e} m {orientation:.2e} rad, {:.0} solves/s",
        arm.name,
        100.0 * rate,
        targets.len() as f64 / start.elapsed().as_secs_f64()
    );
    assert!(rate >= 0.99, "success {rate}");
    assert!(position <= 1e-9 && orientation <= 1e-9);
}

#[test]
fn unreachable_targets_are_reported_as_such() {
    let robot = shipped_robot();
    let chain = &robot.arms[0].chain;
    let far = Frame::from_translation([3.0, 0.0, 1.0]);
    let analytic = AnalyticSrsIk::new(chain, IkSettings::default()).unwrap();
    let numeric = NumericIk::new(chain, IkSettings::default()).unwrap();
    for solver in [&analytic as &dyn IkSolver, &numeric] {
        let failure = solver.solve(&far, &robot.arms[0].home, &mut |_| true).unwrap().unwrap_err();
        assert!(failure.is_unreachable(), "{}: {failure:?}", solver.name());
        let message = failure.message(&far);
        assert!(message.contains("(3.0000, 0.0000, 1.0000)") && message.contains("beyond the arm's reach"), "{message}");
    }
}

#[test]
fn batch_is_deterministic_and_thread_independent() {
    let robot = shipped_robot();
    let chain = &robot.arms[0].chain;
    let configurations = random_configurations(chain, 1_500, 3);
    let mut flat = vec![0.0; configurations.len() * 16];
    for (target, out) in targets_of(chain, &configurations).iter().zip(flat.chunks_exact_mut(16)) {
        target.to_matrix_row_major(out);
    }
    let n = configurations.len();
    let analytic = AnalyticSrsIk::new(chain, IkSettings::default()).unwrap();
    let numeric = NumericIk::new(chain, IkSettings::default()).unwrap();
    for solver in [&analytic as &dyn IkSolver, &numeric] {
        let run = |threads: Threads| {
            let mut solutions = vec![0.0; n * 7];
            let mut success = vec![false; n];
            ik_batch(solver, &flat, Seeds::One(&robot.arms[0].home), &mut solutions, &mut success, threads, |_, _| true).unwrap();
            (solutions, success)
        };
        let serial = run(Threads::Count(1));
        let (all, two) = (run(Threads::All), run(Threads::Count(2)));
        assert!(serial.0.iter().zip(&all.0).all(|(a, b)| a.to_bits() == b.to_bits()), "{}", solver.name());
        assert!(serial.0.iter().zip(&two.0).all(|(a, b)| a.to_bits() == b.to_bits()));
        assert_eq!(serial.1, all.1);
        assert!(serial.1.iter().filter(|s| **s).count() as f64 >= 0.99 * n as f64);
    }
}

#[test]
fn batch_rejects_malformed_input() {
    let robot = shipped_robot();
    let chain = &robot.arms[0].chain;
    let solver = AnalyticSrsIk::new(chain, IkSettings::default()).unwrap();
    let mut flat = vec![0.0; 32];
    Frame::IDENTITY.to_matrix_row_major(&mut flat[..16]);
    Frame::IDENTITY.to_matrix_row_major(&mut flat[16..]);
    flat[16 + 5] = f64::NAN;
    let (mut solutions, mut success) = (vec![0.0; 14], vec![false; 2]);
    let error = ik_batch(&solver, &flat, Seeds::One(&[0.0; 7]), &mut solutions, &mut success, Threads::All, |_, _| true).unwrap_err();
    assert!(error.to_string().contains("targets[1]"), "{error}");
    flat[16 + 5] = 2.0;
    let error = ik_batch(&solver, &flat, Seeds::One(&[0.0; 7]), &mut solutions, &mut success, Threads::All, |_, _| true).unwrap_err();
    assert!(error.to_string().contains("not a proper rotation"), "{error}");
    let error = ik_batch(&solver, &flat[..16], Seeds::One(&[0.0; 6]), &mut solutions[..7], &mut success[..1], Threads::All, |_, _| true).unwrap_err();
    assert!(error.to_string().contains("seed"), "{error}");
}

#[test]
fn non_srs_chains_are_refused_with_the_reason() {
    let robot = shipped_robot();
    let mut chain = robot.arms[0].chain.clone();
    // Shift joint 2 sideways: the shoulder axes no longer meet.
    chain.joints[1].pre.translation[0] += 0.05;
    let error = AnalyticSrsIk::new(&chain, IkSettings::default()).unwrap_err().to_string();
    assert!(error.contains("shoulder") && error.contains("do not meet"), "{error}");
    let mut chain = robot.arms[0].chain.clone();
    chain.joints[5].pre.translation[1] += 0.02;
    let error = AnalyticSrsIk::new(&chain, IkSettings::default()).unwrap_err().to_string();
    assert!(error.contains("wrist"), "{error}");
    let mut chain = robot.arms[0].chain.clone();
    chain.joints.pop();
    chain.lower.pop();
    chain.upper.pop();
    chain.joint_names.pop();
    let error = AnalyticSrsIk::new(&chain, IkSettings::default()).unwrap_err().to_string();
    assert!(error.contains("7-joint"), "{error}");
}

/// Timing of one thread (run alone: cargo test --release --test ik -- --ignored --nocapture).
#[test]
#[ignore]
fn timing() {
    let robot = shipped_robot();
    let arm = &robot.arms[0];
    let chain = &arm.chain;
    let targets = targets_of(chain, &random_configurations(chain, 100_000, 11));
    let analytic = AnalyticSrsIk::new(chain, IkSettings::default()).unwrap();
    let numeric = NumericIk::new(chain, IkSettings::default()).unwrap();
    for (solver, count) in [(&analytic as &dyn IkSolver, 100_000), (&numeric, 10_000)] {
        let mut workspace = solver.workspace();
        let mut q = vec![0.0; 7];
        let (mut solved, mut iterations) = (0, 0);
        let mut histogram = [0usize; 21];
        let start = Instant::now();
        for (i, target) in targets[..count].iter().enumerate() {
            if let Ok(stats) = solver.solve_into(&mut workspace, target, &arm.home, i as u64, &mut |_| true, &mut q) {
                solved += 1;
                iterations += stats.iterations;
                histogram[stats.iterations.min(200) / 10] += 1;
            }
        }
        let elapsed = start.elapsed().as_secs_f64();
        println!(
            "{}: {:.0} solves/s, success {:.4}%, mean iterations {:.2}",
            solver.name(),
            count as f64 / elapsed,
            100.0 * solved as f64 / count as f64,
            iterations as f64 / solved as f64
        );
        println!("  iterations by tens: {histogram:?}");
    }
}

#[test]
fn numeric_reach_bound_is_tight_on_the_default_robot() {
    // Stretched out, the TCP is 1.0834 m from the base and 0.8434 m from the shoulder (J2).
    let robot = shipped_robot();
    let arm = &robot.arms[0];
    let numeric = NumericIk::new(&arm.chain, IkSettings::default()).unwrap();
    let mut data = ChainData::new(&arm.chain);
    forward_kinematics(&arm.chain, &mut data, &[0.0; 7]);
    let shoulder = data.joint_frames[1].translation;
    let direction = (data.tcp.translation - shoulder).normalize();
    for (distance, unreachable) in [(0.84, false), (0.85, true)] {
        let target = Frame::new(data.tcp.rotation, shoulder + direction * distance);
        let result = numeric.solve(&target, &arm.home, &mut |_| true).unwrap();
        assert_eq!(matches!(result, Err(ref f) if f.is_unreachable()), unreachable, "{distance}: {result:?}");
    }
}

/// Configurations at the singularities of issue 12, half of each kind: the elbow straight
/// (q4 = 0, the other joints uniform), and the arm stretched out (q2, q4, q6 uniform within
/// ±0.02 rad, the others uniform). Joints 2, 4, 6 are the pitch joints of the LWA 4D.
fn singular_configurations(chain: &ArmChain, count: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut configurations = random_configurations(chain, count, seed);
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5157);
    for (i, q) in configurations.iter_mut().enumerate() {
        if i % 2 == 0 {
            q[3] = 0.0;
        } else {
            for j in [1, 3, 5] {
                q[j] = 0.02 * (2.0 * rng.random::<f64>() - 1.0);
            }
        }
    }
    configurations
}

/// Issue 12's targets at the default tolerances: 2,000 targets per arm, half with q4 = 0 and half
/// stretched out; analytic ≥ 99.9%, numeric ≥ 98%, every solution within the tolerances and limits.
#[test]
fn singular_targets_are_solved_at_the_default_tolerances() {
    let robot = shipped_robot();
    for arm in &robot.arms {
        let chain = &arm.chain;
        let targets = targets_of(chain, &singular_configurations(chain, 2_000, 21));
        let analytic = AnalyticSrsIk::new(chain, IkSettings::default()).unwrap();
        let numeric = NumericIk::new(chain, IkSettings::default()).unwrap();
        for (solver, required) in [(&analytic as &dyn IkSolver, 0.999), (&numeric, 0.98)] {
            for (kind, parity) in [("q4 = 0", 0), ("stretched", 1)] {
                let subset: Vec<Frame> = targets.iter().skip(parity).step_by(2).copied().collect();
                let (rate, position, orientation) = round_trip(solver, &subset, &arm.home);
                println!("{} {} {kind}: success {:.2}%, worst {position:.1e} m {orientation:.1e} rad", arm.name, solver.name(), 100.0 * rate);
                assert!(rate >= required, "{} {} {kind}: success {rate}", arm.name, solver.name());
                assert!(position <= 1e-9 && orientation <= 1e-9);
            }
        }
    }
}

#[test]
fn failures_say_why() {
    let robot = shipped_robot();
    let arm = &robot.arms[0];
    let mut data = ChainData::new(&arm.chain);
    forward_kinematics(&arm.chain, &mut data, &[0.3, 0.5, -0.2, 0.0, 0.4, 0.6, 0.1]);
    let target = data.tcp;
    // No configuration can meet a tolerance below rounding: the closest residual is reported.
    let settings = IkSettings { position_tolerance: 1e-18, orientation_tolerance: 1e-18, ..IkSettings::default() };
    let failure = AnalyticSrsIk::new(&arm.chain, settings).unwrap().solve(&target, &arm.home, &mut |_| true).unwrap().unwrap_err();
    let message = failure.message(&target);
    assert!(matches!(failure, IkFailure::AboveTolerance { .. }) && message.contains("above the tolerance (1.0e-18 m, 1.0e-18 rad)"), "{message}");
    // The elbow folded past its limit (|q4| ≤ 2.16): solutions exist, none within the limits.
    forward_kinematics(&arm.chain, &mut data, &[0.0, 0.0, 0.0, 2.5, 0.0, 0.0, 0.0]);
    let folded = data.tcp;
    let failure = AnalyticSrsIk::new(&arm.chain, IkSettings::default()).unwrap().solve(&folded, &arm.home, &mut |_| true).unwrap().unwrap_err();
    assert!(failure.message(&folded).ends_with("none found within the joint limits"), "{}", failure.message(&folded));
}

#[test]
fn a_seed_outside_the_limits_is_clamped() {
    let robot = shipped_robot();
    let arm = &robot.arms[0];
    let chain = &arm.chain;
    let targets = targets_of(chain, &random_configurations(chain, 50, 23));
    let mut outside = arm.home.clone();
    outside[3] = chain.upper[3] + 3.0;
    outside[0] = chain.lower[0] - 10.0;
    let clamped: Vec<f64> = outside.iter().enumerate().map(|(j, v)| v.clamp(chain.lower[j], chain.upper[j])).collect();
    let analytic = AnalyticSrsIk::new(chain, IkSettings::default()).unwrap();
    let numeric = NumericIk::new(chain, IkSettings::default()).unwrap();
    for solver in [&analytic as &dyn IkSolver, &numeric] {
        for target in &targets {
            let from_outside = solver.solve(target, &outside, &mut |_| true).unwrap();
            let from_clamped = solver.solve(target, &clamped, &mut |_| true).unwrap();
            assert_eq!(from_outside, from_clamped, "{}", solver.name());
        }
    }
}

/// Free everywhere: the straight line's own checks (IK continuity) are what is tested.
struct Free;

impl twohands_core::planning::MotionValidity for Free {
    type Workspace = ();
    fn workspace(&self) {}
    fn is_valid(&self, _: &mut (), _: &[f64]) -> bool {
        true
    }
    fn is_motion_valid(&self, _: &mut (), _: &[f64], _: &[f64]) -> bool {
        true
    }
}

#[test]
fn cartesian_lines_keep_the_tcp_on_the_segment() {
    use twohands_core::planning::{cartesian_line, CartesianSettings};
    let robot = shipped_robot();
    let chain = &robot.arms[0].chain;
    let solver = AnalyticSrsIk::new(chain, IkSettings::default()).unwrap();
    let start = robot.arms[0].home.clone();
    let mut data = ChainData::new(chain);
    forward_kinematics(chain, &mut data, &start);
    let from = data.tcp;
    // 10 cm back along the TCP's own -z: a pregrasp retreat.
    let to = Frame::new(from.rotation, from.translation - from.rotation.column(2).into_owned() * 0.10);
    let settings = CartesianSettings::default();
    let path = cartesian_line(&solver, &Free, &mut (), &start, &to, &settings).unwrap().expect("a short straight retreat from home");
    assert_eq!(path[0], start);
    assert!(path.len() >= 21, "{} configurations for 10 cm at 5 mm", path.len());
    for (i, q) in path.iter().enumerate() {
        forward_kinematics(chain, &mut data, q);
        let along = (data.tcp.translation - from.translation).dot(&(to.translation - from.translation).normalize());
        let off_line = ((data.tcp.translation - from.translation) - (to.translation - from.translation).normalize() * along).norm();
        assert!(off_line < 1e-6, "configuration {i}: {off_line} m off the line");
        if i > 0 {
            assert!(q.iter().zip(&path[i - 1]).all(|(a, b)| (a - b).abs() <= settings.max_joint_step));
        }
    }
    forward_kinematics(chain, &mut data, path.last().unwrap());
    assert!((data.tcp.translation - to.translation).norm() < 1e-6);
}
