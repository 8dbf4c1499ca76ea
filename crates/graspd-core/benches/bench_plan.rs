//! Times graspd's planner for `scripts/bench-baseline --plan`, with its default settings
//! (`PlanRequest::default()`: Sawyer gripper, 1000 candidates ranked by lift probability, 64
//! samples, d_theta 0.001 rad, antipodal sampler, adaptive Monte Carlo, top 5; the report's
//! ranking is robust force closure, N = 1000, sigma 5 mm), on the reference pawn and nozzle:
//!
//! - the whole plan (`graspd_core::planner::plan`), median of `--reps` runs, and one run with
//!   `adaptive: false` (every candidate gets the full 1000 samples); the planned grasps'
//!   robust force closure (`metrics.robust_force_closure`, with its 95 % interval), and a
//!   check that the adaptive run's top-K scores lie within the full-sample run's intervals;
//!   and one adaptive run with the report's sampler (`uniform_pairs`) for comparison;
//! - one approach search (`search_approach`, 3142 of the 6283 ring angles checked, full
//!   gripper geometry, the plan's support plane and standoff) on the contacts of the
//!   reference grasps (pawn g3 and nozzle g1 are the baseline's `time` inputs) and of the
//!   planned grasps, on rayon's default pool and on one thread;
//! - sampler throughput (`sample_candidates`, seed 0, 1000 candidates wanted, the Sawyer
//!   opening range 0.03-0.075 m, mu 0.5, 200 attempts per candidate) of both samplers on the
//!   pawn, the nozzle and larger objects.
//!
//! ```sh
//! cargo run --release -p graspd-core --example bench_plan -- [--grasps ../shared/reference/grasps.json]
//!     [--reps 3] [--budget 0.3] [--no-full] [--write-grasps DIR] [--baseline-plan OBJECT=FILE]
//! ```
//!
//! Without `--no-full`, also the plan's 1000 candidates scored with the full sample count
//! and searched best first (does any candidate reach the report's best custom grasp, 0.49
//! pawn / 0.40 nozzle, and does it have a collision-free approach?). `--baseline-plan
//! pawn=FILE` (the baseline's `plan --json`): graspd's RFC and approach search on the
//! baseline planner's chosen grasp. Prints JSON on stdout. `--write-grasps DIR` also writes `DIR/planned_{pawn,nozzle}.json`
//! (the planned grasps' contacts and normals, the baseline `score` input format), so the
//! baseline can score graspd's grasps with its own robust force closure.
//!
//! Built as the example `bench_plan` of graspd-core (declared in its Cargo.toml; the source lives
//! in `benches/` with the criterion benchmark): `target/release/examples/bench_plan`.

#[path = "common/bench.rs"]
mod bench;
use bench::{median, read_grasps, summary, Timer};
use graspd_core::grasp::{pose_from_matrix, tip_pose_from_contacts, Grasp, GraspSpec, NormalsFrom};
use graspd_core::gripper::approach::{check_pose, search_approach, ApproachParams};
use graspd_core::gripper::{CollisionChecker, Gripper, SupportPlane};
use graspd_core::mechanics::contact::Contact;
use graspd_core::mesh::{LoadOptions, Mesh, RepairOptions};
use graspd_core::metrics::{line_test, robust_force_closure, RobustParams};
use graspd_core::planner::{
    plan, sample_candidates, PlanEvent, PlanRequest, PlanResult, SamplerKind, SamplerParams,
};
use graspd_core::score::Metric;
use graspd_core::shapes;
use nalgebra::{Point3, Vector3};
use rayon::prelude::*;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

fn usage() -> ! {
    eprintln!(
        "usage: bench_plan [--grasps FILE] [--reps N] [--budget SECONDS] [--no-full] [--write-grasps DIR] [--baseline-plan OBJECT=FILE]..."
    );
    std::process::exit(2)
}

fn load(path: &Path) -> Mesh {
    Mesh::load_path(path, &LoadOptions::default()).unwrap_or_else(|e| {
        eprintln!("bench_plan: {}: {e}", path.display());
        std::process::exit(1)
    })
}

