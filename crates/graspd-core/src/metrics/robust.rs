//! Robust force closure (the report §I.B.3, eq. 6): `Q = P(F(μ̂, M) = 1)`, the probability that
//! the grasp stays in force closure when perturbed, estimated from `N` samples with a 95 %
//! Wilson interval. Dimensionless, in [0, 1]; higher is better.
//!
//! Modes:
//! - `contacts` (the report's): each contact's world x and y get independent `N(0, σ²)` noise,
//!   the point is snapped back to the closest surface point and that face's normal is read
//!   (the baseline's default reading), then the two-contact line test decides.
//! - `pose` (the variant the report skipped as too slow): the gripper tip pose is perturbed in
//!   its own frame — translation `N(0, σ²)` per axis, rotation `exp(ω^)` with `ω ~ N(0, σ_r²)`
//!   per axis — and the gripper's pads are closed on the mesh again ([`close_pads`]) to find
//!   both contacts and normals; a pad that misses counts as a failure.

use super::force_closure::line_test_passes;
use super::montecarlo::{run_chunks_until, CHUNK, NEVER};
use super::stats::wilson95;
use crate::grasp::{close_pads, Grasp};
use crate::gripper::Gripper;
use crate::mesh::Mesh;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};
use std::sync::atomic::AtomicBool;

/// What is perturbed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum RobustMode {
    /// Contact points' world x and y (the report's).
    #[default]
    Contacts,
    /// The gripper pose in SE(3), with the fingers closed again.
    Pose,
}

impl std::str::FromStr for RobustMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "contacts" => Ok(Self::Contacts),
            "pose" => Ok(Self::Pose),
            _ => Err(format!(
                "unknown robust force closure mode {s:?}: expected contacts or pose"
            )),
        }
    }
}

/// Parameters of [`robust_force_closure`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RobustParams {
    /// Number of perturbed samples.
    pub samples: usize,
    /// Translation noise standard deviation (m).
    pub sigma: f64,
    /// Rotation noise standard deviation per axis (rad), pose mode.
    pub rotation_sigma: f64,
    /// What is perturbed.
    pub mode: RobustMode,
    /// Contacts mode: snap perturbed points to the surface and re-read normals.
    pub snap: bool,
    /// RNG seed.
    pub seed: u64,
}

impl Default for RobustParams {
    /// The report's settings: 1000 samples, σ = 5 mm; rotation σ 0.05 rad for pose mode.
    fn default() -> Self {
        Self {
            samples: 1000,
            sigma: 0.005,
            rotation_sigma: 0.05,
            mode: RobustMode::Contacts,
            snap: true,
            seed: 0,
        }
    }
}

/// Result of [`robust_force_closure`].
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct RobustForceClosure {
    /// Estimated probability of force closure.
    pub p: f64,
    /// 95 % Wilson score interval of `p`.
    pub ci95: [f64; 2],
    /// Samples in force closure.
    pub successes: usize,
    /// Samples drawn.
    pub samples: usize,
    /// The mode used.
    pub mode: RobustMode,
}

const SALT: u64 = 0x5FC;

fn normal3(rng: &mut impl Rng, s: f64) -> Vector3<f64> {
    Vector3::new(
        rng.sample::<f64, _>(StandardNormal),
        rng.sample::<f64, _>(StandardNormal),
        rng.sample::<f64, _>(StandardNormal),
    ) * s
}

