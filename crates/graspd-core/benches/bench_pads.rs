//! Times the pad contact model and lift probability (issue: fingers as pads), for
//! BENCHMARKS.md: closing the pads of one tip pose, lift probability at its default sample
//! count, and a whole default plan (ranked by lift probability), each beside the operation it
//! replaces, measured in the same run: the line closing of the fingers (`close_fingers`),
//! robust force closure in pose mode (N = 1000), and the plan ranked by robust force closure.
//!
//! ```sh
//! cargo run --release -p graspd-core --example bench_pads -- [--mesh ../shared/reference/objects/pawn.obj]
//!     [--budget 0.5]
//! ```
//!
//! Meshes: the reference pawn (12,240 triangles; the generated pawn when the file is absent)
//! and a 5 x 4 x 6 cm box with each face split 37 x 37 (16,428 triangles, flat faces: the
//! largest contact patches). Poses: the tip poses of a default plan on each mesh. Medians of
//! wall-clock time (`std::time::Instant`) over repetitions (at least 5, then until `--budget`
//! seconds). Prints JSON on stdout.
//!
//! Built as the example `bench_pads` of graspd-core: `target/release/examples/bench_pads`.

// The timing helpers shared with bench_table and bench_plan; this program reads no grasps
// file (their `read_grasps`).
#[path = "common/bench.rs"]
#[allow(dead_code)]
mod bench;
use bench::{median, Timer};
use graspd_core::grasp::{close_fingers, close_pads, pose_from_matrix};
use graspd_core::gripper::{CollisionChecker, SupportPlaneSpec};
use graspd_core::mesh::{LoadOptions, Mesh, RepairOptions};
use graspd_core::metrics::{lift_probability, robust_force_closure, RobustMode, RobustParams};
use graspd_core::planner::{plan, PlanRequest};
use graspd_core::score::Metric;
use nalgebra::{Isometry3, Vector3};
use serde_json::{json, Value};
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

fn usage() -> ! {
    eprintln!("usage: bench_pads [--mesh FILE] [--budget SECONDS]");
    std::process::exit(2)
}

fn main() {
    let mut mesh_path = PathBuf::from("../shared/reference/objects/pawn.obj");
    let mut budget = 0.5;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--mesh" => mesh_path = args.next().map(PathBuf::from).unwrap_or_else(|| usage()),
            "--budget" => budget = bench::value(&mut args, usage),
            _ => usage(),
        }
    }
    let pawn = if mesh_path.exists() {
        Mesh::load_path(&mesh_path, &LoadOptions::default()).expect("the pawn loads")
    } else {
        eprintln!(
            "bench_pads: {} not found; the generated pawn instead",
            mesh_path.display()
        );
        Mesh::from_raw(graspd_core::shapes::pawn(), &RepairOptions::default()).unwrap()
    };
    let boxed = Mesh::from_raw(
        graspd_core::shapes::box_mesh_subdivided(Vector3::new(0.05, 0.04, 0.06), 37),
        &RepairOptions::default(),
    )
    .unwrap();
    let timer = Timer {
        budget_s: budget,
        min_reps: 5,
        max_reps: 100_000,
    };
    let mut out = serde_json::Map::new();
    for (name, mesh) in [("pawn", &pawn), ("box_16k", &boxed)] {
        out.insert(name.into(), bench_mesh(name, mesh, &timer));
    }
    println!(
        "{}",
        serde_json::to_string_pretty(&Value::Object(out)).unwrap()
    );
}

/// The figures of one mesh.
fn bench_mesh(name: &str, mesh: &Mesh, timer: &Timer) -> Value {
    let triangles = mesh.triangles().len();
    let req = PlanRequest::default();
    let run_plan = |req: &PlanRequest| {
        let t = Instant::now();
        let r = plan(mesh, req, &|_| {}, &AtomicBool::new(false)).expect("the plan runs");
        (r, t.elapsed().as_secs_f64())
    };
    // Whole plans, median of 3: the default (lift probability) and the report's ranking.
    let lift_plans: Vec<_> = (0..3).map(|_| run_plan(&req)).collect();
    let rfc_req = PlanRequest {
        metric: Metric::RobustForceClosure,
        ..req.clone()
    };
    let rfc_plans: Vec<_> = (0..3).map(|_| run_plan(&rfc_req)).collect();
    let plan_lift = median(&lift_plans.iter().map(|p| p.1).collect::<Vec<_>>());
    let plan_rfc = median(&rfc_plans.iter().map(|p| p.1).collect::<Vec<_>>());
    let planned = &lift_plans[0].0;
    let poses: Vec<(Isometry3<f64>, f64)> = planned
        .grasps
        .iter()
        .chain(&rfc_plans[0].0.grasps)
        .map(|g| (pose_from_matrix(&g.tip_pose).unwrap(), g.opening))
        .collect();
    assert!(!poses.is_empty(), "{name}: the plans found no grasps");
    let gripper = &req.gripper;
    // Closing: every pose once per repetition; per finger = per pose / 2.
    let pads = timer.time(|| {
        poses
            .iter()
            .filter_map(|(p, o)| close_pads(mesh, gripper, p, *o).ok())
            .count()
    });
    let lines = timer.time(|| {
        poses
            .iter()
            .filter_map(|(p, o)| close_fingers(mesh, p, *o).ok())
            .count()
    });
    let per_finger = |v: &Value| v["median_s"].as_f64().unwrap() / poses.len() as f64 / 2.0;
    // Lift probability (default parameters, all cores) and pose-mode RFC (N = 1000) per grasp.
    let up = Vector3::z();
    let checker = CollisionChecker::new(mesh, SupportPlaneSpec::Auto.resolve(mesh, &up));
    let lp = req.score.lift_params(mesh, gripper);
    let mut lift_t = Vec::new();
    let mut rfc_t = Vec::new();
    for (pose, opening) in &poses {
        let t = timer.time(|| lift_probability(mesh, &checker, gripper, pose, *opening, &lp));
        lift_t.push(t["median_s"].as_f64().unwrap());
        let g = graspd_core::grasp::Grasp {
            contacts: close_pads(mesh, gripper, pose, *opening)
                .unwrap()
                .contacts(),
            tip_pose: *pose,
            opening: *opening,
            normals_from: graspd_core::grasp::NormalsFrom::ClosingFingers,
            warnings: Vec::new(),
        };
        let rp = RobustParams {
            mode: RobustMode::Pose,
            ..req.score.robust_params()
        };
        let t = timer.time(|| robust_force_closure(mesh, &g, gripper, req.score.mu, &rp));
        rfc_t.push(t["median_s"].as_f64().unwrap());
    }
    let figures = json!({
        "triangles": triangles,
        "poses": poses.len(),
        "close_pads_per_finger_s": per_finger(&pads),
        "close_fingers_line_per_finger_s": per_finger(&lines),
        "lift_probability_per_grasp_s": median(&lift_t),
        "lift_samples": lp.samples,
        "robust_force_closure_pose_n1000_per_grasp_s": median(&rfc_t),
        "plan_default_lift_s": plan_lift,
        "plan_rfc_ranking_s": plan_rfc,
        "plan_default_grasps": planned.grasps.len(),
    });
    eprintln!("bench_pads: {name}: {figures}");
    figures
}
