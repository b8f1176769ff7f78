//! The reachability map's self-collision filter: the batch kernel keeps exactly the samples that
//! the exact per-sample check keeps.

use std::any::Any;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use twohands_core::collision::{self, AcmSettings, CheckMode, CheckerData, CollisionChecker, Scope, SphereModelSettings, TriangleMesh};
use twohands_core::model::Robot;
use twohands_core::parallel::pool;
use twohands_core::reach::{self, ReachBuilder, ReachMap, ReachSettings, SampleFilter, SelfCollisionFilter, CHUNK_SAMPLES};
use twohands_core::vector::{Lanes, LANES};

fn shipped_checker() -> CollisionChecker {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../python/twohands/robots/dual_lwa4d");
    let robot = Arc::new(Robot::from_files(None, &dir.join("robot.yaml"), &[]).unwrap());
    let no_meshes = |path: &std::path::Path, _: [f64; 3]| -> twohands_core::Result<TriangleMesh> { panic!("no meshes expected, asked for {}", path.display()) };
    let (bodies, acm, _) =
        collision::build_collision_model(&robot, &SphereModelSettings::default(), &AcmSettings { samples: 5000, seed: 0 }, &no_meshes, None, &[]).unwrap();
    CollisionChecker::build(robot, bodies, acm).unwrap()
}

/// The filter as it was before the kernel: each sample on its own, through the f64 checker.
struct PerSampleExact {
    checker: CollisionChecker,
}

impl SampleFilter for PerSampleExact {
    fn workspace(&self) -> Box<dyn Any + Send> {
        Box::new(self.checker.data())
    }

    fn keep(&self, workspace: &mut dyn Any, arm: usize, configurations: &[f64], keep: &mut [bool]) {
        let data = workspace.downcast_mut::<CheckerData>().unwrap();
        let robot = self.checker.robot();
        let layout = robot.layout();
        let mut q = layout.join(&robot.arms[0].home, &robot.arms[1].home);
        let own = robot.arms[arm].chain.dof();
        for (sample, flag) in configurations.chunks_exact(own).zip(keep.iter_mut()) {
            layout.set_arm(&mut q, twohands_core::model::ArmId::BOTH[arm], sample);
            *flag = self.checker.collision_in_scope(data, &q, CheckMode::Exact, Scope::arm_self(twohands_core::model::ArmId::BOTH[arm])).is_none();
        }
    }

    fn describe(&self) -> String {
        "per-sample exact".into()
    }
}

fn build_on(threads: usize, checker: &CollisionChecker, settings: ReachSettings, filter: Arc<dyn SampleFilter>) -> ReachMap {
    pool(threads).install(|| reach::build(checker.robot().clone(), settings, filter).unwrap())
}

fn assert_same_map(a: &ReachMap, b: &ReachMap) {
    for arm in 0..2 {
        let (x, y) = (&a.arms[arm], &b.arms[arm]);
        assert_eq!(x.rejected_samples, y.rejected_samples, "arm {arm}: samples left out");
        for v in 0..x.counts.len() {
            assert_eq!(x.counts[v], y.counts[v], "arm {arm}, voxel {v}: samples");
            assert_eq!(x.manipulability[v].to_bits(), y.manipulability[v].to_bits(), "arm {arm}, voxel {v}: mean manipulability");
            assert_eq!(x.directions[v], y.directions[v], "arm {arm}, voxel {v}: directions");
        }
    }
}

