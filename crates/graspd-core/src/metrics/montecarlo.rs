//! Reproducible parallel Monte Carlo: samples are split into fixed chunks of [`CHUNK`]
//! samples, chunk `c` draws from its own ChaCha8 stream `(seed, c)`, and chunk results are
//! combined in chunk order, so a seed gives bit-identical results on any number of threads.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};

/// Samples per chunk (the unit of parallel work and of RNG streams).
pub const CHUNK: usize = 64;

/// The RNG of chunk `chunk` for `seed`; `salt` separates metrics sharing a seed.
pub fn chunk_rng(seed: u64, salt: u64, chunk: usize) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ salt.wrapping_mul(0x9E37_79B9_7F4A_7C15));
    rng.set_stream(chunk as u64);
    rng
}

/// Runs `f(rng, first_sample_index, count)` for every chunk of `samples` (in parallel on the
/// current rayon pool) and returns the chunk results in chunk order.
pub fn run_chunks<T, F>(samples: usize, seed: u64, salt: u64, f: F) -> Vec<T>
where
    T: Send,
    F: Fn(&mut ChaCha8Rng, usize, usize) -> T + Sync,
{
    run_chunks_of(CHUNK, samples, seed, salt, f)
}

/// [`run_chunks`] with chunks of `chunk` samples (a metric whose samples are expensive uses
/// smaller chunks: more parallelism per call, and finer steps for adaptive sampling).
pub fn run_chunks_of<T, F>(chunk: usize, samples: usize, seed: u64, salt: u64, f: F) -> Vec<T>
where
    T: Send,
    F: Fn(&mut ChaCha8Rng, usize, usize) -> T + Sync,
{
    run_chunks_until(chunk, samples, seed, salt, &NEVER, f)
}

/// A stop flag never raised: for computations that run to the end.
pub static NEVER: AtomicBool = AtomicBool::new(false);

/// [`run_chunks_of`] that can be stopped: a chunk that starts after `stop` is raised runs
/// `f` with a count of 0. A stopped run counts fewer samples than `samples`, and its result
/// is to be discarded (the caller raised `stop` because it no longer wants it).
pub fn run_chunks_until<T, F>(
    chunk: usize,
    samples: usize,
    seed: u64,
    salt: u64,
    stop: &AtomicBool,
    f: F,
) -> Vec<T>
where
    T: Send,
    F: Fn(&mut ChaCha8Rng, usize, usize) -> T + Sync,
{
    let chunk = chunk.max(1);
    let chunks = samples.div_ceil(chunk);
    (0..chunks)
        .into_par_iter()
        .map(|c| {
            let start = c * chunk;
            let count = if stop.load(Ordering::Relaxed) {
                0
            } else {
                chunk.min(samples - start)
            };
            let mut rng = chunk_rng(seed, salt, c);
            f(&mut rng, start, count)
        })
        .collect()
}