/// The planned grasps of a plan as JSON (rank, candidate, score, RFC with its interval).
fn planned(res: &PlanResult) -> Vec<Value> {
    res.grasps
        .iter()
        .map(|g| {
            let r = g.metrics.robust_force_closure.as_ref();
            json!({
                "rank": g.rank,
                "candidate": g.candidate,
                "score": g.score,
                "rfc": r.map(|r| r.p),
                "rfc_ci95": r.map(|r| r.ci95),
                "gravity_resistance": g.metrics.gravity_resistance.filter(|v| v.is_finite()),
                "ferrari_canny": g.metrics.ferrari_canny.filter(|v| v.is_finite()),
                "force_closure": g.metrics.force_closure,
                "contact_distance": g.contact_distance,
                "approach_angle_deg": g.approach_angle.to_degrees(),
                "clearance_margin_deg": g.clearance_margin.to_degrees(),
                "valid_fraction": g.valid_fraction,
                "contacts": g.contacts,
                "normals": g.normals,
            })
        })
        .collect()
}

fn stats_json(res: &PlanResult) -> Value {
    let s = &res.stats;
    json!({
        "attempts": s.sampled.attempts,
        "kept": s.sampled.kept,
        "scored": s.scored,
        "samples_used": s.samples_used,
        "in_force_closure": s.in_force_closure,
        "approach_searched": s.approach_searched,
        "suppressed": s.suppressed,
        "all_approaches_collide": s.all_approaches_collide,
        "sample_s": s.sample_s,
        "score_s": s.score_s,
        "approach_s": s.approach_s,
        "total_s": s.total_s,
        "returned": res.grasps.len(),
        "reason": res.reason.map(|r| r.message()),
    })
}

/// The Monte Carlo samples a candidate gets in full under the plan's ranking metric.
fn ranking_samples(req: &PlanRequest) -> usize {
    match req.metric {
        Metric::LiftProbability => req.score.lift.samples,
        _ => req.score.samples,
    }
}

fn run_plan(mesh: &Mesh, req: &PlanRequest) -> (PlanResult, f64) {
    let cancel = AtomicBool::new(false);
    let on_event = |_: &PlanEvent| {};
    let t = Instant::now();
    let res = plan(mesh, req, &on_event, &cancel).expect("plan request is valid");
    (res, t.elapsed().as_secs_f64())
}

/// The RFC of the planned grasps: top 1, and the top 5 with their mean.
fn rfc_json(res: &PlanResult) -> Value {
    let rows: Vec<(f64, [f64; 2])> = res
        .grasps
        .iter()
        .filter_map(|g| g.metrics.robust_force_closure.as_ref())
        .map(|r| (r.p, r.ci95))
        .collect();
    let top5: Vec<&(f64, [f64; 2])> = rows.iter().take(5).collect();
    json!({
        "top1": rows.first().map(|r| r.0),
        "top1_ci95": rows.first().map(|r| r.1),
        "top5": top5.iter().map(|r| r.0).collect::<Vec<_>>(),
        "top5_ci95": top5.iter().map(|r| r.1).collect::<Vec<_>>(),
        "top5_mean": if top5.is_empty() { None } else {
            Some(top5.iter().map(|r| r.0).sum::<f64>() / top5.len() as f64)
        },
    })
}

/// Compares the adaptive plan's top-K with the full-sample plan's, rank by rank: whether
/// the adaptive ranking score lies within the full-sample grasp's 95 % interval, whether
/// the returned grasp's own 1000-sample RFC (`metrics.robust_force_closure`) does, whether
/// the candidates are the same, and whether each adaptive ranking score is a full-sample
/// value (equal to that RFC; a candidate stopped early keeps its partial estimate).
fn adaptive_check(adaptive: &PlanResult, full: &PlanResult) -> Value {
    let mut rows = Vec::new();
    let mut all_within = true;
    let mut all_same = adaptive.grasps.len() == full.grasps.len();
    let mut all_full_valued = true;
    let mut all_rfc_within = true;
    for (k, a) in adaptive.grasps.iter().enumerate() {
        let a_rfc = a.metrics.robust_force_closure.as_ref().map(|r| r.p);
        let full_valued = a_rfc.is_some_and(|p| (p - a.score).abs() < 1e-12);
        all_full_valued &= full_valued;
        let f = full.grasps.get(k);
        let ci = f.and_then(|f| f.metrics.robust_force_closure.as_ref().map(|r| r.ci95));
        let inside = |v: f64| ci.is_some_and(|c| v >= c[0] - 1e-12 && v <= c[1] + 1e-12);
        let within = inside(a.score);
        all_within &= within;
        let rfc_within = a_rfc.is_some_and(inside);
        all_rfc_within &= rfc_within;
        let same = f.is_some_and(|f| f.candidate == a.candidate);
        all_same &= same;
        rows.push(json!({
            "rank": k + 1,
            "adaptive_candidate": a.candidate,
            "adaptive_score": a.score,
            "adaptive_score_is_full_sample": full_valued,
            "adaptive_rfc": a_rfc,
            "adaptive_rfc_within_ci": rfc_within,
            "full_candidate": f.map(|f| f.candidate),
            "full_score": f.map(|f| f.score),
            "full_ci95": ci,
            "within_ci": within,
            "same_candidate": same,
        }));
    }
    json!({
        "all_within_ci": all_within && !adaptive.grasps.is_empty(),
        "all_rfc_within_ci": all_rfc_within && !adaptive.grasps.is_empty(),
        "same_candidates": all_same,
        "adaptive_scores_are_full_sample": all_full_valued,
        "rows": rows,
    })
}

