//! The grasp planner (the report §I.C, extended): sample candidate contact pairs, score each
//! with a metric of the core, search the approach ring of the best ones with the full gripper
//! geometry, and return the top K distinct grasps, each with its 4x4 tip pose.
//!
//! Synchronous and deterministic for a seed on any number of threads; reports progress through
//! a callback and stops early when its cancel flag is set (checked inside every loop).

mod adaptive;
mod request;
pub mod sampler;

pub use crate::gripper::approach::{search_approach, Approach, ApproachCone, ApproachParams, Ring};
pub use request::{
    EmptyReason, PlanError, PlanEvent, PlanPhase, PlanRequest, PlanResult, PlanStats, PlannedGrasp,
    SupportPlaneSpec, MAX_CANDIDATES, MIN_D_THETA,
};
pub use sampler::{
    sample_candidates, sample_candidates_with_progress, SampleStats, SamplerKind, SamplerParams,
};

use crate::grasp::{Grasp, NormalsFrom};
use crate::gripper::{CollisionChecker, SupportPlane};
use crate::mechanics::contact::Contact;
use crate::mesh::Mesh;
use crate::metrics::RobustParams;
use crate::score::{score_grasp, Metric, ScoreSettings};
use nalgebra::{Point3, Vector3};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

/// The value of `metric` in `s` oriented so that higher is better (gravity resistance is
/// negated; force closure is 1 or 0).
pub fn oriented_score(score: &crate::score::GraspScore, metric: Metric) -> f64 {
    match metric {
        Metric::ForceClosure => f64::from(u8::from(score.force_closure.unwrap_or(false))),
        Metric::GravityResistance => -score.gravity_resistance.unwrap_or(f64::INFINITY),
        Metric::FerrariCanny => score.ferrari_canny.filter(|v| v.is_finite()).unwrap_or(0.0),
        Metric::FerrariCannyExact => score.ferrari_canny_exact.unwrap_or(0.0),
        Metric::RobustForceClosure => score
            .robust_force_closure
            .as_ref()
            .map(|r| r.p)
            .unwrap_or(0.0),
    }
}

/// A candidate as a grasp: pose from the contacts, pre-grasp opening of the gripper.
fn contact_grasp(c: &[Contact; 2], gripper: &crate::gripper::Gripper) -> Grasp {
    let d = (c[1].point - c[0].point).norm();
    Grasp {
        contacts: *c,
        tip_pose: crate::grasp::tip_pose_from_contacts(&c[0].point, &c[1].point),
        opening: gripper.pregrasp_opening(d).unwrap_or(d),
        normals_from: NormalsFrom::Mesh,
        warnings: Vec::new(),
    }
}

/// A candidate in the approach queue: higher score first, then lower index.
#[derive(Debug, PartialEq)]
struct Ranked(f64, usize);

impl Eq for Ranked {}

impl PartialOrd for Ranked {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}

impl Ord for Ranked {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&o.0).then(o.1.cmp(&self.1))
    }
}

/// Whether two grasps are the same for non-maximum suppression: centres closer than
/// `distance` (m) and closing axes within `angle` (rad, sign-insensitive).
fn same_grasp(a: &[Contact; 2], b: &[Contact; 2], distance: f64, angle: f64) -> bool {
    let ca = (a[0].point.coords + a[1].point.coords) * 0.5;
    let cb = (b[0].point.coords + b[1].point.coords) * 0.5;
    let ya = (a[1].point - a[0].point).normalize();
    let yb = (b[1].point - b[0].point).normalize();
    (ca - cb).norm() < distance && ya.dot(&yb).abs() >= angle.cos()
}

