//! Criterion benchmarks of the grasp metrics (`cargo bench -p graspd-core --bench metrics`).
//!
//! Groups:
//! - `own_box`, `own_pawn`: an antipodal side grasp on the project's own `meshes/box.stl` and
//!   `meshes/pawn.obj`, found by closing the fingers from a horizontal tip pose at the centre
//!   of mass (torques and gravity about the centre of mass, g = 9.81: graspd's defaults).
//! - `ref_pawn_g3`, `ref_nozzle_g1`: the reference grasps pawn 3 and nozzle 1 of
//!   `../shared/reference/grasps.json` (relative to the repository's root; override with
//!   `GRASPD_BENCH_GRASPS=FILE`, a relative `FILE` also from the repository's root) with the
//!   data's contacts, normals and tip poses and the report's settings (g = 9.8, torques and
//!   gravity about the object origin). Skipped with a note when the file is missing.
//! - `mesh_load`: `Mesh::load_path` (parse, weld, repair, BVH) of the project's and, when
//!   present, the reference `pawn.obj` (3.5 MB).
//!
//! In every grasp group: `setup` (grasp map + `ForceProblem::new`), `gravity_resistance` (on
//! the prepared problem), `ferrari_canny_sampled_n1000`, `ferrari_canny_exact_tol1e-3`,
//! `robust_force_closure_contacts_n1000` (perturbed points snapped to the surface, normals
//! re-read) and `robust_force_closure_pose_n1000` (the pose perturbed, fingers closed again).
//! Samples are kept few (10) so the whole run takes a few minutes.

use criterion::measurement::WallTime;
use criterion::{criterion_group, criterion_main, BenchmarkGroup, Criterion, SamplingMode};
use graspd_core::grasp::{close_fingers, Grasp, GraspSpec, NormalsFrom};
use graspd_core::mechanics::forces::ForceProblem;
use graspd_core::mechanics::friction_cone::FrictionCone;
use graspd_core::mechanics::grasp_map::GraspMap;
use graspd_core::mesh::{LoadOptions, Mesh};
use graspd_core::metrics::{
    ferrari_canny_exact, ferrari_canny_sampled, gravity_resistance, robust_force_closure,
    RobustMode, RobustParams,
};
use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Duration;

const MASS: f64 = 0.25;
const SAMPLES: usize = 1000;
const EXACT_TOL: f64 = 1e-3;
const EXACT_BUDGET: usize = 400_000;

/// A grasp to benchmark, with where torques are taken and where gravity acts.
struct Case {
    name: String,
    mesh: Mesh,
    grasp: Grasp,
    reference: Point3<f64>,
    g: f64,
}

/// `rel` under the repository's root (this crate is `crates/graspd-core/`); an absolute `rel`
/// as it is.
fn repo_path(rel: impl AsRef<Path>) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

fn load(path: &Path) -> Mesh {
    Mesh::load_path(path, &LoadOptions::default())
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// An antipodal side grasp: tip frame at the centre of mass, closing axis (y) along world x,
/// approach (z) horizontal along world y, fingers closed from `opening`.
fn side_grasp(file: &str, opening: f64) -> Case {
    let mesh = load(&repo_path(file));
    let com = mesh.mass_properties().center_of_mass;
    let r = Matrix3::from_columns(&[Vector3::z(), Vector3::x(), Vector3::y()]);
    let pose = Isometry3::from_parts(
        Translation3::from(com.coords),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r)),
    );
    let contacts = close_fingers(&mesh, &pose, opening).unwrap_or_else(|e| panic!("{file}: {e}"));
    let grasp = Grasp {
        contacts,
        tip_pose: pose,
        opening,
        normals_from: NormalsFrom::ClosingFingers,
        warnings: vec![],
    };
    Case {
        name: format!(
            "own_{}",
            Path::new(file).file_stem().unwrap().to_string_lossy()
        ),
        mesh,
        grasp,
        reference: com,
        g: 9.81,
    }
}

fn grasps_file() -> PathBuf {
    std::env::var_os("GRASPD_BENCH_GRASPS")
        .map(repo_path)
        .unwrap_or_else(|| repo_path("../shared/reference/grasps.json"))
}

/// The reference grasps `(object, index)` of the grasps file, or `None` when it is missing.
fn reference_cases(which: &[(&str, u64)]) -> Option<Vec<Case>> {
    let path = grasps_file();
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) => {
            eprintln!(
                "metrics bench: skipping the reference grasps ({}: {e})",
                path.display()
            );
            return None;
        }
    };
    let doc: serde_json::Value = serde_json::from_str(&text).expect("grasps file is not JSON");
    let items = doc["grasps"]
        .as_array()
        .expect("grasps file has no \"grasps\" array");
    let base = path.parent().unwrap_or(Path::new("."));
    let mut out = Vec::new();
    for &(object, index) in which {
        let Some(item) = items
            .iter()
            .find(|g| g["object"].as_str() == Some(object) && g["index"].as_u64() == Some(index))
        else {
            eprintln!(
                "metrics bench: {} has no {object} grasp {index}; skipped",
                path.display()
            );
            continue;
        };
        let mesh = load(&base.join(item["mesh"].as_str().expect("grasp without \"mesh\"")));
        let spec: GraspSpec = serde_json::from_value(item.clone()).expect("grasp spec");
        let grasp = spec
            .resolve(&mesh, 0.075, &sawyer())
            .expect("reference grasp resolves");
        out.push(Case {
            name: format!("ref_{object}_g{index}"),
            mesh,
            grasp,
            reference: Point3::origin(),
            g: 9.8,
        });
    }
    Some(out)
}

