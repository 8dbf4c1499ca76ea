//! Times the exact wrench-space metrics on the ten reference grasps, for BENCHMARKS.md: exact
//! L2 Ferrari-Canny by polytope refinement (the metric) and by branch and bound (the former
//! method, in the same run), and the L1 epsilon and volume of the primitive wrenches. The
//! report's settings (mu 0.5, gamma 0.1, a 64-edge pyramid, soft fingers, torques about the
//! object origin, tolerance 1e-3).
//!
//! ```sh
//! cargo run --release -p graspd-core --example bench_wrench -- [--grasps ../shared/reference/grasps.json]
//!     [--budget 0.3] [--wrenches OUT.json] [--no-bnb] [--no-volume] [--num-facets 64]
//! ```
//!
//! Prints JSON on stdout: per grasp each metric's value and median time. `--wrenches` writes
//! each grasp's primitive wrenches (6 × 256, and the contacts and normals) for
//! `scripts/bench-wrench.py`, which runs scipy's Qhull and the Dex-Net-style L1 method of
//! the shared baseline on the same wrenches.

#[path = "common/bench.rs"]
mod bench;
use bench::{read_grasps, Timer};
use graspd_core::grasp::{Grasp, GraspSpec};
use graspd_core::mechanics::forces::ForceProblem;
use graspd_core::mechanics::friction_cone::FrictionCone;
use graspd_core::mechanics::grasp_map::GraspMap;
use graspd_core::mesh::{LoadOptions, Mesh};
use graspd_core::metrics::{
    ferrari_canny_exact, ferrari_canny_exact_bnb, ferrari_canny_l1, primitive_wrenches,
    wrench_volume,
};
use nalgebra::Point3;
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::path::PathBuf;

const EXACT_TOL: f64 = 1e-3;
const EXACT_BUDGET: usize = 400_000;

fn usage() -> ! {
    eprintln!("usage: bench_wrench [--grasps FILE] [--budget SECONDS] [--wrenches OUT] [--no-bnb] [--no-volume] [--num-facets N]");
    std::process::exit(2)
}

fn main() {
    let mut grasps_path = PathBuf::from("../shared/reference/grasps.json");
    let mut budget = 0.3;
    let mut wrenches_out: Option<PathBuf> = None;
    let mut bnb = true;
    let mut facets = 64usize;
    let mut volume = true;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--grasps" => grasps_path = bench::value(&mut args, usage),
            "--budget" => budget = bench::value(&mut args, usage),
            "--wrenches" => wrenches_out = Some(bench::value(&mut args, usage)),
            "--no-bnb" => bnb = false,
            "--no-volume" => volume = false,
            "--num-facets" => facets = bench::value(&mut args, usage),
            _ => usage(),
        }
    }
    let (items, base) = read_grasps("bench_wrench", &grasps_path);
    let timer = Timer {
        budget_s: budget,
        min_reps: 5,
        max_reps: 100_000,
    };
    let slow = Timer {
        budget_s: budget,
        min_reps: 3,
        max_reps: 20,
    };
    let cone = FrictionCone {
        num_facets: facets,
        ..FrictionCone::default()
    };
    let reference = Point3::origin();
    let sawyer = graspd_core::gripper::Gripper::preset("sawyer").expect("sawyer preset");
    let mut meshes: BTreeMap<String, Mesh> = BTreeMap::new();
    let mut rows = Vec::new();
    let mut dumps = Vec::new();
    for (i, item) in items.iter().enumerate() {
        let rel = item["mesh"].as_str().expect("grasp without \"mesh\"");
        let path = base.join(rel);
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let mesh = meshes.entry(name.clone()).or_insert_with(|| {
            Mesh::load_path(&path, &LoadOptions::default()).unwrap_or_else(|e| {
                eprintln!("bench_wrench: {}: {e}", path.display());
                std::process::exit(1)
            })
        });
        let spec: GraspSpec = serde_json::from_value(item.clone()).expect("grasp spec");
        let grasp: Grasp = spec.resolve(mesh, 0.075, &sawyer).expect("grasp resolves");
        let label = format!(
            "{} g{}",
            item["object"].as_str().unwrap_or(&name),
            item["index"].as_u64().unwrap_or(i as u64)
        );
        let map = GraspMap::new(&grasp.contacts, cone.model, reference);
        let problem = ForceProblem::new(map.clone(), cone);
        let ex = ferrari_canny_exact(&problem, EXACT_TOL, EXACT_BUDGET);
        let t_ex = timer.time(|| ferrari_canny_exact(&problem, EXACT_TOL, EXACT_BUDGET));
        let l1 = ferrari_canny_l1(&map, &cone, 1.0);
        let t_l1 = timer.time(|| ferrari_canny_l1(&map, &cone, 1.0));
        let vol = wrench_volume(&map, &cone, 1.0);
        let t_vol = if volume {
            slow.time(|| wrench_volume(&map, &cone, 1.0))
        } else {
            json!({"median_s": f64::NAN})
        };
        let mut row = json!({
            "grasp": label,
            "ferrari_canny_exact": {"value": ex.value, "lower_bound": ex.lower_bound,
                "certified": ex.certified, "evaluations": ex.evaluations, "timing": t_ex},
            "ferrari_canny_l1": {"value": l1.value, "in_closure": l1.in_closure,
                "evaluations": l1.evaluations, "timing": t_l1},
            "wrench_volume": {"value": vol.value, "vertices": vol.vertices, "facets": vol.facets,
                "primitives": vol.primitives, "timing": t_vol},
        });
        if bnb {
            let b = ferrari_canny_exact_bnb(&problem, EXACT_TOL, EXACT_BUDGET);
            let t_b = slow.time(|| ferrari_canny_exact_bnb(&problem, EXACT_TOL, EXACT_BUDGET));
            row["ferrari_canny_exact_bnb"] = json!({"value": b.value, "lower_bound": b.lower_bound,
                "certified": b.certified, "evaluations": b.evaluations, "timing": t_b});
        }
        eprintln!(
            "bench_wrench: {label}: exact {:.6e} [{:.6e}] {} evals {:.1} µs; L1 {:.6e} {} evals {:.1} µs; volume {:.4e} {:.1} ms",
            ex.value,
            ex.lower_bound,
            ex.evaluations,
            t_ex["median_s"].as_f64().unwrap() * 1e6,
            l1.value,
            l1.evaluations,
            t_l1["median_s"].as_f64().unwrap() * 1e6,
            vol.value,
            t_vol["median_s"].as_f64().unwrap_or(f64::NAN) * 1e3
        );
        rows.push(row);
        let w = primitive_wrenches(&map, &cone, 1.0);
        dumps.push(json!({
            "grasp": label,
            "contacts": grasp.contacts.iter().map(|c| c.point.coords.as_slice().to_vec()).collect::<Vec<_>>(),
            "normals": grasp.contacts.iter().map(|c| c.normal.as_slice().to_vec()).collect::<Vec<_>>(),
            "wrenches": w,
            "ferrari_canny_l1": l1.value,
            "wrench_volume": vol.value,
        }));
    }
    if let Some(out) = wrenches_out {
        std::fs::write(&out, serde_json::to_string(&Value::from(dumps)).unwrap())
            .unwrap_or_else(|e| panic!("{}: {e}", out.display()));
    }
    println!(
        "{}",
        serde_json::to_string_pretty(&Value::from(rows)).unwrap()
    );
}
