//! Adaptive Monte Carlo scoring of candidates by a probability metric (robust force closure,
//! lift probability), after Dex-Net's bandit-style allocation (Mahler et al. 2016): every
//! candidate starts with one chunk of samples; after each round, candidates whose 95 % Wilson
//! upper bound falls below the `keep`-th best lower bound stop sampling, the others double
//! their samples, until the contenders have the full `samples`. Losers keep their partial
//! estimates (they rank below the contenders anyway). Each chunk uses the same RNG stream as
//! the full-sample metric, so contenders' scores are exactly the full-sample values, on any
//! number of threads.

use crate::metrics::stats::wilson95;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};

/// Per-candidate state.
#[derive(Debug, Clone, Copy, Default)]
struct Arm {
    successes: usize,
    chunks: usize,
    active: bool,
}

/// Scores `count` candidates by a probability metric of `samples` samples, drawn in chunks of
/// `chunk`, with adaptive sampling: `successes(i, chunks)` counts candidate `i`'s successes in those chunks of its
/// own seeded streams. Returns `(p, samples used)` per candidate (`None` if cancelled) and
/// calls `progress(round_samples_total)` after each round.
pub fn adaptive_scores(
    count: usize,
    samples: usize,
    chunk: usize,
    keep: usize,
    cancel: &AtomicBool,
    progress: &(dyn Fn(usize) + Sync),
    successes: &(dyn Fn(usize, std::ops::Range<usize>) -> usize + Sync),
) -> Option<Vec<(f64, usize)>> {
    let chunk = chunk.max(1);
    let total_chunks = samples.div_ceil(chunk);
    let samples_of = |chunks: usize| (chunks * chunk).min(samples);
    let mut arms = vec![
        Arm {
            active: true,
            ..Arm::default()
        };
        count
    ];
    let mut target = 1usize;
    loop {
        let updates: Vec<(usize, usize, usize)> = arms
            .par_iter()
            .enumerate()
            .filter(|(_, a)| a.active && a.chunks < target.min(total_chunks))
            .map(|(i, a)| {
                if cancel.load(Ordering::Relaxed) {
                    return (i, 0, a.chunks);
                }
                let upto = target.min(total_chunks);
                (i, successes(i, a.chunks..upto), upto)
            })
            .collect();
        if cancel.load(Ordering::Relaxed) {
            return None;
        }
        for (i, s, upto) in updates {
            arms[i].successes += s;
            arms[i].chunks = upto;
        }
        progress(arms.iter().map(|a| samples_of(a.chunks)).sum());
        // Threshold: the keep-th best lower bound.
        let mut lowers: Vec<f64> = arms
            .iter()
            .map(|a| wilson95(a.successes, samples_of(a.chunks))[0])
            .collect();
        lowers.sort_by(|a, b| b.total_cmp(a));
        let threshold = lowers.get(keep.saturating_sub(1)).copied().unwrap_or(0.0);
        for a in arms.iter_mut().filter(|a| a.active) {
            if wilson95(a.successes, samples_of(a.chunks))[1] < threshold {
                a.active = false;
            }
        }
        if target >= total_chunks || !arms.iter().any(|a| a.active && a.chunks < total_chunks) {
            break;
        }
        target = (target * 2).min(total_chunks);
    }
    Some(
        arms.iter()
            .map(|a| {
                let n = samples_of(a.chunks);
                (
                    if n == 0 {
                        0.0
                    } else {
                        a.successes as f64 / n as f64
                    },
                    n,
                )
            })
            .collect(),
    )
}