#[test]
fn kernel_filter_keeps_exactly_the_samples_the_exact_check_keeps() {
    let checker = shipped_checker();
    let kernel = SelfCollisionFilter::new(&checker);
    let exact = PerSampleExact { checker: checker.clone() };
    let builder =
        ReachBuilder::new(checker.robot().clone(), ReachSettings { resolution: 0.05, samples_per_arm: 12 * CHUNK_SAMPLES, seed: 3 }, Arc::new(reach::KeepAll))
            .unwrap();
    let (mut kernel_data, mut exact_data) = (kernel.workspace(), exact.workspace());
    for arm in 0..2 {
        let (mut samples, mut dropped) = (0, 0);
        for chunk in 0..builder.total_chunks() {
            let configurations = builder.chunk_configurations(arm, chunk);
            let rows = configurations.len() / builder.dof(arm);
            // Uneven lengths too, so that blocks end part-filled.
            for part in [&configurations[..(rows - 3) * builder.dof(arm)], &configurations[(rows - 3) * builder.dof(arm)..]] {
                let count = part.len() / builder.dof(arm);
                let (mut by_kernel, mut by_exact) = (vec![false; count], vec![true; count]);
                kernel.keep(&mut *kernel_data, arm, part, &mut by_kernel);
                exact.keep(&mut *exact_data, arm, part, &mut by_exact);
                for (i, (k, e)) in by_kernel.iter().zip(&by_exact).enumerate() {
                    assert_eq!(k, e, "arm {arm}, chunk {chunk}, row {i}: the kernel keeps {k}, the exact check {e}");
                }
                samples += count;
                dropped += by_exact.iter().filter(|kept| !**kept).count();
            }
        }
        let share = dropped as f64 / samples as f64;
        assert!((0.2..0.7).contains(&share), "arm {arm}: {dropped} of {samples} samples dropped");
    }
}

#[test]
fn filtered_map_equals_the_per_sample_exact_filter_on_any_thread_count() {
    let checker = shipped_checker();
    let settings = ReachSettings { resolution: 0.05, samples_per_arm: 6 * CHUNK_SAMPLES + 100, seed: 7 };
    let exact = build_on(1, &checker, settings, Arc::new(PerSampleExact { checker: checker.clone() }));
    let kernel: Arc<dyn SampleFilter> = Arc::new(SelfCollisionFilter::new(&checker));
    assert!(exact.arms.iter().all(|arm| arm.rejected_samples > 1000), "the filter must drop samples for the comparison to mean anything");
    for threads in [1, 2, 3] {
        assert_same_map(&build_on(threads, &checker, settings, kernel.clone()), &exact);
    }
}

/// Seconds of CPU time this process has run, all threads (the machine is shared: wall time is
/// not the cost), to the kernel's 10 ms tick.
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap();
    // Fields after the command's closing parenthesis; utime and stime are the 12th and 13th.
    let fields: Vec<&str> = stat[stat.rfind(')').unwrap() + 2..].split_whitespace().collect();
    (fields[11].parse::<f64>().unwrap() + fields[12].parse::<f64>().unwrap()) / 100.0
}