/// Times one approach search per contact pair; returns per-pair results and medians.
fn approach_bench(
    checker: &CollisionChecker,
    gripper: &Gripper,
    pairs: &[(String, [Contact; 2])],
    ap: &ApproachParams,
    timer: &Timer,
    one: &rayon::ThreadPool,
) -> Value {
    let mut rows = Vec::new();
    let mut meds = Vec::new();
    let mut meds1 = Vec::new();
    for (label, c) in pairs {
        let found = search_approach(checker, gripper, c, ap);
        let t = timer.time(|| search_approach(checker, gripper, c, ap));
        let t1 = one.install(|| timer.time(|| search_approach(checker, gripper, c, ap)));
        meds.push(t["median_s"].as_f64().unwrap());
        meds1.push(t1["median_s"].as_f64().unwrap());
        rows.push(json!({
            "label": label,
            "found": found.is_some(),
            "checked": found.map(|f| f.0.checked),
            "valid_fraction": found.map(|f| f.0.valid_fraction),
            "approach_angle_deg": found.map(|f| f.0.theta.to_degrees()),
            "timing": t,
            "timing_1thread": t1,
        }));
    }
    json!({
        "median_s": median(&meds),
        "median_s_1thread": median(&meds1),
        "max_s": meds.iter().copied().fold(0.0, f64::max),
        "searches": rows,
    })
}

/// The plan's candidates scored with the full 1000 samples (as `adaptive: false` does), and
/// the approach search run on them best first: how good the best candidate is before the
/// approach search, how many reach `target`, and how many of those have a collision-free
/// approach (at most `max_searches` searches).
fn candidate_diagnostic(
    mesh: &Mesh,
    req: &PlanRequest,
    checker: &CollisionChecker,
    ap: &ApproachParams,
    target: f64,
    max_searches: usize,
) -> Value {
    let sp = SamplerParams {
        kind: req.sampler,
        count: req.candidates,
        min_distance: req.gripper.min_opening.max(1e-4),
        max_distance: req.gripper.max_opening,
        mu: req.score.mu,
        seed: req.seed,
        attempts_per_candidate: req.attempts_per_candidate,
    };
    let cancel = AtomicBool::new(false);
    let (cands, _) = sample_candidates(mesh, &sp, &cancel);
    let scores: Vec<f64> = cands
        .par_iter()
        .enumerate()
        .map(|(i, c)| {
            let d = (c[1].point - c[0].point).norm();
            let g = Grasp {
                contacts: *c,
                tip_pose: tip_pose_from_contacts(&c[0].point, &c[1].point),
                opening: req.gripper.pregrasp_opening(d).unwrap_or(d),
                normals_from: NormalsFrom::Mesh,
                warnings: Vec::new(),
            };
            let p = RobustParams {
                samples: req.score.samples,
                sigma: req.score.sigma,
                rotation_sigma: req.score.rotation_sigma,
                mode: req.score.rfc_mode,
                snap: true,
                seed: req.seed.wrapping_add(i as u64),
            };
            robust_force_closure(mesh, &g, &req.gripper, req.score.mu, &p).p
        })
        .collect();
    let mut order: Vec<usize> = (0..cands.len()).collect();
    order.sort_by(|&a, &b| scores[b].total_cmp(&scores[a]).then(a.cmp(&b)));
    let reaching: Vec<usize> = order
        .iter()
        .copied()
        .filter(|&i| scores[i] >= target)
        .collect();
    let mut searched = 0;
    let mut free = 0;
    let mut best_free: Option<(usize, f64)> = None;
    for &i in order.iter().take(max_searches) {
        let ok = search_approach(checker, &req.gripper, &cands[i], ap).is_some();
        searched += 1;
        if ok {
            if best_free.is_none() {
                best_free = Some((i, scores[i]));
            }
            if scores[i] >= target {
                free += 1;
            }
        }
        if scores[i] < target && best_free.is_some() {
            break;
        }
    }
    json!({
        "target": target,
        "candidates": cands.len(),
        "best_score": order.first().map(|&i| scores[i]),
        "top10_scores": order.iter().take(10).map(|&i| scores[i]).collect::<Vec<_>>(),
        "reaching_target": reaching.len(),
        "searched": searched,
        "reaching_target_with_free_approach": free,
        "best_with_free_approach": best_free.map(|b| b.1),
        "best_with_free_approach_candidate": best_free.map(|b| b.0),
        "in_force_closure": scores.iter().filter(|&&v| v > 0.0).count(),
    })
}

