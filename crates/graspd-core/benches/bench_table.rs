//! Times graspd on the reference grasps, for `scripts/bench-baseline`: every operation the
//! Python baseline also measures, on the same inputs (contacts, data normals, tip poses, the
//! reference meshes), with the report's settings (mu 0.5, gamma 0.1, 64 facets, soft finger,
//! m 0.25 kg, g 9.8, torques and gravity about the object origin, N = 1000, sigma 5 mm).
//!
//! ```sh
//! cargo run --release -p graspd-core --example bench_table -- [--grasps ../shared/reference/grasps.json]
//!     [--budget 0.3] [--no-single-thread]
//! ```
//!
//! Each operation is repeated (at least 5 times, then until `--budget` seconds have passed,
//! at most 20 000 times) and its median wall-clock time (`std::time::Instant`) is reported.
//! The Monte Carlo metrics run on rayon's default pool (all cores) and, unless
//! `--no-single-thread`, again on a one-thread pool. Prints JSON on stdout.
//!
//! Built as the example `bench_table` of graspd-core (declared in its Cargo.toml; the source lives
//! in `benches/` with the criterion benchmark): `target/release/examples/bench_table`.

#[path = "common/bench.rs"]
mod bench;
use bench::{read_grasps, Timer};
use graspd_core::grasp::{Grasp, GraspSpec};
use graspd_core::mechanics::contact::Contact;
use graspd_core::mechanics::forces::ForceProblem;
use graspd_core::mechanics::friction_cone::FrictionCone;
use graspd_core::mechanics::grasp_map::GraspMap;
use graspd_core::mesh::{LoadOptions, Mesh};
use graspd_core::metrics::{
    ferrari_canny_exact, ferrari_canny_sampled, gravity_resistance, line_test,
    robust_force_closure, RobustMode, RobustParams,
};
use nalgebra::{Point3, Vector3};
use serde_json::{json, Map, Value};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

const MASS: f64 = 0.25;
const G: f64 = 9.8;
const SAMPLES: usize = 1000;
const EXACT_TOL: f64 = 1e-3;
const EXACT_BUDGET: usize = 400_000;

fn finite(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        json!("inf")
    }
}

fn usage() -> ! {
    eprintln!("usage: bench_table [--grasps FILE] [--budget SECONDS] [--no-single-thread]");
    std::process::exit(2)
}

