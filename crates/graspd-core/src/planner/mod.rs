//! The grasp planner (the report §I.C, extended): sample candidate contact pairs, score each
//! with a metric of the core, search the approach ring of the best ones with the full gripper
//! geometry, and return the top K distinct grasps, each with its 4x4 tip pose.
//!
//! Synchronous and deterministic for a seed on any number of threads; reports progress through
//! a callback and stops early when its cancel flag is set (checked inside every loop).

mod adaptive;
mod request;
pub mod robot;
pub mod sampler;

pub use crate::gripper::approach::{
    search_approach, search_approach_preferring, Approach, ApproachCone, ApproachParams, Ring,
};
pub use crate::gripper::SupportPlaneSpec;
pub use request::{
    EmptyReason, PlanCheck, PlanError, PlanEvent, PlanPhase, PlanRequest, PlanResult, PlanStats,
    PlannedGrasp, MAX_CANDIDATES, MIN_D_THETA,
};
pub use robot::{RobotGrasp, RobotPose, RobotSettings};
pub use sampler::{
    sample_candidates, sample_candidates_with_progress, SampleStats, SamplerKind, SamplerParams,
};

use crate::grasp::{close_and_settle, close_pads, Grasp, NormalsFrom};
use crate::gripper::CollisionChecker;
use crate::mechanics::contact::Contact;
use crate::mesh::Mesh;
use crate::metrics::{hold, nominal_lift, Hold, LiftParams};
use crate::score::{score_grasp_by, Metric, ScoreSettings};
use nalgebra::Vector3;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

/// Candidates per planned grasp whose lift probability the planner samples: the best by
/// [`nominal_lift`] (see `Planning::screen`).
pub const SCREEN_PER_GRASP: usize = 12;

/// At most this many of the screened candidates lie within the NMS distance and angle of one
/// another.
pub const SCREEN_PER_CLUSTER: usize = 2;

/// The fewest candidates whose lift probability the planner samples (all of them when there
/// are fewer).
pub const SCREEN_MIN: usize = 48;

/// The value of `metric` in `s` oriented so that higher is better (gravity resistance is
/// negated; force closure is 1 or 0).
pub fn oriented_score(score: &crate::score::GraspScore, metric: Metric) -> f64 {
    match metric {
        Metric::ForceClosure => f64::from(u8::from(score.force_closure.unwrap_or(false))),
        Metric::GravityResistance => -score.gravity_resistance.unwrap_or(f64::INFINITY),
        Metric::FerrariCanny => score.ferrari_canny.filter(|v| v.is_finite()).unwrap_or(0.0),
        Metric::FerrariCannyExact => score.ferrari_canny_exact.unwrap_or(0.0),
        Metric::FerrariCannyL1 => score.ferrari_canny_l1.unwrap_or(0.0),
        Metric::WrenchVolume => score.wrench_volume.unwrap_or(0.0),
        Metric::RobustForceClosure => score
            .robust_force_closure
            .as_ref()
            .map(|r| r.p)
            .unwrap_or(0.0),
        Metric::LiftProbability => score.lift_probability.as_ref().map_or(0.0, |l| l.p),
    }
}