/// Plans grasps of `mesh` (see the module docs). `on_event` receives progress and each grasp
/// as soon as it is final; `cancel` stops the work (the result then says `cancelled`).
///
/// # Errors
/// [`PlanError`] when `req` is unusable (checked by [`PlanRequest::validate`] before any
/// work); an empty plan is a result with [`PlanResult::reason`], not an error.
///
/// # Example
///
/// Two grasps of a 5 x 4 x 6 cm box on a table, by the Sawyer gripper (opening 3-7.5 cm), from
/// 40 candidates ranked by robust force closure with 200 samples:
///
/// ```
/// use graspd_core::mesh::{Mesh, RepairOptions};
/// use graspd_core::planner::{plan, PlanEvent, PlanRequest};
/// use nalgebra::Vector3;
/// use std::sync::atomic::AtomicBool;
/// use std::sync::Mutex;
///
/// let raw = graspd_core::shapes::box_mesh(Vector3::new(0.05, 0.04, 0.06));
/// let mesh = Mesh::from_raw(raw, &RepairOptions::default()).unwrap();
/// let mut req = PlanRequest {
///     candidates: 40,
///     top: 2,
///     ..PlanRequest::default()
/// };
/// req.score.samples = 200;
/// // Grasps arrive through the callback as soon as they are final, best first.
/// let streamed = Mutex::new(Vec::new());
/// let on_event = |e: &PlanEvent| {
///     if let PlanEvent::Grasp(g) = e {
///         streamed.lock().unwrap().push(g.rank);
///     }
/// };
/// let result = plan(&mesh, &req, &on_event, &AtomicBool::new(false)).unwrap();
/// assert!(!result.cancelled);
/// assert_eq!(result.grasps.len(), 2);
/// assert_eq!(*streamed.lock().unwrap(), [1, 2]);
/// assert!(result.grasps[0].score >= result.grasps[1].score);
/// for g in &result.grasps {
///     // The contacts lie on opposite side faces (x = ±2.5 cm or y = ±2 cm; the table is in
///     // the way of a grasp across the height), as far apart as the fingers can open.
///     let [a, b] = g.contacts;
///     let opposite = |k: usize, h: f64| {
///         (a[k].abs() - h).abs() < 1e-6 && (b[k].abs() - h).abs() < 1e-6 && a[k] * b[k] < 0.0
///     };
///     assert!(opposite(0, 0.025) || opposite(1, 0.02), "{a:?} {b:?}");
///     assert!(g.contact_distance <= result.gripper.max_opening);
///     assert_eq!(g.metrics.force_closure, Some(true));
/// }
/// ```
pub fn plan(
    mesh: &Mesh,
    req: &PlanRequest,
    on_event: &(dyn Fn(&PlanEvent) + Sync),
    cancel: &AtomicBool,
) -> Result<PlanResult, PlanError> {
    req.validate()?;
    let t0 = Instant::now();
    let gripper = &req.gripper;
    let up = -Vector3::from(req.score.gravity_direction).normalize();
    let mut stats = PlanStats::default();

    // 1. Candidates.
    let sp = SamplerParams {
        kind: req.sampler,
        count: req.candidates,
        min_distance: gripper.min_opening.max(1e-4),
        max_distance: gripper.max_opening,
        mu: req.score.mu,
        seed: req.seed,
        attempts_per_candidate: req.attempts_per_candidate,
    };
    let sampled = |done: usize| {
        on_event(&PlanEvent::Progress {
            phase: PlanPhase::Sampled,
            done,
            total: req.candidates,
        })
    };
    let (cands, sstats) = sampler::sample_candidates_with_progress(mesh, &sp, cancel, &sampled);
    stats.sampled = sstats;
    stats.sample_s = t0.elapsed().as_secs_f64();
    let finish = |grasps: Vec<PlannedGrasp>, reason: Option<EmptyReason>, mut stats: PlanStats| {
        stats.total_s = t0.elapsed().as_secs_f64();
        let cancelled = cancel.load(Ordering::Relaxed);
        Ok(PlanResult {
            reason: if grasps.is_empty() { reason } else { None },
            grasps,
            gripper: gripper.clone(),
            stats,
            cancelled,
        })
    };
    if cancel.load(Ordering::Relaxed) {
        return finish(Vec::new(), Some(EmptyReason::Cancelled), stats);
    }
    if cands.is_empty() {
        return finish(Vec::new(), Some(EmptyReason::NoCandidatesInReach), stats);
    }

    // 2. Score every candidate with the primary metric.
    let t1 = Instant::now();
    let grasps: Vec<Grasp> = cands.iter().map(|c| contact_grasp(c, gripper)).collect();
    let total = cands.len();
    // Whether a candidate's score used every Monte Carlo sample (adaptive scoring stops early).
    let mut complete = vec![true; total];
    let scores: Vec<Option<f64>> = if req.metric == Metric::RobustForceClosure && req.adaptive {
        let p = RobustParams {
            seed: req.seed,
            ..req.score.robust_params()
        };
        let keep = (4 * req.top).max(16);
        let progress = |samples: usize| {
            on_event(&PlanEvent::Progress {
                phase: PlanPhase::Scored,
                done: samples,
                total: total * req.score.samples,
            });
        };
        match adaptive::adaptive_rfc(mesh, &grasps, req.score.mu, &p, keep, cancel, &progress) {
            Some(v) => {
                stats.samples_used = v.iter().map(|x| x.1).sum();
                for (done, x) in complete.iter_mut().zip(&v) {
                    *done = x.1 >= req.score.samples;
                }
                v.into_iter().map(|x| Some(x.0)).collect()
            }
            None => vec![None; total],
        }
    } else {
        let mut primary: ScoreSettings = req.score.clone();
        primary.metrics = vec![req.metric];
        let scored_count = AtomicUsize::new(0);
        grasps
            .par_iter()
            .enumerate()
            .map(|(i, g)| {
                if cancel.load(Ordering::Relaxed) {
                    return None;
                }
                let mut s = primary.clone();
                s.seed = req.seed.wrapping_add(i as u64);
                let v = oriented_score(&score_grasp(mesh, g, i, &s), req.metric);
                let done = scored_count.fetch_add(1, Ordering::Relaxed) + 1;
                if done % 64 == 0 || done == total {
                    on_event(&PlanEvent::Progress {
                        phase: PlanPhase::Scored,
                        done,
                        total,
                    });
                }
                Some(v)
            })
            .collect()
    };
    stats.score_s = t1.elapsed().as_secs_f64();
    if cancel.load(Ordering::Relaxed) {
        return finish(Vec::new(), Some(EmptyReason::Cancelled), stats);
    }
    let mut order: Vec<(usize, f64)> = scores
        .iter()
        .enumerate()
        .filter_map(|(i, s)| s.map(|v| (i, v)))
        .collect();
    stats.scored = order.len();
    let closed = |v: f64| match req.metric {
        Metric::GravityResistance => v.is_finite(),
        _ => v > 0.0,
    };
    stats.in_force_closure = cands
        .iter()
        .filter(|c| crate::metrics::line_test(c, req.score.mu).in_closure)
        .count();
    order.retain(|(_, v)| closed(*v) && req.min_score.is_none_or(|m| *v >= m));
    if order.is_empty() {
        return finish(Vec::new(), Some(EmptyReason::NoneInForceClosure), stats);
    }

    // 3. Approach search, best first, with non-maximum suppression, until K grasps.
    let t2 = Instant::now();
    let plane = match &req.support_plane {
        SupportPlaneSpec::Auto => Some(SupportPlane::under(mesh, &up)),
        SupportPlaneSpec::None => None,
        SupportPlaneSpec::Custom { point, normal } => Some(SupportPlane {
            point: Point3::from(*point),
            normal: Vector3::from(*normal).normalize(),
        }),
    };
    let ap = ApproachParams {
        d_theta: req.d_theta,
        standoff: req.standoff,
        up,
        cone: req.approach_cone,
    };
    // One checker for the whole plan: building a local crop costs more than a search.
    let checker = CollisionChecker::new(mesh, plane);
    let mut accepted: Vec<PlannedGrasp> = Vec::new();
    let mut accepted_contacts: Vec<[Contact; 2]> = Vec::new();
    // Best first; ties by candidate index (deterministic). A candidate whose adaptive score is
    // partial gets its full samples before it is searched, and goes back in the queue.
    let mut queue: std::collections::BinaryHeap<Ranked> =
        order.into_iter().map(|(i, v)| Ranked(v, i)).collect();
    let full_params = RobustParams {
        seed: req.seed,
        ..req.score.robust_params()
    };
    while let Some(Ranked(score, i)) = queue.pop() {
        if accepted.len() >= req.top || cancel.load(Ordering::Relaxed) {
            break;
        }
        if !complete[i] {
            let p = RobustParams {
                seed: full_params.seed.wrapping_add(i as u64),
                ..full_params
            };
            let full = crate::metrics::robust_force_closure(mesh, &grasps[i], req.score.mu, &p).p;
            complete[i] = true;
            stats.completed += 1;
            if closed(full) && req.min_score.is_none_or(|m| full >= m) {
                queue.push(Ranked(full, i));
            }
            continue;
        }
        let c = &cands[i];
        if accepted_contacts
            .iter()
            .any(|a| same_grasp(a, c, req.nms_distance, req.nms_angle))
        {
            stats.suppressed += 1;
            continue;
        }
        stats.approach_searched += 1;
        let found = search_approach(&checker, gripper, c, &ap);
        on_event(&PlanEvent::Progress {
            phase: PlanPhase::ApproachSearched,
            done: stats.approach_searched,
            total: req.top,
        });
        let Some((approach, pose, opening)) = found else {
            stats.all_approaches_collide += 1;
            continue;
        };
        let grasp = Grasp {
            contacts: *c,
            tip_pose: pose,
            opening,
            normals_from: NormalsFrom::Mesh,
            warnings: Vec::new(),
        };
        let mut s = req.score.clone();
        s.seed = req.seed.wrapping_add(i as u64);
        let metrics = score_grasp(mesh, &grasp, i, &s);
        let planned = PlannedGrasp::new(accepted.len() + 1, i, score, &grasp, approach, metrics);
        on_event(&PlanEvent::Grasp(Box::new(planned.clone())));
        accepted_contacts.push(*c);
        accepted.push(planned);
    }
    stats.approach_s = t2.elapsed().as_secs_f64();
    let reason = if cancel.load(Ordering::Relaxed) {
        EmptyReason::Cancelled
    } else {
        EmptyReason::AllApproachesCollide
    };
    finish(accepted, Some(reason), stats)
}
