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
    MAX_CANDIDATES, MIN_D_THETA,
};
pub use sampler::{
    sample_candidates, sample_candidates_with_progress, SampleStats, SamplerKind, SamplerParams,
};

use crate::grasp::{Grasp, NormalsFrom};
use crate::gripper::CollisionChecker;
use crate::mechanics::contact::Contact;
use crate::mesh::Mesh;
use crate::metrics::RobustParams;
use crate::score::{score_grasp, Metric, ScoreSettings};
use nalgebra::Vector3;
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
        Metric::LiftProbability => score.lift_probability.as_ref().map_or(0.0, |l| l.p),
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

/// Whether the oriented score `v` of a candidate ranked by `metric` means a grasp at all:
/// finite gravity resistance, or a positive value of any other metric.
fn closed(metric: Metric, v: f64) -> bool {
    match metric {
        Metric::GravityResistance => v.is_finite(),
        _ => v > 0.0,
    }
}

/// Whether a candidate with oriented score `v` may be planned: [`closed`], and at least the
/// request's `min_score` when it has one.
fn qualifies(req: &PlanRequest, v: f64) -> bool {
    closed(req.metric, v) && req.min_score.is_none_or(|m| v >= m)
}

/// The primary scores of the candidates, in candidate order.
struct Scores {
    /// The oriented score of each candidate (`None` when cancelled before it was scored).
    values: Vec<Option<f64>>,
    /// Whether each candidate's score used every Monte Carlo sample (adaptive scoring stops
    /// early on the hopeless ones).
    complete: Vec<bool>,
}

/// One plan's inputs, shared by its phases.
struct Planning<'a> {
    mesh: &'a Mesh,
    req: &'a PlanRequest,
    on_event: &'a (dyn Fn(&PlanEvent) + Sync),
    cancel: &'a AtomicBool,
}