/// One perturbed sample: whether it stays in force closure.
fn sample_ok(
    mesh: &Mesh,
    grasp: &Grasp,
    gripper: &Gripper,
    cos_half: f64,
    p: &RobustParams,
    rng: &mut impl Rng,
) -> bool {
    match p.mode {
        RobustMode::Contacts => {
            let mut pts = [grasp.contacts[0].point; 2];
            let mut nrm = [grasp.contacts[0].normal; 2];
            for i in 0..2 {
                let dx: f64 = rng.sample::<f64, _>(StandardNormal) * p.sigma;
                let dy: f64 = rng.sample::<f64, _>(StandardNormal) * p.sigma;
                let q = grasp.contacts[i].point + Vector3::new(dx, dy, 0.0);
                if p.snap {
                    // The unperturbed contact bounds the distance to the surface.
                    let bound = (q - grasp.contacts[i].point).norm() * (1.0 + 1e-9) + 1e-12;
                    let (point, normal) = mesh.closest_point_fast(&q, bound).unwrap_or_else(|| {
                        let sp = mesh.closest_point(&q);
                        (sp.point, sp.normal)
                    });
                    pts[i] = point;
                    nrm[i] = normal;
                } else {
                    pts[i] = q;
                    nrm[i] = grasp.contacts[i].normal;
                }
            }
            line_test_passes(&pts[0], &nrm[0], &pts[1], &nrm[1], cos_half)
        }
        RobustMode::Pose => {
            let t = normal3(rng, p.sigma);
            let w = normal3(rng, p.rotation_sigma);
            let delta =
                Isometry3::from_parts(Translation3::from(t), UnitQuaternion::from_scaled_axis(w));
            let pose = grasp.tip_pose * delta;
            match close_pads(mesh, gripper, &pose, grasp.opening).map(|c| c.contacts()) {
                Ok(c) => line_test_passes(
                    &c[0].point,
                    &c[0].normal,
                    &c[1].point,
                    &c[1].normal,
                    cos_half,
                ),
                Err(_) => false,
            }
        }
    }
}

/// Successes among the samples of chunks `chunks` (of [`super::montecarlo::CHUNK`] samples
/// each, the same streams as [`robust_force_closure`]), computed sequentially: the building
/// block of adaptive sampling, where a caller adds chunks only to candidates still in contention.
pub fn robust_successes(
    mesh: &Mesh,
    grasp: &Grasp,
    gripper: &Gripper,
    mu: f64,
    params: &RobustParams,
    chunks: std::ops::Range<usize>,
) -> usize {
    let cos_half = mu.atan().cos();
    let chunk = super::montecarlo::CHUNK;
    chunks
        .map(|c| {
            let start = c * chunk;
            let count = chunk.min(params.samples.saturating_sub(start));
            let mut rng = super::montecarlo::chunk_rng(params.seed, SALT, c);
            (0..count)
                .filter(|_| sample_ok(mesh, grasp, gripper, cos_half, params, &mut rng))
                .count()
        })
        .sum()
}

/// Robust force closure of `grasp` on `mesh` with friction coefficient `mu` (bit-identical for
/// a seed on any number of threads); pose mode closes `gripper`'s pads.
pub fn robust_force_closure(
    mesh: &Mesh,
    grasp: &Grasp,
    gripper: &Gripper,
    mu: f64,
    params: &RobustParams,
) -> RobustForceClosure {
    robust_force_closure_until(mesh, grasp, gripper, mu, params, &NEVER)
}

/// [`robust_force_closure`] that stops drawing samples once `stop` is raised (its result is
/// then to be discarded; see [`run_chunks_until`]).
pub fn robust_force_closure_until(
    mesh: &Mesh,
    grasp: &Grasp,
    gripper: &Gripper,
    mu: f64,
    params: &RobustParams,
    stop: &AtomicBool,
) -> RobustForceClosure {
    let cos_half = mu.atan().cos();
    let counts = run_chunks_until(
        CHUNK,
        params.samples,
        params.seed,
        SALT,
        stop,
        |rng, _, count| {
            (0..count)
                .filter(|_| sample_ok(mesh, grasp, gripper, cos_half, params, rng))
                .count()
        },
    );
    let successes: usize = counts.iter().sum();
    let n = params.samples;
    RobustForceClosure {
        p: if n == 0 {
            0.0
        } else {
            successes as f64 / n as f64
        },
        ci95: wilson95(successes, n),
        successes,
        samples: n,
        mode: params.mode,
    }
}
