//! Candidate contact pairs for the planner (seeded, parallel, deterministic).
//!
//! - `uniform_pairs` (the report's §I.C): two surface points drawn area-weighted, kept when
//!   their distance fits the gripper's opening range.
//! - `antipodal`: a surface point, a direction drawn uniformly (by solid angle) inside its
//!   friction cone about the inward normal, and a ray cast through the object to the far
//!   wall; kept when the pair fits the opening. This answers the report's scalability concern:
//!   on large objects random pairs rarely fall within reach, antipodal pairs do by construction.
//!
//! Candidates are drawn in chunks of [`CHUNK`] kept pairs, chunk `c` from its own ChaCha8
//! stream, so a seed gives the same candidates in the same order on any number of threads.

use crate::mechanics::contact::Contact;
use crate::mesh::Mesh;
use crate::metrics::montecarlo::chunk_rng;
use nalgebra::Vector3;
use rand::Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicBool, Ordering};

/// Kept candidates per chunk.
pub const CHUNK: usize = 16;

/// The candidate sampler.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum SamplerKind {
    /// Friction-cone rays through the object.
    #[default]
    Antipodal,
    /// Two independent area-weighted surface points (the report's).
    UniformPairs,
}

impl std::str::FromStr for SamplerKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "antipodal" => Ok(Self::Antipodal),
            "uniform_pairs" | "uniform-pairs" => Ok(Self::UniformPairs),
            _ => Err(format!(
                "unknown sampler {s:?}: expected antipodal or uniform_pairs"
            )),
        }
    }
}

/// What the sampler did.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct SampleStats {
    /// Pairs drawn (kept or not).
    pub attempts: usize,
    /// Pairs kept.
    pub kept: usize,
}

impl SampleStats {
    /// Kept / attempts.
    pub fn kept_fraction(&self) -> f64 {
        if self.attempts == 0 {
            0.0
        } else {
            self.kept as f64 / self.attempts as f64
        }
    }
}

/// Sampler settings: opening range (m), friction coefficient, seed and attempt budget.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SamplerParams {
    /// Which sampler.
    pub kind: SamplerKind,
    /// Candidates wanted.
    pub count: usize,
    /// Smallest contact distance kept (m).
    pub min_distance: f64,
    /// Largest contact distance kept (m).
    pub max_distance: f64,
    /// Friction coefficient (antipodal cone half-angle `atan mu`).
    pub mu: f64,
    /// Seed.
    pub seed: u64,
    /// Draws allowed per wanted candidate before giving up.
    pub attempts_per_candidate: usize,
}

const SALT: u64 = 0xCA4D;

fn draw(mesh: &Mesh, p: &SamplerParams, rng: &mut impl Rng) -> Option<[Contact; 2]> {
    let (a, na, _) = mesh.sample_surface(rng);
    match p.kind {
        SamplerKind::UniformPairs => {
            let (b, nb, _) = mesh.sample_surface(rng);
            let d = (b - a).norm();
            (d >= p.min_distance && d <= p.max_distance)
                .then(|| [Contact::new(a, na), Contact::new(b, nb)])
        }
        SamplerKind::Antipodal => {
            // Uniform direction in the cone of half-angle atan(mu) about the inward normal.
            let cos_max = p.mu.atan().cos();
            let cos_t = 1.0 - rng.random::<f64>() * (1.0 - cos_max);
            let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
            let phi = rng.random::<f64>() * std::f64::consts::TAU;
            let axis = -na;
            let u = crate::mechanics::contact::look_at(&axis);
            let dir: Vector3<f64> = u * Vector3::new(sin_t * phi.cos(), sin_t * phi.sin(), cos_t);
            // The fingers close from outside, so the partner is the line's last exit from the
            // solid within reach (through a bore or a gap, not the first wall it leaves).
            let mut last = None;
            let mut inside = true;
            let mut from = a + dir * 1e-7;
            let mut travelled = 0.0;
            for _ in 0..64 {
                let Some(hit) = mesh.cast_ray(&from, &dir, p.max_distance - travelled) else {
                    break;
                };
                travelled += hit.toi + 1e-7;
                inside = hit.normal.dot(&dir) <= 0.0;
                if !inside {
                    last = Some(hit);
                }
                from = hit.point + dir * 1e-7;
                if travelled >= p.max_distance {
                    break;
                }
            }
            // Still inside the solid at the reach limit: no finger could close there.
            if inside {
                return None;
            }
            let hit = last?;
            let d = (hit.point - a).norm();
            (d >= p.min_distance && d <= p.max_distance)
                .then(|| [Contact::new(a, na), Contact::new(hit.point, hit.normal)])
        }
    }
}

/// Draws up to `p.count` candidate pairs; stops early when `cancel` is set.
pub fn sample_candidates(
    mesh: &Mesh,
    p: &SamplerParams,
    cancel: &AtomicBool,
) -> (Vec<[Contact; 2]>, SampleStats) {
    sample_candidates_with_progress(mesh, p, cancel, &|_| {})
}

/// [`sample_candidates`], calling `progress(kept_so_far)` as each chunk of candidates is
/// done (from the worker threads; the counts grow monotonically in call order). The result
/// is the same.
pub fn sample_candidates_with_progress(
    mesh: &Mesh,
    p: &SamplerParams,
    cancel: &AtomicBool,
    progress: &(dyn Fn(usize) + Sync),
) -> (Vec<[Contact; 2]>, SampleStats) {
    let chunks = p.count.div_ceil(CHUNK);
    let kept = std::sync::Mutex::new(0usize);
    let budget = CHUNK * p.attempts_per_candidate.max(1);
    let parts: Vec<(Vec<[Contact; 2]>, usize)> = (0..chunks)
        .into_par_iter()
        .map(|c| {
            let want = CHUNK.min(p.count - c * CHUNK);
            let mut rng = chunk_rng(p.seed, SALT, c);
            let mut out = Vec::with_capacity(want);
            let mut attempts = 0;
            while out.len() < want && attempts < budget {
                if attempts % 64 == 0 && cancel.load(Ordering::Relaxed) {
                    break;
                }
                attempts += 1;
                if let Some(pair) = draw(mesh, p, &mut rng) {
                    out.push(pair);
                }
            }
            {
                let mut k = kept.lock().expect("progress lock");
                *k += out.len();
                progress(*k);
            }
            (out, attempts)
        })
        .collect();
    let mut stats = SampleStats::default();
    let mut all = Vec::with_capacity(p.count);
    for (v, a) in parts {
        stats.attempts += a;
        stats.kept += v.len();
        all.extend(v);
    }
    (all, stats)
}