impl Planning<'_> {
    /// Whether the caller asked the plan to stop.
    fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }

    /// Reports `done` of `total` in `phase`.
    fn progress(&self, phase: PlanPhase, done: usize, total: usize) {
        (self.on_event)(&PlanEvent::Progress { phase, done, total });
    }

    /// Phase 1: draws the candidate contact pairs with the request's sampler, within the
    /// gripper's opening range, into `stats.sampled`.
    fn sample(&self, stats: &mut PlanStats) -> Vec<[Contact; 2]> {
        let req = self.req;
        let sp = SamplerParams {
            kind: req.sampler,
            count: req.candidates,
            min_distance: req.gripper.min_opening.max(1e-4),
            max_distance: req.gripper.max_opening,
            mu: req.score.mu,
            seed: req.seed,
            attempts_per_candidate: req.attempts_per_candidate,
        };
        let sampled = |done: usize| self.progress(PlanPhase::Sampled, done, req.candidates);
        let (cands, sstats) =
            sampler::sample_candidates_with_progress(self.mesh, &sp, self.cancel, &sampled);
        stats.sampled = sstats;
        cands
    }

    /// Phase 2: scores every candidate grasp with the primary metric, adaptively for robust
    /// force closure (when the request allows it), with every sample otherwise.
    fn score(&self, grasps: &[Grasp], stats: &mut PlanStats) -> Scores {
        if self.req.metric == Metric::RobustForceClosure && self.req.adaptive {
            self.score_adaptive(grasps, stats)
        } else {
            Scores {
                values: self.score_full(grasps),
                complete: vec![true; grasps.len()],
            }
        }
    }

    /// Robust force closure by adaptive Monte Carlo (the `4 * top` best, at least 16, get
    /// every sample; see [`adaptive::adaptive_scores`]); counts the samples in
    /// `stats.samples_used`.
    fn score_adaptive(&self, grasps: &[Grasp], stats: &mut PlanStats) -> Scores {
        let req = self.req;
        let total = grasps.len();
        let p = RobustParams {
            seed: req.seed,
            ..req.score.robust_params()
        };
        let keep = (4 * req.top).max(16);
        let progress = |samples: usize| {
            self.progress(PlanPhase::Scored, samples, total * req.score.samples);
        };
        let gripper = &req.gripper;
        // Candidate i's seed is the base seed offset by i, as in the full-sample path.
        let successes = |i: usize, chunks: std::ops::Range<usize>| {
            let p = RobustParams {
                seed: p.seed.wrapping_add(i as u64),
                ..p
            };
            crate::metrics::robust_successes(self.mesh, &grasps[i], gripper, req.score.mu, &p, chunks)
        };
        match adaptive::adaptive_scores(
            total,
            p.samples,
            keep,
            self.cancel,
            &progress,
            &successes,
        ) {
            Some(v) => {
                stats.samples_used = v.iter().map(|x| x.1).sum();
                Scores {
                    complete: v.iter().map(|x| x.1 >= req.score.samples).collect(),
                    values: v.into_iter().map(|x| Some(x.0)).collect(),
                }
            }
            None => Scores {
                values: vec![None; total],
                complete: vec![true; total],
            },
        }
    }

    /// The primary metric of every candidate in parallel, candidate `i` with seed
    /// `seed + i`; progress every 64 candidates.
    fn score_full(&self, grasps: &[Grasp]) -> Vec<Option<f64>> {
        let req = self.req;
        let total = grasps.len();
        let mut primary: ScoreSettings = req.score.clone();
        primary.metrics = vec![req.metric];
        let scored_count = AtomicUsize::new(0);
        grasps
            .par_iter()
            .enumerate()
            .map(|(i, g)| {
                if self.cancelled() {
                    return None;
                }
                let mut s = primary.clone();
                s.seed = req.seed.wrapping_add(i as u64);
                let v = oriented_score(&score_grasp(self.mesh, g, i, &s), req.metric);
                let done = scored_count.fetch_add(1, Ordering::Relaxed) + 1;
                if done % 64 == 0 || done == total {
                    self.progress(PlanPhase::Scored, done, total);
                }
                Some(v)
            })
            .collect()
    }

    /// Phase 3: the scored candidates that [`qualify`](qualifies), as (index, score) in
    /// candidate order; counts `stats.scored` and `stats.in_force_closure`.
    fn rank(
        &self,
        cands: &[[Contact; 2]],
        scores: &[Option<f64>],
        stats: &mut PlanStats,
    ) -> Vec<(usize, f64)> {
        let mut order: Vec<(usize, f64)> = scores
            .iter()
            .enumerate()
            .filter_map(|(i, s)| s.map(|v| (i, v)))
            .collect();
        stats.scored = order.len();
        stats.in_force_closure = cands
            .iter()
            .filter(|c| crate::metrics::line_test(c, self.req.score.mu).in_closure)
            .count();
        order.retain(|(_, v)| qualifies(self.req, *v));
        order
    }

    /// Phase 4: searches the approach ring of the ranked candidates, best first (ties by
    /// lower index), until `top` grasps are accepted: a candidate whose adaptive score is
    /// partial first gets every sample and goes back in the queue; one within the NMS
    /// distance and angle of an accepted grasp is suppressed; one with a collision-free
    /// approach is accepted, its metrics recomputed at its pose, and reported at once.
    fn search(
        &self,
        cands: &[[Contact; 2]],
        grasps: &[Grasp],
        order: Vec<(usize, f64)>,
        mut complete: Vec<bool>,
        stats: &mut PlanStats,
    ) -> Vec<PlannedGrasp> {
        let (req, mesh) = (self.req, self.mesh);
        let up = -Vector3::from(req.score.gravity_direction).normalize();
        let ap = ApproachParams {
            d_theta: req.d_theta,
            standoff: req.standoff,
            up,
            cone: req.approach_cone,
        };
        // One checker for the whole plan: building a local crop costs more than a search.
        let checker = CollisionChecker::new(mesh, req.support_plane.resolve(mesh, &up));
        let mut accepted: Vec<PlannedGrasp> = Vec::new();
        let mut accepted_contacts: Vec<[Contact; 2]> = Vec::new();
        let mut queue: std::collections::BinaryHeap<Ranked> =
            order.into_iter().map(|(i, v)| Ranked(v, i)).collect();
        let full_params = RobustParams {
            seed: req.seed,
            ..req.score.robust_params()
        };
        while let Some(Ranked(score, i)) = queue.pop() {
            if accepted.len() >= req.top || self.cancelled() {
                break;
            }
            if !complete[i] {
                let p = RobustParams {
                    seed: full_params.seed.wrapping_add(i as u64),
                    ..full_params
                };
                let full =
                    crate::metrics::robust_force_closure(mesh, &grasps[i], &req.gripper, req.score.mu, &p).p;
                complete[i] = true;
                stats.completed += 1;
                if qualifies(req, full) {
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
            let found = search_approach(&checker, &req.gripper, c, &ap);
            self.progress(
                PlanPhase::ApproachSearched,
                stats.approach_searched,
                req.top,
            );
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
            let planned =
                PlannedGrasp::new(accepted.len() + 1, i, score, &grasp, approach, metrics);
            (self.on_event)(&PlanEvent::Grasp(Box::new(planned.clone())));
            accepted_contacts.push(*c);
            accepted.push(planned);
        }
        accepted
    }
}

/// Plans grasps of `mesh` (see the module docs). `on_event` receives progress and each grasp
/// as soon as it is final; `cancel` stops the work (the result then says `cancelled`).
///
/// The phases, each timed in the result's stats: sample the candidates, score them with the
/// primary metric, rank those that qualify, and search the approaches of the best until
/// `top` grasps are found.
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
    let run = Planning {
        mesh,
        req,
        on_event,
        cancel,
    };
    let mut stats = PlanStats::default();
    let finish = |grasps: Vec<PlannedGrasp>, reason: EmptyReason, mut stats: PlanStats| {
        stats.total_s = t0.elapsed().as_secs_f64();
        Ok(PlanResult {
            reason: if grasps.is_empty() {
                Some(reason)
            } else {
                None
            },
            grasps,
            gripper: req.gripper.clone(),
            stats,
            cancelled: run.cancelled(),
        })
    };

    let cands = run.sample(&mut stats);
    stats.sample_s = t0.elapsed().as_secs_f64();
    if run.cancelled() {
        return finish(Vec::new(), EmptyReason::Cancelled, stats);
    }
    if cands.is_empty() {
        return finish(Vec::new(), EmptyReason::NoCandidatesInReach, stats);
    }

    let t1 = Instant::now();
    let grasps: Vec<Grasp> = cands
        .iter()
        .map(|c| contact_grasp(c, &req.gripper))
        .collect();
    let scores = run.score(&grasps, &mut stats);
    stats.score_s = t1.elapsed().as_secs_f64();
    if run.cancelled() {
        return finish(Vec::new(), EmptyReason::Cancelled, stats);
    }

    let order = run.rank(&cands, &scores.values, &mut stats);
    if order.is_empty() {
        return finish(Vec::new(), EmptyReason::NoneInForceClosure, stats);
    }

    let t2 = Instant::now();
    let accepted = run.search(&cands, &grasps, order, scores.complete, &mut stats);
    stats.approach_s = t2.elapsed().as_secs_f64();
    let reason = if run.cancelled() {
        EmptyReason::Cancelled
    } else {
        EmptyReason::AllApproachesCollide
    };
    finish(accepted, reason, stats)
}