/// graspd's view of the baseline planner's chosen grasp (its `plan --json` output): robust
/// force closure with graspd's sampler streams, graspd's approach search (full gripper) on the
/// contacts, and whether the baseline's own tip pose collides with the full gripper.
fn baseline_grasp_check(
    mesh: &Mesh,
    req: &PlanRequest,
    checker: &CollisionChecker,
    ap: &ApproachParams,
    plane: SupportPlane,
    file: &Path,
) -> Value {
    let text = match std::fs::read_to_string(file) {
        Ok(t) => t,
        Err(e) => return json!({"error": format!("{}: {e}", file.display())}),
    };
    let b: Value = match serde_json::from_str(&text) {
        Ok(v) => v,
        Err(e) => return json!({"error": format!("{}: {e}", file.display())}),
    };
    let vec3 = |v: &Value| -> Option<Vector3<f64>> {
        let a = v.as_array()?;
        Some(Vector3::new(
            a.first()?.as_f64()?,
            a.get(1)?.as_f64()?,
            a.get(2)?.as_f64()?,
        ))
    };
    let (Some(p0), Some(p1), Some(n0), Some(n1)) = (
        vec3(&b["contacts"][0]),
        vec3(&b["contacts"][1]),
        vec3(&b["normals"][0]),
        vec3(&b["normals"][1]),
    ) else {
        return json!({"error": "no contacts/normals in the baseline plan"});
    };
    let c = [
        Contact::new(Point3::from(p0), n0),
        Contact::new(Point3::from(p1), n1),
    ];
    let d = (p1 - p0).norm();
    let opening = req.gripper.pregrasp_opening(d).unwrap_or(d);
    let mut g = Grasp {
        contacts: c,
        tip_pose: tip_pose_from_contacts(&c[0].point, &c[1].point),
        opening,
        normals_from: NormalsFrom::Input,
        warnings: Vec::new(),
    };
    let rp = RobustParams {
        samples: req.score.samples,
        sigma: req.score.sigma,
        ..RobustParams::default()
    };
    let rfc = robust_force_closure(mesh, &g, &req.gripper, req.score.mu, &rp);
    let found = search_approach(checker, &req.gripper, &c, ap);
    let pose: Option<[[f64; 4]; 4]> = serde_json::from_value(b["pose"].clone()).ok();
    let pose_check = pose.and_then(|m| pose_from_matrix(&m).ok()).map(|pose| {
        g.tip_pose = pose;
        let pc = check_pose(mesh, &req.gripper, &g, ap, Some(plane));
        json!({"collides": pc.collides, "collision": pc.collision,
               "clearance_margin_deg": pc.clearance_margin.to_degrees()})
    });
    json!({
        "baseline_rfc": b["metrics"]["robust_force_closure"],
        "contact_distance": d,
        "graspd_rfc": rfc.p,
        "graspd_rfc_ci95": rfc.ci95,
        "graspd_approach_found": found.is_some(),
        "graspd_valid_fraction": found.map(|f| f.0.valid_fraction),
        "baseline_pose_full_gripper": pose_check,
    })
}

