//! Ferrari-Canny quality, sampled as in the report (§I.B.2, eqs. 3-5):
//! `Q = min over N unit wrenches w of 1 / sqrt(LQ(w))`, `LQ(w) = min ||f||² s.t. f ∈ FC,
//! G f = w`, the wrenches drawn from a 6-D standard normal and normalised. Units: 1/N
//! (wrench magnitude resisted per newton of contact force); higher is better.
//!
//! Following the report (and the baseline's reading), samples with no feasible forces are
//! skipped; `Q = inf` if every sample is infeasible. The exact value is in
//! [`super::ferrari_canny_exact()`].

use super::montecarlo::{run_chunks_until, CHUNK, NEVER};
use crate::mechanics::forces::ForceProblem;
use crate::mechanics::wrench::Wrench;
use rand::Rng;
use rand_distr::StandardNormal;
use serde::Serialize;
use std::sync::atomic::AtomicBool;

/// Result of [`ferrari_canny_sampled`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SampledFerrariCanny {
    /// `Q` (1/N); higher is better.
    #[serde(serialize_with = "crate::json::f64_or_inf")]
    pub value: f64,
    /// The sampled unit wrench attaining the minimum (the worst one found).
    pub worst_wrench: Option<[f64; 6]>,
    /// Samples drawn.
    pub samples: usize,
    /// Samples with feasible contact forces.
    pub feasible: usize,
}

const SALT: u64 = 0xFC;

/// A unit wrench from a 6-D standard normal, normalised.
pub fn random_unit_wrench(rng: &mut impl Rng) -> Wrench {
    loop {
        let w = Wrench::from_fn(|_, _| rng.sample(StandardNormal));
        let n = w.norm();
        if n > 1e-12 {
            return w / n;
        }
    }
}

/// Sampled Ferrari-Canny with `samples` wrenches and `seed` (bit-identical on any number of
/// threads).
pub fn ferrari_canny_sampled(
    problem: &ForceProblem,
    samples: usize,
    seed: u64,
) -> SampledFerrariCanny {
    ferrari_canny_sampled_until(problem, samples, seed, &NEVER)
}

/// [`ferrari_canny_sampled`] that stops drawing wrenches once `stop` is raised (its result
/// is then to be discarded; see [`run_chunks_until`]).
pub fn ferrari_canny_sampled_until(
    problem: &ForceProblem,
    samples: usize,
    seed: u64,
    stop: &AtomicBool,
) -> SampledFerrariCanny {
    let parts = run_chunks_until(CHUNK, samples, seed, SALT, stop, |rng, _, count| {
        let mut best = (f64::NEG_INFINITY, None, 0usize);
        for _ in 0..count {
            let w = random_unit_wrench(rng);
            if let Some(h) = problem.min_norm(&w) {
                best.2 += 1;
                if h > best.0 {
                    best.0 = h;
                    best.1 = Some(w);
                }
            }
        }
        best
    });
    let mut worst = (f64::NEG_INFINITY, None);
    let mut feasible = 0;
    for (h, w, n) in parts {
        feasible += n;
        if h > worst.0 {
            worst = (h, w);
        }
    }
    SampledFerrariCanny {
        value: if feasible == 0 {
            f64::INFINITY
        } else {
            1.0 / worst.0
        },
        worst_wrench: worst.1.map(|w| [w[0], w[1], w[2], w[3], w[4], w[5]]),
        samples,
        feasible,
    }
}