fn main() {
    let mut grasps_path = PathBuf::from("../shared/reference/grasps.json");
    let mut budget = 0.3;
    let mut single = true;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--grasps" => grasps_path = bench::value(&mut args, usage),
            "--budget" => budget = bench::value(&mut args, usage),
            "--no-single-thread" => single = false,
            _ => usage(),
        }
    }
    let (items, base) = read_grasps("bench_table", &grasps_path);

    let timer = Timer {
        budget_s: budget,
        min_reps: 5,
        max_reps: 20_000,
    };
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("one-thread pool");
    let cone = FrictionCone::default();
    let reference = Point3::origin();
    let down = -Vector3::z();

    // Meshes, loaded (and timed) once per file.
    let mut meshes: BTreeMap<String, Mesh> = BTreeMap::new();
    let mut loads = Map::new();
    for item in &items {
        let rel = item["mesh"].as_str().expect("grasp without \"mesh\"");
        let path = base.join(rel);
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if meshes.contains_key(&name) {
            continue;
        }
        let opts = LoadOptions::default();
        let mesh = Mesh::load_path(&path, &opts).unwrap_or_else(|e| {
            eprintln!("bench_table: {}: {e}", path.display());
            std::process::exit(1)
        });
        let load_timer = Timer {
            budget_s: 2.0 * budget.max(0.5),
            min_reps: 5,
            max_reps: 50,
        };
        let st = load_timer.time(|| Mesh::load_path(&path, &opts).unwrap());
        eprintln!(
            "bench_table: load {name}: median {:.1} ms",
            st["median_s"].as_f64().unwrap() * 1e3
        );
        loads.insert(
            name.clone(),
            json!({"timing": st, "bytes": std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0),
                   "triangles": mesh.report().triangles, "vertices": mesh.report().vertices}),
        );
        meshes.insert(name, mesh);
    }

    let sawyer = graspd_core::gripper::Gripper::preset("sawyer").expect("sawyer preset");
    let mut out_grasps = Vec::new();
    for (i, item) in items.iter().enumerate() {
        let name = Path::new(item["mesh"].as_str().unwrap())
            .file_name()
            .unwrap()
            .to_string_lossy()
            .into_owned();
        let mesh = &meshes[&name];
        let spec: GraspSpec = serde_json::from_value(item.clone()).expect("grasp spec");
        let grasp: Grasp = spec.resolve(mesh, 0.075, &sawyer).expect("grasp resolves");
        let contacts: [Contact; 2] = grasp.contacts;
        let object = item["object"].as_str().unwrap_or(&name).to_string();
        let index = item["index"].as_u64().unwrap_or(i as u64);
        let label = format!("{object} g{index}");

        let problem = ForceProblem::new(GraspMap::new(&contacts, cone.model, reference), cone);
        let gr = gravity_resistance(&problem, MASS, G, &down, &reference, None);
        let fc = ferrari_canny_sampled(&problem, SAMPLES, 0);
        let ex = ferrari_canny_exact(&problem, EXACT_TOL, EXACT_BUDGET);
        let rp = |mode| RobustParams {
            samples: SAMPLES,
            mode,
            ..RobustParams::default()
        };
        let rfc_c = robust_force_closure(mesh, &grasp, &sawyer, cone.mu, &rp(RobustMode::Contacts));
        let rfc_p = robust_force_closure(mesh, &grasp, &sawyer, cone.mu, &rp(RobustMode::Pose));
        let lt = line_test(&contacts, cone.mu);

        let mut t = Map::new();
        t.insert(
            "setup".into(),
            timer.time(|| ForceProblem::new(GraspMap::new(&contacts, cone.model, reference), cone)),
        );
        t.insert(
            "gravity_resistance".into(),
            timer.time(|| gravity_resistance(&problem, MASS, G, &down, &reference, None)),
        );
        t.insert(
            "setup_gravity_resistance".into(),
            timer.time(|| {
                let p = ForceProblem::new(GraspMap::new(&contacts, cone.model, reference), cone);
                gravity_resistance(&p, MASS, G, &down, &reference, None)
            }),
        );
        t.insert(
            "ferrari_canny".into(),
            timer.time(|| ferrari_canny_sampled(&problem, SAMPLES, 0)),
        );
        t.insert(
            "ferrari_canny_exact".into(),
            timer.time(|| ferrari_canny_exact(&problem, EXACT_TOL, EXACT_BUDGET)),
        );
        t.insert(
            "robust_force_closure".into(),
            timer.time(|| {
                robust_force_closure(mesh, &grasp, &sawyer, cone.mu, &rp(RobustMode::Contacts))
            }),
        );
        t.insert(
            "robust_force_closure_pose".into(),
            timer.time(|| {
                robust_force_closure(mesh, &grasp, &sawyer, cone.mu, &rp(RobustMode::Pose))
            }),
        );
        t.insert(
            "force_closure".into(),
            timer.time(|| line_test(&contacts, cone.mu)),
        );
        let mut t1 = Map::new();
        if single {
            one.install(|| {
                t1.insert(
                    "ferrari_canny".into(),
                    timer.time(|| ferrari_canny_sampled(&problem, SAMPLES, 0)),
                );
                t1.insert(
                    "robust_force_closure".into(),
                    timer.time(|| {
                        robust_force_closure(
                            mesh,
                            &grasp,
                            &sawyer,
                            cone.mu,
                            &rp(RobustMode::Contacts),
                        )
                    }),
                );
                t1.insert(
                    "robust_force_closure_pose".into(),
                    timer.time(|| {
                        robust_force_closure(mesh, &grasp, &sawyer, cone.mu, &rp(RobustMode::Pose))
                    }),
                );
            });
        }
        let ms = |k: &str| t[k]["median_s"].as_f64().unwrap() * 1e3;
        eprintln!(
            "bench_table: {label}: GR {:.4} ms, FC {:.3} ms, exact {:.3} ms, RFC {:.3} ms, RFC pose {:.3} ms",
            ms("gravity_resistance"),
            ms("ferrari_canny"),
            ms("ferrari_canny_exact"),
            ms("robust_force_closure"),
            ms("robust_force_closure_pose")
        );
        out_grasps.push(json!({
            "index": i,
            "object": object,
            "input_index": index,
            "mesh": name,
            "planar_fast_path": problem.is_planar(),
            "values": {
                "gravity_resistance_norm": finite(gr.norm),
                "gravity_resistance_sum": finite(gr.value),
                "ferrari_canny": finite(fc.value),
                "ferrari_canny_exact": ex.value,
                "ferrari_canny_exact_lower_bound": ex.lower_bound,
                "ferrari_canny_exact_certified": ex.certified,
                "ferrari_canny_exact_evaluations": ex.evaluations,
                "robust_force_closure": rfc_c.p,
                "robust_force_closure_pose": rfc_p.p,
                "force_closure": lt.in_closure,
            },
            "timing": t,
            "timing_1thread": t1,
        }));
    }
    let out = json!({
        "tool": "graspd crates/graspd-core/benches/bench_table.rs",
        "threads": rayon::current_num_threads(),
        "settings": {
            "mu": cone.mu, "gamma": cone.gamma, "num_facets": cone.num_facets, "contact_model": "soft_finger",
            "mass": MASS, "g": G, "frame": "origin", "samples": SAMPLES, "sigma": RobustParams::default().sigma,
            "rotation_sigma": RobustParams::default().rotation_sigma, "seed": 0, "exact_tolerance": EXACT_TOL,
            "budget_s": budget, "min_reps": timer.min_reps, "max_reps": timer.max_reps,
        },
        "load_mesh": loads,
        "grasps": out_grasps,
    });
    println!("{}", serde_json::to_string_pretty(&out).unwrap());
}