struct SamplerCase {
    object: String,
    note: String,
    mesh: Mesh,
}

fn sampler_bench(cases: &[SamplerCase], timer: &Timer) -> Vec<Value> {
    let gripper = Gripper::preset("sawyer").unwrap();
    let cancel = AtomicBool::new(false);
    let mut out = Vec::new();
    for case in cases {
        for kind in [SamplerKind::Antipodal, SamplerKind::UniformPairs] {
            let p = SamplerParams {
                kind,
                count: 1000,
                min_distance: gripper.min_opening,
                max_distance: gripper.max_opening,
                mu: 0.5,
                seed: 0,
                attempts_per_candidate: 200,
            };
            let (cands, st) = sample_candidates(&case.mesh, &p, &cancel);
            let t = timer.time(|| sample_candidates(&case.mesh, &p, &cancel));
            let secs = t["median_s"].as_f64().unwrap();
            let fc = cands
                .iter()
                .filter(|c| line_test(c, p.mu).in_closure)
                .count();
            let name = match kind {
                SamplerKind::Antipodal => "antipodal",
                SamplerKind::UniformPairs => "uniform_pairs",
            };
            eprintln!(
                "bench_plan: sampler {name} on {}: {} kept of {} attempts in {:.2} ms, {} in force closure",
                case.object,
                st.kept,
                st.attempts,
                secs * 1e3,
                fc
            );
            out.push(json!({
                "object": case.object,
                "note": case.note,
                "triangles": case.mesh.triangles().len(),
                "extents": case.mesh.report().bounding_box.extents(),
                "sampler": name,
                "wanted": p.count,
                "kept": st.kept,
                "attempts": st.attempts,
                "kept_fraction": st.kept_fraction(),
                "in_force_closure": fc,
                "force_closure_fraction_of_kept": if st.kept == 0 { 0.0 } else { fc as f64 / st.kept as f64 },
                "timing": t,
                "candidates_per_s": st.kept as f64 / secs,
                "attempts_per_s": st.attempts as f64 / secs,
                "force_closure_candidates_per_s": fc as f64 / secs,
            }));
        }
    }
    out
}

