//! Per-configuration cost of the kinematics kernels on the shipped robot's left arm.
//! Run: cargo bench -p twohands-core --bench kinematics

use std::path::PathBuf;

use criterion::{criterion_group, criterion_main, Criterion};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use twohands_core::kinematics::{self, ChainData};
use twohands_core::model::Robot;
use twohands_core::parallel::Threads;

fn shipped_robot() -> Robot {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../python/twohands/robots/dual_lwa4d");
    Robot::from_files(None, &dir.join("robot.yaml"), &[]).expect("shipped robot loads")
}

fn bench(c: &mut Criterion) {
    let robot = shipped_robot();
    let chain = &robot.arms[0].chain;
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let rows = 100_000;
    let q: Vec<f64> = (0..rows * chain.dof())
        .map(|i| {
            let j = i % chain.dof();
            rng.random_range(chain.lower[j]..chain.upper[j])
        })
        .collect();
    let mut data = ChainData::new(chain);
    let mut row = 0;
    c.bench_function("forward_kinematics", |b| {
        b.iter(|| {
            row = (row + 1) % rows;
            kinematics::forward_kinematics(chain, &mut data, &q[row * 7..row * 7 + 7]);
            data.tcp.translation[0]
        })
    });
    c.bench_function("fk_jacobian_manipulability", |b| {
        b.iter(|| {
            row = (row + 1) % rows;
            kinematics::manipulability(chain, &mut data, &q[row * 7..row * 7 + 7])
        })
    });
    let mut values = vec![0.0; rows];
    c.bench_function("manipulability_batch_100k_1thread", |b| b.iter(|| kinematics::manipulability_batch(chain, &q, &mut values, Threads::Count(1)).unwrap()));
}

criterion_group!(benches, bench);
criterion_main!(benches);