fn configure(group: &mut BenchmarkGroup<'_, WallTime>) {
    group.sample_size(10);
    group.warm_up_time(Duration::from_millis(500));
    group.measurement_time(Duration::from_secs(2));
}

fn bench_case(c: &mut Criterion, case: &Case) {
    let cone = FrictionCone::default();
    let contacts = case.grasp.contacts;
    let down = -Vector3::z();
    let problem = ForceProblem::new(GraspMap::new(&contacts, cone.model, case.reference), cone);
    let gr = gravity_resistance(&problem, MASS, case.g, &down, &case.reference, None);
    let fc = ferrari_canny_sampled(&problem, SAMPLES, 0);
    let ex = ferrari_canny_exact(&problem, EXACT_TOL, EXACT_BUDGET);
    eprintln!(
        "metrics bench: {}: planar fast path {}, GR {:.4} N, FC {:.4e}, exact FC {:.4e} (certified {}, {} evaluations)",
        case.name,
        problem.is_planar(),
        gr.value,
        fc.value,
        ex.value,
        ex.certified,
        ex.evaluations
    );
    let params = |mode| RobustParams {
        samples: SAMPLES,
        mode,
        ..RobustParams::default()
    };

    let mut group = c.benchmark_group(&case.name);
    configure(&mut group);
    group.bench_function("setup", |b| {
        b.iter(|| {
            ForceProblem::new(
                GraspMap::new(black_box(&contacts), cone.model, case.reference),
                cone,
            )
        })
    });
    group.bench_function("gravity_resistance", |b| {
        b.iter(|| {
            gravity_resistance(
                black_box(&problem),
                MASS,
                case.g,
                &down,
                &case.reference,
                None,
            )
        })
    });
    group.bench_function("ferrari_canny_sampled_n1000", |b| {
        b.iter(|| ferrari_canny_sampled(black_box(&problem), SAMPLES, 0))
    });
    group.bench_function("robust_force_closure_contacts_n1000", |b| {
        b.iter(|| {
            robust_force_closure(
                &case.mesh,
                black_box(&case.grasp),
                &sawyer(),
                cone.mu,
                &params(RobustMode::Contacts),
            )
        })
    });
    group.bench_function("robust_force_closure_pose_n1000", |b| {
        b.iter(|| {
            robust_force_closure(
                &case.mesh,
                black_box(&case.grasp),
                &sawyer(),
                cone.mu,
                &params(RobustMode::Pose),
            )
        })
    });
    // Slow (up to hundreds of ms per call): flat sampling, one call per iteration.
    group.sampling_mode(SamplingMode::Flat);
    group.bench_function("ferrari_canny_exact_tol1e-3", |b| {
        b.iter(|| ferrari_canny_exact(black_box(&problem), EXACT_TOL, EXACT_BUDGET))
    });
    group.finish();
}

fn grasp_benches(c: &mut Criterion) {
    for case in [
        side_grasp("meshes/box.stl", 0.07),
        side_grasp("meshes/pawn.obj", 0.07),
    ] {
        bench_case(c, &case);
    }
    if let Some(cases) = reference_cases(&[("pawn", 3), ("nozzle", 1)]) {
        for case in &cases {
            bench_case(c, case);
        }
    }
}

fn load_benches(c: &mut Criterion) {
    let mut files = vec![("own_pawn_obj", repo_path("meshes/pawn.obj"))];
    let reference = grasps_file().parent().map(|d| d.join("objects/pawn.obj"));
    match reference {
        Some(p) if p.is_file() => files.push(("ref_pawn_obj", p)),
        _ => eprintln!("metrics bench: reference pawn.obj not found; skipping its load benchmark"),
    }
    let mut group = c.benchmark_group("mesh_load");
    configure(&mut group);
    group.sampling_mode(SamplingMode::Flat);
    for (name, path) in &files {
        group.bench_function(*name, |b| {
            b.iter(|| Mesh::load_path(black_box(path), &LoadOptions::default()).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, grasp_benches, load_benches);
criterion_main!(benches);

/// The Sawyer preset, whose pads close tip poses.
fn sawyer() -> graspd_core::gripper::Gripper {
    graspd_core::gripper::Gripper::preset("sawyer").expect("sawyer preset")
}