fn main() {
    let mut grasps_path = PathBuf::from("../shared/reference/grasps.json");
    let mut reps = 3usize;
    let mut budget = 0.3;
    let mut full = true;
    let mut write_grasps: Option<PathBuf> = None;
    let mut baseline_plans: Vec<(String, PathBuf)> = Vec::new();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--grasps" => grasps_path = bench::value(&mut args, usage),
            "--reps" => {
                reps = args
                    .next()
                    .and_then(|s| s.parse().ok())
                    .filter(|&n| n > 0)
                    .unwrap_or_else(|| usage())
            }
            "--budget" => budget = bench::value(&mut args, usage),
            "--no-full" => full = false,
            "--baseline-plan" => {
                let v = args.next().unwrap_or_else(|| usage());
                let (o, f) = v.split_once('=').unwrap_or_else(|| usage());
                baseline_plans.push((o.to_string(), PathBuf::from(f)));
            }
            "--write-grasps" => {
                write_grasps = Some(args.next().map(PathBuf::from).unwrap_or_else(|| usage()))
            }
            _ => usage(),
        }
    }
    let (items, base) = read_grasps("bench_plan", &grasps_path);
    let timer = Timer {
        budget_s: budget,
        min_reps: 5,
        max_reps: 2000,
    };
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("one-thread pool");
    let req = PlanRequest::default();
    let up = -Vector3::from(req.score.gravity_direction).normalize();
    let ap = ApproachParams {
        d_theta: req.d_theta,
        standoff: req.standoff,
        up,
        cone: req.approach_cone,
    };

    let mut objects = serde_json::Map::new();
    let mut sampler_cases = Vec::new();
    for object in ["pawn", "nozzle"] {
        let rel = format!("objects/{object}.obj");
        let path = base.join(&rel);
        let mesh = load(&path);

        // Whole plan, adaptive (the default), median of `reps` runs.
        let mut times = Vec::new();
        let mut last = None;
        for r in 0..reps {
            let (res, secs) = run_plan(&mesh, &req);
            eprintln!(
                "bench_plan: {object}: plan (adaptive) run {}: {:.1} ms (sample {:.1}, score {:.1}, approach {:.1} ms), {} grasps, top RFC {:?}",
                r + 1,
                secs * 1e3,
                res.stats.sample_s * 1e3,
                res.stats.score_s * 1e3,
                res.stats.approach_s * 1e3,
                res.grasps.len(),
                res.grasps.first().and_then(|g| g.metrics.robust_force_closure.as_ref().map(|r| r.p))
            );
            times.push(secs);
            last = Some(res);
        }
        let adaptive = last.unwrap();
        let full_run = full.then(|| {
            let req_full = PlanRequest {
                adaptive: false,
                ..req.clone()
            };
            let (res, secs) = run_plan(&mesh, &req_full);
            eprintln!(
                "bench_plan: {object}: plan (full sample) {:.1} ms (score {:.1} ms), top RFC {:?}",
                secs * 1e3,
                res.stats.score_s * 1e3,
                res.grasps.first().and_then(|g| g
                    .metrics
                    .robust_force_closure
                    .as_ref()
                    .map(|r| r.p))
            );
            (res, secs)
        });

        // The same plan with the report's sampler (uniform pairs), one run.
        let uniform_run = {
            let req_u = PlanRequest {
                sampler: SamplerKind::UniformPairs,
                ..req.clone()
            };
            let (res, secs) = run_plan(&mesh, &req_u);
            eprintln!(
                "bench_plan: {object}: plan (uniform pairs) {:.1} ms, top RFC {:?}",
                secs * 1e3,
                res.grasps.first().and_then(|g| g
                    .metrics
                    .robust_force_closure
                    .as_ref()
                    .map(|r| r.p))
            );
            (res, secs)
        };

        // One approach search: the reference grasps' contacts, then the planned grasps'.
        let plane = SupportPlane::under(&mesh, &up);
        let checker = CollisionChecker::new(&mesh, Some(plane));
        let mut ref_pairs = Vec::new();
        for item in items
            .iter()
            .filter(|g| g["object"].as_str() == Some(object))
        {
            let spec: GraspSpec = serde_json::from_value(item.clone()).expect("grasp spec");
            let g = spec
                .resolve(&mesh, 0.075, &req.gripper)
                .expect("reference grasp resolves");
            ref_pairs.push((
                format!("{object} g{}", item["index"].as_u64().unwrap_or(0)),
                g.contacts,
            ));
        }
        let planned_pairs: Vec<(String, [Contact; 2])> = adaptive
            .grasps
            .iter()
            .map(|g| {
                let c = |k: usize| {
                    Contact::new(Point3::from(g.contacts[k]), Vector3::from(g.normals[k]))
                };
                (format!("planned #{}", g.rank), [c(0), c(1)])
            })
            .collect();
        let approach_ref = approach_bench(&checker, &req.gripper, &ref_pairs, &ap, &timer, &one);
        let approach_planned =
            approach_bench(&checker, &req.gripper, &planned_pairs, &ap, &timer, &one);
        let checker_new = timer.time(|| CollisionChecker::new(&mesh, Some(plane)));
        eprintln!(
            "bench_plan: {object}: approach search median {:.0} µs (reference grasps), {:.0} µs (planned grasps)",
            approach_ref["median_s"].as_f64().unwrap() * 1e6,
            approach_planned["median_s"].as_f64().unwrap() * 1e6
        );

        // Report's best custom grasps (robust force closure, the report's Fig. 1-6).
        let target = if object == "pawn" { 0.49 } else { 0.40 };
        let diag = full.then(|| candidate_diagnostic(&mesh, &req, &checker, &ap, target, 300));
        let baseline_check: Vec<Value> = baseline_plans
            .iter()
            .filter(|(o, _)| o == object)
            .map(|(_, f)| baseline_grasp_check(&mesh, &req, &checker, &ap, plane, f))
            .collect();

        if let Some(dir) = &write_grasps {
            std::fs::create_dir_all(dir).expect("create --write-grasps directory");
            let gs: Vec<Value> = adaptive
                .grasps
                .iter()
                .map(|g| json!({"contacts": g.contacts, "normals": g.normals}))
                .collect();
            let file = dir.join(format!("planned_{object}.json"));
            std::fs::write(
                &file,
                serde_json::to_string_pretty(&json!({"grasps": gs})).unwrap(),
            )
            .unwrap_or_else(|e| panic!("{}: {e}", file.display()));
        }

        let mut o = json!({
            "mesh": rel,
            "triangles": mesh.triangles().len(),
            "plan": {
                "adaptive": true,
                "metric": req.metric.name(),
                "samples_per_candidate": ranking_samples(&req),
                "timing": summary(times.clone()),
                "runs_s": times,
                "stats": stats_json(&adaptive),
                "rfc": rfc_json(&adaptive),
                "grasps": planned(&adaptive),
            },
            "approach_search": {
                "reference_grasps": approach_ref,
                "planned_grasps": approach_planned,
                "collision_checker_new": checker_new,
            },
        });
        o["plan_uniform_pairs"] = json!({
            "adaptive": true,
            "sampler": "uniform_pairs",
            "timing": summary(vec![uniform_run.1]),
            "stats": stats_json(&uniform_run.0),
            "rfc": rfc_json(&uniform_run.0),
            "grasps": planned(&uniform_run.0),
        });
        if let Some(d) = diag {
            o["candidates_full_sample"] = d;
        }
        if let Some(b) = baseline_check.into_iter().next() {
            o["baseline_grasp_in_graspd"] = b;
        }
        if let Some((res, secs)) = &full_run {
            o["plan_full"] = json!({
                "adaptive": false,
                "timing": summary(vec![*secs]),
                "stats": stats_json(res),
                "rfc": rfc_json(res),
                "grasps": planned(res),
            });
            o["adaptive_check"] = adaptive_check(&adaptive, res);
        }
        objects.insert(object.into(), o);
        sampler_cases.push(SamplerCase {
            object: format!("{object} (reference)"),
            note: format!("../shared/reference/{rel}"),
            mesh,
        });
    }

    // Larger objects for the samplers.
    let raw = |r| Mesh::from_raw(r, &RepairOptions::default()).expect("shape mesh");
    sampler_cases.push(SamplerCase {
        object: "sphere r 6 cm".into(),
        note: "shapes::icosphere(0.06, 3): every antipodal chord is >= 10.7 cm, wider than the 7.5 cm opening"
            .into(),
        mesh: raw(shapes::icosphere(0.06, 3)),
    });
    sampler_cases.push(SamplerCase {
        object: "cube 10 cm".into(),
        note:
            "shapes::box_mesh_subdivided(0.1 x 0.1 x 0.1, 8): wider than the opening on every axis"
                .into(),
        mesh: raw(shapes::box_mesh_subdivided(Vector3::new(0.1, 0.1, 0.1), 8)),
    });
    sampler_cases.push(SamplerCase {
        object: "plate 20 x 20 x 5 cm".into(),
        note: "shapes::box_mesh_subdivided(0.2 x 0.2 x 0.05, 8): large, graspable only across its 5 cm thickness"
            .into(),
        mesh: raw(shapes::box_mesh_subdivided(Vector3::new(0.2, 0.2, 0.05), 8)),
    });
    sampler_cases.push(SamplerCase {
        object: "cylinder r 3 cm x 30 cm".into(),
        note: "shapes::cylinder_subdivided(0.03, 0.3, 48, 30, 3): long, graspable across its 6 cm diameter"
            .into(),
        mesh: raw(shapes::cylinder_subdivided(0.03, 0.3, 48, 30, 3)),
    });
    let samplers = sampler_bench(&sampler_cases, &timer);

    let out = json!({
        "tool": "graspd crates/graspd-core/benches/bench_plan.rs",
        "threads": rayon::current_num_threads(),
        "settings": {
            "gripper": req.gripper.name,
            "sampler": "antipodal",
            "candidates": req.candidates,
            "metric": "robust_force_closure",
            "samples": req.score.samples,
            "sigma": req.score.sigma,
            "mu": req.score.mu,
            "d_theta": req.d_theta,
            "standoff": req.standoff,
            "top": req.top,
            "seed": req.seed,
            "reps": reps,
            "budget_s": budget,
        },
        "objects": objects,
        "samplers": samplers,
    });
    println!("{}", serde_json::to_string_pretty(&out).unwrap());
}