/// Where a filtered map's time goes, on one thread, in CPU time:
/// `cargo test -p twohands-core --release --test reach breakdown -- --ignored --nocapture`
#[test]
#[ignore]
fn breakdown_of_the_filtered_build() {
    let checker = shipped_checker();
    let samples_per_arm = 100 * CHUNK_SAMPLES;
    let settings = ReachSettings { samples_per_arm, ..ReachSettings::default() };
    let per_sample = |seconds: f64| seconds / (2 * samples_per_arm) as f64 * 1e9;
    let builder = ReachBuilder::new(checker.robot().clone(), settings, Arc::new(reach::KeepAll)).unwrap();
    let chunks: Vec<Vec<Vec<f64>>> = (0..2).map(|arm| (0..builder.total_chunks()).map(|c| builder.chunk_configurations(arm, c)).collect()).collect();
    let filters: [(&str, Box<dyn SampleFilter>); 2] =
        [("per-sample exact filter", Box::new(PerSampleExact { checker: checker.clone() })), ("kernel filter", Box::new(SelfCollisionFilter::new(&checker)))];
    for (name, filter) in &filters {
        let mut workspace = filter.workspace();
        let mut keep = vec![false; CHUNK_SAMPLES];
        let (mut dropped, start) = (0, cpu_seconds());
        for (arm, chunks) in chunks.iter().enumerate() {
            for rows in chunks {
                filter.keep(&mut *workspace, arm, rows, &mut keep);
                dropped += keep.iter().filter(|k| !**k).count();
            }
        }
        println!("{name}: {:.0} ns per sample (CPU), {dropped} dropped", per_sample(cpu_seconds() - start));
    }
    // The kernel alone, and the f64 settles of what it leaves open.
    let layout = checker.robot().layout();
    for arm in twohands_core::model::ArmId::BOTH {
        let narrowed = checker.narrowed_to_arm_self(arm);
        let model = narrowed.lane_model();
        let mut data = narrowed.data();
        let home = layout.join(&checker.robot().arms[0].home, &checker.robot().arms[1].home);
        let own = layout.arm_dof(arm);
        let blocks: Vec<Vec<f64>> = chunks[arm.index()]
            .iter()
            .flat_map(|rows| {
                rows.chunks(LANES * own)
                    .map(|samples| samples.chunks(own).flat_map(|q| layout.with_arm(&home, arm, q)).collect::<Vec<f64>>())
                    .collect::<Vec<_>>()
            })
            .collect();
        let (mut open, mut definite, start) = (0u32, 0u32, cpu_seconds());
        let mut verdicts = Vec::with_capacity(blocks.len());
        for block in &blocks {
            for (j, lanes) in data.lanes.q.iter_mut().enumerate() {
                *lanes = Lanes(std::array::from_fn(|l| model.lane_value(j, block[l * layout.dof() + j])));
            }
            let verdict = model.check(&mut data.lanes, narrowed.held().lanes(), CheckMode::Exact, false);
            open += (verdict.suspect | verdict.open).count_ones();
            definite += verdict.definite.count_ones();
            verdicts.push((verdict, data.lanes.open_pairs.clone(), data.lanes.open_primitives.clone()));
        }
        let kernel = cpu_seconds() - start;
        let (start, mut hits) = (cpu_seconds(), 0);
        for (block, (verdict, pairs, primitives)) in blocks.iter().zip(&verdicts) {
            data.lanes.open_pairs.clone_from(pairs);
            data.lanes.open_primitives.clone_from(primitives);
            let mut lanes = verdict.suspect | verdict.open;
            while lanes != 0 {
                let l = lanes.trailing_zeros() as usize;
                lanes &= lanes - 1;
                hits += narrowed.settle(&mut data, &block[l * layout.dof()..(l + 1) * layout.dof()], verdict, l, CheckMode::Exact) as usize;
            }
        }
        let settle = cpu_seconds() - start;
        let samples = samples_per_arm as f64;
        println!(
            "{arm} arm: kernel {:.0} ns per sample, {:.1}% of samples left open ({definite} definite), settled at {:.0} ns each ({:.0} ns per sample), {hits} collide",
            kernel / samples * 1e9,
            100.0 * open as f64 / samples,
            settle / open as f64 * 1e9,
            settle / samples * 1e9
        );
    }
    for (name, filter) in [("plain build", Arc::new(reach::KeepAll) as Arc<dyn SampleFilter>), ("filtered build", Arc::new(SelfCollisionFilter::new(&checker)))]
    {
        let (start, wall) = (cpu_seconds(), Instant::now());
        build_on(1, &checker, settings, filter);
        println!("{name}, 1 thread: {:.0} ns per sample (CPU), {:.2} s wall", per_sample(cpu_seconds() - start), wall.elapsed().as_secs_f64());
    }
}

/// The kernel filter alone, for a profiler:
/// `perf record -g target/release/deps/reach-* profile_kernel_filter --ignored`
#[test]
#[ignore]
fn profile_kernel_filter() {
    let checker = shipped_checker();
    let builder = ReachBuilder::new(
        checker.robot().clone(),
        ReachSettings { samples_per_arm: 400 * CHUNK_SAMPLES, ..ReachSettings::default() },
        Arc::new(reach::KeepAll),
    )
    .unwrap();
    let filter = SelfCollisionFilter::new(&checker);
    let mut workspace = filter.workspace();
    let mut keep = vec![false; CHUNK_SAMPLES];
    let start = cpu_seconds();
    for arm in 0..2 {
        for chunk in 0..builder.total_chunks() {
            filter.keep(&mut *workspace, arm, &builder.chunk_configurations(arm, chunk), &mut keep);
        }
    }
    println!("{:.0} ns per sample (CPU, sampling included)", (cpu_seconds() - start) / (800 * CHUNK_SAMPLES) as f64 * 1e9);
}