/// A candidate as a grasp: pose from the contacts, pre-grasp opening of the gripper.
fn contact_grasp(
    c: &[Contact; 2],
    gripper: &crate::gripper::Gripper,
    ring: &Ring,
    theta: f64,
) -> Grasp {
    let d = (c[1].point - c[0].point).norm();
    Grasp {
        contacts: *c,
        tip_pose: ring.pose(theta),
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

    /// Each candidate as a grasp at the pose its ranking metric judges it at, with that
    /// pose's ring angle: the most downward approach (angle 0) for every metric but lift
    /// probability; for lift probability, the collision-free approach nearest the most
    /// downward one on a coarse ring of 64 directions (from above, inside the approach cone),
    /// since a lift from a colliding pose is 0 whatever the grasp (a tall object's body is
    /// reached from the side). The approach search then prefers that angle.
    fn candidate_poses(&self, cands: &[[Contact; 2]]) -> (Vec<Grasp>, Vec<f64>) {
        let req = self.req;
        let up = -Vector3::from(req.score.gravity_direction).normalize();
        if req.metric != Metric::LiftProbability {
            return cands
                .iter()
                .map(|c| (contact_grasp(c, &req.gripper, &Ring::new(c, &up), 0.0), 0.0))
                .unzip();
        }
        let checker = self.checker();
        let cone = req
            .approach_cone
            .map(|c| (Vector3::from(c.direction).normalize(), c.max_angle.cos()));
        const DIRECTIONS: usize = 64;
        let step = std::f64::consts::TAU / DIRECTIONS as f64;
        cands
            .par_iter()
            .map(|c| {
                let ring = Ring::new(c, &up);
                let d = (c[1].point - c[0].point).norm();
                let opening = req.gripper.pregrasp_opening(d).unwrap_or(d);
                let boxes = req.gripper.boxes(opening, req.standoff);
                // The box that collided at the last direction checked, checked first.
                let mut hit = 0;
                // 0, +step, -step, +2 step, ...: nearest the most downward first.
                let theta = (0..DIRECTIONS)
                    .map(|k| {
                        let j = k.div_ceil(2) as f64;
                        if k % 2 == 1 {
                            j * step
                        } else {
                            -j * step
                        }
                    })
                    .find(|&t| {
                        let z = ring.direction(t);
                        !self.cancelled()
                            && z.dot(&up) <= 1e-12
                            && cone.is_none_or(|(dir, cos_max)| z.dot(&dir) >= cos_max)
                            && match checker.colliding_box(&boxes, &ring.pose(t), hit) {
                                Some(k) => {
                                    hit = k;
                                    false
                                }
                                None => true,
                            }
                    })
                    .unwrap_or(0.0);
                (contact_grasp(c, &req.gripper, &ring, theta), theta)
            })
            .unzip()
    }

    /// Phase 2: scores the candidate grasps with the primary metric: for the probability
    /// metrics (lift probability, robust force closure), when the request allows it,
    /// adaptively over the [`screen`](Self::screen)ed candidates; every candidate with every
    /// sample otherwise.
    fn score(&self, grasps: &[Grasp], stats: &mut PlanStats) -> Scores {
        let probability = matches!(
            self.req.metric,
            Metric::RobustForceClosure | Metric::LiftProbability
        );
        if probability && self.req.adaptive {
            self.score_adaptive(grasps, stats)
        } else {
            Scores {
                values: self.score_full(grasps),
                complete: vec![true; grasps.len()],
            }
        }
    }

    /// The sample count of the primary probability metric.
    fn samples(&self) -> usize {
        match self.req.metric {
            Metric::LiftProbability => self.req.score.lift.samples,
            _ => self.req.score.samples,
        }
    }

    /// The samples per Monte Carlo chunk of the primary probability metric.
    fn chunk(&self) -> usize {
        match self.req.metric {
            Metric::LiftProbability => crate::metrics::lift::LIFT_CHUNK,
            _ => crate::metrics::montecarlo::CHUNK,
        }
    }

    /// The score settings of candidate `i` (seed `seed + i`), with the plan's support plane.
    fn settings(&self, i: usize) -> ScoreSettings {
        let mut s = self.req.score.clone();
        s.seed = self.req.seed.wrapping_add(i as u64);
        s.support_plane = self.req.support_plane.clone();
        s
    }

    /// Candidate `i`'s successes in `chunks` of the primary probability metric's samples
    /// (each chunk its own seeded stream, as in the full-sample metric).
    fn successes(
        &self,
        checker: &CollisionChecker,
        grasp: &Grasp,
        i: usize,
        chunks: std::ops::Range<usize>,
    ) -> usize {
        let (req, mesh) = (self.req, self.mesh);
        let s = self.settings(i);
        match req.metric {
            Metric::LiftProbability => crate::metrics::lift_successes(
                mesh,
                checker,
                &req.gripper,
                &grasp.tip_pose,
                grasp.opening,
                &s.lift_params(mesh, &req.gripper),
                chunks,
            ),
            _ => crate::metrics::robust_successes(
                mesh,
                grasp,
                &req.gripper,
                s.mu,
                &s.robust_params(),
                chunks,
            ),
        }
    }

    /// The candidates the primary probability metric's Monte Carlo samples, best first, with
    /// each candidate's screen value. For lift probability, [`nominal_lift`] (one pad closing
    /// at the candidate's pose, against the Monte Carlo's [`LiftParams::samples`]) screens
    /// every candidate and the best [`SCREEN_PER_GRASP`]` * top` (at least [`SCREEN_MIN`];
    /// ties by lower index) go on; for robust force closure every candidate goes on (value 1).
    fn screen(&self, grasps: &[Grasp]) -> (Vec<usize>, Vec<f64>) {
        let req = self.req;
        if req.metric != Metric::LiftProbability {
            return ((0..grasps.len()).collect(), vec![1.0; grasps.len()]);
        }
        let checker = self.checker();
        let values: Vec<f64> = grasps
            .par_iter()
            .enumerate()
            .map(|(i, g)| {
                if self.cancelled() {
                    return 0.0;
                }
                let p = self.settings(i).lift_params(self.mesh, &req.gripper);
                nominal_lift(
                    self.mesh,
                    &checker,
                    &req.gripper,
                    &g.tip_pose,
                    g.opening,
                    &p,
                )
            })
            .collect();
        let mut order: Vec<usize> = (0..grasps.len()).collect();
        order.sort_by(|&a, &b| values[b].total_cmp(&values[a]).then(a.cmp(&b)));
        // Best first, at most SCREEN_PER_CLUSTER of the candidates that non-maximum
        // suppression would take for one grasp: the search keeps one of them.
        let want = SCREEN_PER_GRASP.saturating_mul(req.top).max(SCREEN_MIN);
        let mut chosen: Vec<usize> = Vec::with_capacity(want.min(order.len()));
        for &i in &order {
            if chosen.len() >= want {
                break;
            }
            let c = &grasps[i].contacts;
            let alike = chosen
                .iter()
                .filter(|&&j| same_grasp(&grasps[j].contacts, c, req.nms_distance, req.nms_angle))
                .count();
            if alike < SCREEN_PER_CLUSTER {
                chosen.push(i);
            }
        }
        (chosen, values)
    }

    /// The primary probability metric by adaptive Monte Carlo over the [`screen`]ed
    /// candidates (the `4 * top` best, at least 16, get every sample; see
    /// [`adaptive::adaptive_scores`]); counts the samples in `stats.samples_used`. A candidate
    /// the screen left out gets a provisional value below any sampled one (its screen value
    /// over twice the sample count) and is scored in full only if the approach search reaches
    /// it; one whose screen value is 0 (its nominal grasp does not hold) is not planned.
    ///
    /// [`screen`]: Self::screen
    fn score_adaptive(&self, grasps: &[Grasp], stats: &mut PlanStats) -> Scores {
        let req = self.req;
        let (chosen, screen) = self.screen(grasps);
        if self.cancelled() {
            return Scores {
                values: vec![None; grasps.len()],
                complete: vec![true; grasps.len()],
            };
        }
        let total = chosen.len();
        let samples = self.samples();
        let keep = (4 * req.top).max(16);
        let progress = |drawn: usize| {
            self.progress(
                PlanPhase::Scored,
                drawn.min(total * samples),
                total * samples,
            );
        };
        let checker = self.checker();
        let successes = |j: usize, chunks: std::ops::Range<usize>| {
            let i = chosen[j];
            self.successes(&checker, &grasps[i], i, chunks)
        };
        let Some(sampled) = adaptive::adaptive_scores(
            total,
            samples,
            self.chunk(),
            keep,
            self.cancel,
            &progress,
            &successes,
        ) else {
            return Scores {
                values: vec![None; grasps.len()],
                complete: vec![true; grasps.len()],
            };
        };
        stats.samples_used = sampled.iter().map(|x| x.1).sum();
        let provisional = |v: f64| v / (2.0 * samples.max(1) as f64);
        let mut values: Vec<Option<f64>> = screen.iter().map(|&v| Some(provisional(v))).collect();
        let mut complete: Vec<bool> = screen.iter().map(|&v| v <= 0.0).collect();
        for (&i, (p, n)) in chosen.iter().zip(sampled) {
            values[i] = Some(p);
            complete[i] = n >= samples;
        }
        Scores { values, complete }
    }

    /// The primary metric of every candidate in parallel, candidate `i` with seed
    /// `seed + i`; progress every 64 candidates.
    fn score_full(&self, grasps: &[Grasp]) -> Vec<Option<f64>> {
        let req = self.req;
        let total = grasps.len();
        let scored_count = AtomicUsize::new(0);
        grasps
            .par_iter()
            .enumerate()
            .map(|(i, g)| {
                if self.cancelled() {
                    return None;
                }
                let mut s = self.settings(i);
                s.metrics = vec![req.metric];
                let v = oriented_score(
                    &score_grasp_by(self.mesh, g, i, &s, &req.gripper),
                    req.metric,
                );
                let done = scored_count.fetch_add(1, Ordering::Relaxed) + 1;
                if done % 64 == 0 || done == total {
                    self.progress(PlanPhase::Scored, done, total);
                }
                Some(v)
            })
            .collect()
    }

    /// The support plane of the plan, resolved for its mesh: `None`, or `Custom` with its
    /// point and upward normal.
    fn resolved_support_plane(&self) -> SupportPlaneSpec {
        let up = -Vector3::from(self.req.score.gravity_direction).normalize();
        match self.req.support_plane.resolve(self.mesh, &up) {
            Some(p) => SupportPlaneSpec::Custom {
                point: p.point.coords.into(),
                // (+ 0.0 turns the -0.0 of a negated gravity into 0.)
                normal: p.normal.map(|x| x + 0.0).into(),
            },
            None => SupportPlaneSpec::None,
        }
    }

    /// The collision checker of the plan's support plane (one for the whole plan: building a
    /// local crop costs more than a search).
    fn checker(&self) -> CollisionChecker<'_> {
        let up = -Vector3::from(self.req.score.gravity_direction).normalize();
        CollisionChecker::new(self.mesh, self.req.support_plane.resolve(self.mesh, &up))
    }

    /// Phase 3: the scored candidates that [`qualify`](qualifies), and those with a partial
    /// score that are [`closed`] (their full score is taken when the search reaches them), as
    /// (index, score) in candidate order; counts `stats.scored` and `stats.in_force_closure`.
    fn rank(
        &self,
        cands: &[[Contact; 2]],
        scores: &[Option<f64>],
        complete: &[bool],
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
        order.retain(|&(i, v)| {
            qualifies(self.req, v) || (!complete[i] && closed(self.req.metric, v))
        });
        order
    }

    /// Phase 4: searches the approach ring of the ranked candidates, best first (ties by
    /// lower index), until `top` grasps are accepted: a candidate whose adaptive score is
    /// partial first gets every sample and goes back in the queue; one within the NMS
    /// distance and angle of an accepted grasp is suppressed; at a candidate's collision-free
    /// approach the pads are closed ([`close_pads`]), and the grasp becomes what they touch:
    /// its contacts, normals and every metric (the ranking metric at the chosen pose is its
    /// final score). One whose pad contacts fail force closure or the gravity check is dropped
    /// (kept and flagged with `include_failing`); one whose final score is below the best
    /// remaining queued score goes back in the queue with it, so the grasps come out in the
    /// order of their final scores. The reported metrics beyond the ranking metric and force
    /// closure are computed for the chosen grasps at the end, in parallel. Each grasp is
    /// reported once the order is fixed.
    fn search(
        &self,
        cands: &[[Contact; 2]],
        grasps: &[Grasp],
        thetas: &[f64],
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
        let checker = self.checker();
        let ranked = order.len();
        let mut accepted: Vec<(PlannedGrasp, Grasp)> = Vec::new();
        let mut accepted_contacts: Vec<[Contact; 2]> = Vec::new();
        // Candidates already closed at their pose: their planned grasp and its pad grasp, by
        // candidate index.
        let mut finals: std::collections::HashMap<usize, (PlannedGrasp, Grasp)> =
            Default::default();
        let mut queue: std::collections::BinaryHeap<Ranked> =
            order.into_iter().map(|(i, v)| Ranked(v, i)).collect();
        // What decides a grasp (its final score and force closure) is computed in the loop;
        // the other metrics reported are computed once the grasps are chosen, in parallel.
        let mut decide = vec![req.metric];
        if req.metric != Metric::ForceClosure {
            decide.push(Metric::ForceClosure);
        }
        let report: Vec<Metric> = req
            .score
            .metrics
            .iter()
            .copied()
            .filter(|m| !decide.contains(m))
            .collect();
        while let Some(Ranked(_, i)) = queue.pop() {
            if accepted.len() >= req.top || self.cancelled() {
                break;
            }
            if let Some((planned, grasp)) = finals.remove(&i) {
                let pads = [0, 1].map(|k| contact_of(&planned, k));
                if accepted_contacts
                    .iter()
                    .any(|a| same_grasp(a, &pads, req.nms_distance, req.nms_angle))
                {
                    stats.suppressed += 1;
                    continue;
                }
                accepted_contacts.push(pads);
                accepted.push((planned, grasp));
                continue;
            }
            if !complete[i] {
                let samples = self.samples();
                let chunks = samples.div_ceil(self.chunk());
                let full = self.successes(&checker, &grasps[i], i, 0..chunks);
                let full = full as f64 / samples.max(1) as f64;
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
            // Lift probability judged the candidate at its provisional approach (see
            // `candidate_poses`): that pose when it is free, else the middle of the longest
            // free run.
            let prefer = (req.metric == Metric::LiftProbability).then_some(thetas[i]);
            let found = search_approach_preferring(&checker, &req.gripper, c, &ap, prefer);
            self.progress(PlanPhase::ApproachSearched, stats.approach_searched, ranked);
            let Some((approach, pose, opening)) = found else {
                stats.all_approaches_collide += 1;
                continue;
            };
            let Ok(closure) = close_pads(mesh, &req.gripper, &pose, opening) else {
                stats.pads_missed += 1;
                continue;
            };
            // The squeeze settles a free object (it turns and slides until both pads bear
            // flat): the grasp the robot ends up holding is the settled one, so when the
            // object moves and the gripper at the settled pose (approach path included) is
            // free, that pose and its pads' touch are the grasp.
            let (pose, closure) = match close_and_settle(
                mesh,
                &req.gripper,
                &pose,
                opening,
                req.score.mu,
                crate::grasp::PATCH_TOLERANCE,
                crate::metrics::lift::MAX_TURN,
                LiftParams::THROW_TRAVEL,
            ) {
                Ok(s)
                    if (s.turned > 0.0 || s.slid > 0.0)
                        && s.stable
                        && (s.closure.pose.rotation * Vector3::z()).dot(&up) <= 1e-12
                        && checker
                            .collides(&req.gripper.boxes(opening, req.standoff), &s.closure.pose)
                            .is_none() =>
                {
                    (s.closure.pose, s.closure)
                }
                _ => (pose, closure),
            };
            let grasp = Grasp {
                contacts: closure.contacts(),
                tip_pose: pose,
                opening,
                normals_from: NormalsFrom::ClosingFingers,
                warnings: Vec::new(),
            };
            let mut s = self.settings(i);
            s.metrics = decide.clone();
            let mut scored = score_grasp_by(mesh, &grasp, i, &s, &req.gripper);
            let still = LiftParams {
                shake_acceleration: 0.0,
                shake_angular_acceleration: 0.0,
                ..s.lift_params(mesh, &req.gripper)
            };
            let holds = matches!(hold(&closure, &still), Hold::Holds(_));
            let failed = failed_checks(&scored, holds);
            let final_score = oriented_score(&scored, req.metric);
            if !qualifies(req, final_score) || (!failed.is_empty() && !req.include_failing) {
                stats.failed_checks += 1;
                continue;
            }
            // Report only the metrics asked for; the checks were computed on the side.
            let asked = &req.score.metrics;
            if !asked.contains(&Metric::ForceClosure) {
                scored.force_closure = None;
                scored.force_closure_detail = None;
            }
            let faces = closure.pads.map(|p| p.face_y);
            let robot = robot::robot_grasp(
                &req.robot,
                &req.gripper,
                &pose,
                opening,
                faces,
                req.standoff,
                &-up,
                s.lift_params(mesh, &req.gripper).grip_force,
            );
            let mut planned = PlannedGrasp::new(0, i, final_score, &grasp, approach, scored, robot);
            planned.failed_checks = failed;
            planned.pad_faces = faces;
            planned.gripper_boxes = req
                .gripper
                .closed_boxes(planned.pad_faces)
                .iter()
                .map(Into::into)
                .collect();
            finals.insert(i, (planned, grasp));
            queue.push(Ranked(final_score, i));
        }
        // The reported metrics beyond the deciding ones, for the chosen grasps.
        if !report.is_empty() && !self.cancelled() {
            accepted.par_iter_mut().for_each(|(planned, grasp)| {
                let mut s = self.settings(planned.candidate);
                s.metrics = report.clone();
                let rest = score_grasp_by(mesh, grasp, planned.candidate, &s, &req.gripper);
                planned.metrics.merge(rest);
            });
        }
        let mut accepted: Vec<PlannedGrasp> = accepted.into_iter().map(|(p, _)| p).collect();
        // The queue hands out final scores in order except where a later candidate's final
        // score rose above its queued estimate: sort (stable; ties by candidate index).
        accepted.sort_by(|a, b| {
            b.score
                .total_cmp(&a.score)
                .then(a.candidate.cmp(&b.candidate))
        });
        for (k, g) in accepted.iter_mut().enumerate() {
            g.rank = k + 1;
            (self.on_event)(&PlanEvent::Grasp(Box::new(g.clone())));
        }
        accepted
    }
}

/// The checks a grasp fails: force closure of its pad contacts, and gravity: the two-pad
/// hold model ([`hold`], the patches' friction and pressure moments under the grip force)
/// holding the object against gravity alone (`holds`). The report's point-contact gravity
/// resistance is reported beside it, not used here: on a rim or a handle it asks for
/// hundreds of newtons that a pad's pressure over its patch does not need.
fn failed_checks(s: &crate::score::GraspScore, holds: bool) -> Vec<PlanCheck> {
    let mut out = Vec::new();
    if s.force_closure != Some(true) {
        out.push(PlanCheck::ForceClosure);
    }
    if !holds {
        out.push(PlanCheck::Gravity);
    }
    out
}

/// Contact `k` of a planned grasp (for non-maximum suppression).
fn contact_of(g: &PlannedGrasp, k: usize) -> Contact {
    Contact::new(
        nalgebra::Point3::from(g.contacts[k]),
        Vector3::from(g.normals[k]),
    )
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
    let extents = mesh.report().bounding_box.extents();
    let warnings: Vec<String> =
        crate::mesh::units_warning(extents.iter().copied().fold(0.0, f64::max))
            .into_iter()
            .collect();
    let finish = |grasps: Vec<PlannedGrasp>, reason: EmptyReason, mut stats: PlanStats| {
        stats.total_s = t0.elapsed().as_secs_f64();
        let reason = grasps.is_empty().then_some(reason);
        let message = reason.map(|r| {
            let size = (r != EmptyReason::Cancelled)
                .then(|| request::size_note(extents, &req.gripper))
                .flatten();
            match size {
                Some(note) => format!("{}: {note}", r.message()),
                None => r.message().to_string(),
            }
        });
        Ok(PlanResult {
            reason,
            message,
            metric: req.metric,
            frame_id: req.robot.frame().to_string(),
            warnings: warnings.clone(),
            grasps,
            gripper: req.gripper.clone(),
            support_plane: run.resolved_support_plane(),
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
    let (grasps, thetas) = run.candidate_poses(&cands);
    let scores = run.score(&grasps, &mut stats);
    stats.score_s = t1.elapsed().as_secs_f64();
    if run.cancelled() {
        return finish(Vec::new(), EmptyReason::Cancelled, stats);
    }

    let order = run.rank(&cands, &scores.values, &scores.complete, &mut stats);
    if order.is_empty() {
        return finish(Vec::new(), EmptyReason::NoneInForceClosure, stats);
    }

    let t2 = Instant::now();
    let accepted = run.search(&cands, &grasps, &thetas, order, scores.complete, &mut stats);
    stats.approach_s = t2.elapsed().as_secs_f64();
    let reason = if run.cancelled() {
        EmptyReason::Cancelled
    } else if stats.pads_missed + stats.failed_checks > 0 {
        EmptyReason::PadChecksFail
    } else {
        EmptyReason::AllApproachesCollide
    };
    finish(accepted, reason, stats)
}
