//! Row-parallel loops over batches of configurations.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

use rayon::prelude::*;

/// How many threads a batch call may use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Threads {
    /// Rayon's global pool (all cores).
    All,
    /// Exactly this many; 1 runs on the calling thread without rayon.
    Count(usize),
}

impl Threads {
    pub fn from_count(count: usize) -> Threads {
        if count == 0 {
            Threads::All
        } else {
            Threads::Count(count)
        }
    }
}

/// Rows per rayon task: large enough to amortise task overhead, small enough to balance.
const ROWS_PER_TASK: usize = 512;

/// A cached pool of exactly `count` threads, shared by every batched query.
pub fn pool(count: usize) -> Arc<rayon::ThreadPool> {
    static POOLS: OnceLock<Mutex<HashMap<usize, Arc<rayon::ThreadPool>>>> = OnceLock::new();
    let mut pools = POOLS.get_or_init(Default::default).lock().unwrap_or_else(|e| e.into_inner());
    pools.entry(count).or_insert_with(|| Arc::new(rayon::ThreadPoolBuilder::new().num_threads(count).build().expect("thread pool"))).clone()
}

/// Calls `f(workspace, input_row, output_row)` for every row, with one workspace per task.
pub fn for_each_row<W, I, F>(input: &[f64], input_stride: usize, output: &mut [f64], output_stride: usize, threads: Threads, init: I, f: F)
where
    I: Fn() -> W + Sync + Send,
    F: Fn(&mut W, &[f64], &mut [f64]) + Sync + Send,
{
    assert!(input_stride > 0 && output_stride > 0, "row strides must be positive");
    let rows = input.len() / input_stride;
    assert_eq!(output.len(), rows * output_stride, "output rows must match input rows");
    let serial = |input: &[f64], output: &mut [f64]| {
        let mut workspace = init();
        for (input_row, output_row) in input.chunks_exact(input_stride).zip(output.chunks_exact_mut(output_stride)) {
            f(&mut workspace, input_row, output_row);
        }
    };
    let run = |output: &mut [f64]| {
        input.par_chunks(ROWS_PER_TASK * input_stride).zip(output.par_chunks_mut(ROWS_PER_TASK * output_stride)).for_each(|(i, o)| serial(i, o));
    };
    match threads {
        Threads::Count(1) => serial(input, output),
        _ if rows <= ROWS_PER_TASK => serial(input, output),
        Threads::All => run(output),
        Threads::Count(n) => pool(n).install(|| run(output)),
    }
}
