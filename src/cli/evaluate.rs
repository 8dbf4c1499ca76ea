//! `graspd evaluate GRASPS_WITH_TRIALS.json --mesh-dir DIR`: every metric for grasps with
//! robot trial outcomes, beside the outcomes (and the report's values when the file has
//! them), and each metric's predictive power: Spearman's rho with the success rate (per
//! object and overall) and ROC AUC for success >= 0.5.
//!
//! By default the report's readings are used (torques and gravity about the mesh origin,
//! the file's `course_constants` for g, mass, mu, gamma, facets and the opening);
//! `--eval-frame com` changes the frame.

use super::args::{MeshArgs, MetricArgs, OpeningArg};
use super::output::{outln, CliError};
use super::read_json;
use super::score::GraspsFile;
use super::table::{num, render};
use graspd_core::mesh::Mesh;
use graspd_core::metrics::stats::{roc_auc, spearman};
use graspd_core::metrics::RobustMode;
use graspd_core::score::{score_spec, Frame, GraspScore, Metric, ScoreSettings};
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::PathBuf;

/// Arguments of `evaluate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Grasps with `trials` (1 = success) per grasp, e.g. ../shared/reference/grasps.json.
    grasps: PathBuf,
    /// Directory holding the meshes (each grasp's `mesh` file name, or `<object>.obj`).
    #[arg(long)]
    mesh_dir: Option<PathBuf>,
    #[command(flatten)]
    metric_args: MetricArgs,
    #[command(flatten)]
    opening: OpeningArg,
    /// Use the centre of mass (com) instead of the report's origin frame.
    #[arg(long = "eval-frame", default_value = "origin")]
    eval_frame: Frame,
    #[command(flatten)]
    mesh_args: MeshArgs,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Serialize)]
struct Row {
    object: String,
    index: String,
    success_rate: f64,
    /// Our metrics (report reading).
    #[serde(flatten)]
    ours: Values,
    report: BTreeMap<String, f64>,
}

#[derive(Debug, Clone, Serialize)]
struct Values {
    #[serde(serialize_with = "inf_json")]
    gravity_resistance: f64,
    #[serde(serialize_with = "inf_json")]
    gravity_resistance_norm: f64,
    #[serde(serialize_with = "inf_json")]
    gravity_resistance_com: f64,
    #[serde(serialize_with = "inf_json")]
    ferrari_canny: f64,
    ferrari_canny_exact: f64,
    robust_force_closure: f64,
    robust_force_closure_pose: f64,
    force_closure: bool,
}

fn inf_json<S: serde::Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    if v.is_finite() {
        s.serialize_f64(*v)
    } else {
        s.serialize_str("inf")
    }
}

/// (name, lower is better, extractor).
type Column = (&'static str, bool, fn(&Values) -> f64);
const COLUMNS: &[Column] = &[
    ("gravity_resistance", true, |v| v.gravity_resistance),
    ("gravity_resistance_com", true, |v| v.gravity_resistance_com),
    ("ferrari_canny", false, |v| v.ferrari_canny),
    ("ferrari_canny_exact", false, |v| v.ferrari_canny_exact),
    ("robust_force_closure", false, |v| v.robust_force_closure),
    ("robust_force_closure_pose", false, |v| {
        v.robust_force_closure_pose
    }),
];

fn values(main: &GraspScore, com: &GraspScore, pose: &GraspScore) -> Values {
    Values {
        gravity_resistance: main.gravity_resistance.unwrap_or(f64::NAN),
        gravity_resistance_norm: main.gravity.as_ref().map(|g| g.norm).unwrap_or(f64::NAN),
        gravity_resistance_com: com.gravity_resistance.unwrap_or(f64::NAN),
        ferrari_canny: main.ferrari_canny.unwrap_or(f64::NAN),
        ferrari_canny_exact: main.ferrari_canny_exact.unwrap_or(f64::NAN),
        robust_force_closure: main
            .robust_force_closure
            .as_ref()
            .map(|r| r.p)
            .unwrap_or(f64::NAN),
        robust_force_closure_pose: pose
            .robust_force_closure
            .as_ref()
            .map(|r| r.p)
            .unwrap_or(f64::NAN),
        force_closure: main.force_closure.unwrap_or(false),
    }
}

/// The three scorings of every grasp: all metrics in the evaluation frame (`main`), gravity
/// resistance about the centre of mass (`com`) and pose-mode robust force closure (`pose`).
struct Settings {
    main: ScoreSettings,
    com: ScoreSettings,
    pose: ScoreSettings,
}

/// Each metric's predictive power by name: Spearman's rho per group (ours and, where the
/// file has every value, the report's), ROC AUC and the metric's direction.
type Power = BTreeMap<String, BTreeMap<String, serde_json::Value>>;

/// Scores the grasps of the file, measures each metric's predictive power, and prints both.
pub fn run(a: Args) -> Result<(), CliError> {
    let file: GraspsFile = read_json(&a.grasps)?;
    let settings = settings(&a, &file)?;
    let (meshes, paths) = load_meshes(&a, &file)?;
    let rows = score_rows(&file, &meshes, &paths, &settings)?;
    let groups = groups(&rows);
    let power = predictive_power(&rows, &groups);
    if a.json {
        let out = serde_json::json!({ "rows": rows, "predictive_power": power, "settings": settings.main });
        outln!(
            "{}",
            serde_json::to_string_pretty(&out).map_err(|e| e.to_string())?
        )?;
        return Ok(());
    }
    print_rows(&rows, &settings.main)?;
    print_power(&groups, &power)
}

/// Phase 1: the score settings from the flags, with the file's `course_constants` (g, mass,
/// mu, gamma, facets, the gripper's opening) in their place, in the `--eval-frame`.
fn settings(a: &Args, file: &GraspsFile) -> Result<Settings, String> {
    let mut sa = a.metric_args.clone();
    let mut opening = a.opening.opening;
    if let Some(c) = &file.course_constants {
        // The data's own constants reproduce the report (g = 9.8 there).
        if let Some(v) = c.get("g") {
            sa.g = *v;
        }
        if let Some(v) = c.get("object_mass_kg") {
            sa.mass = *v;
        }
        if let Some(v) = c.get("mu") {
            sa.mu = *v;
        }
        if let Some(v) = c.get("gamma") {
            sa.gamma = *v;
        }
        if let Some(v) = c.get("num_facets") {
            sa.num_facets = *v as usize;
        }
        if let Some(v) = c.get("max_gripper_dist") {
            opening = *v;
        }
    }
    let main = ScoreSettings {
        default_opening: opening,
        ..sa.settings(
            vec![
                Metric::ForceClosure,
                Metric::GravityResistance,
                Metric::FerrariCanny,
                Metric::FerrariCannyExact,
                Metric::RobustForceClosure,
            ],
            a.eval_frame,
        )
    };
    main.validate().map_err(|e| e.to_string())?;
    let mut com = main.clone();
    com.frame = Frame::CenterOfMass;
    com.metrics = vec![Metric::GravityResistance];
    let mut pose = main.clone();
    pose.metrics = vec![Metric::RobustForceClosure];
    pose.rfc_mode = RobustMode::Pose;
    Ok(Settings { main, com, pose })
}

/// Phase 2: each grasp's mesh path (its `mesh`, or `<object>.obj`, in `--mesh-dir` or
/// relative to the grasps file) and every distinct mesh, loaded once.
fn load_meshes(
    a: &Args,
    file: &GraspsFile,
) -> Result<(BTreeMap<PathBuf, Mesh>, Vec<PathBuf>), String> {
    let base = a
        .grasps
        .parent()
        .map(|p| p.to_path_buf())
        .unwrap_or_default();
    let mut meshes: BTreeMap<PathBuf, Mesh> = BTreeMap::new();
    let mut paths = Vec::new();
    for (i, g) in file.grasps.iter().enumerate() {
        let name = g
            .mesh
            .clone()
            .or_else(|| g.object.as_ref().map(|o| format!("{o}.obj")));
        let name = name.ok_or_else(|| format!("grasp {i} names neither `mesh` nor `object`"))?;
        let path = match &a.mesh_dir {
            Some(d) => d.join(
                PathBuf::from(&name)
                    .file_name()
                    .ok_or_else(|| format!("grasp {i}: bad mesh name {name:?}"))?,
            ),
            None => base.join(&name),
        };
        if !meshes.contains_key(&path) {
            meshes.insert(path.clone(), a.mesh_args.load(&path)?);
        }
        paths.push(path);
    }
    Ok((meshes, paths))
}

/// Phase 3: every grasp scored three ways (grasp `i` with seed `seed + i`), in parallel,
/// beside its success rate over its `trials` and the report's values.
fn score_rows(
    file: &GraspsFile,
    meshes: &BTreeMap<PathBuf, Mesh>,
    paths: &[PathBuf],
    settings: &Settings,
) -> Result<Vec<Row>, String> {
    let scored: Vec<Result<Row, String>> = file
        .grasps
        .par_iter()
        .enumerate()
        .map(|(i, g)| {
            let trials = g
                .trials
                .clone()
                .ok_or_else(|| format!("grasp {i} has no `trials`"))?;
            if trials.is_empty() {
                return Err(format!("grasp {i}: `trials` is empty"));
            }
            let mesh = &meshes[&paths[i]];
            let run = |s: &ScoreSettings| {
                score_spec(mesh, &g.spec, i, s).map_err(|e| format!("grasp {i}: {e}"))
            };
            let (m, c, p) = (
                run(&settings.main)?,
                run(&settings.com)?,
                run(&settings.pose)?,
            );
            Ok(Row {
                object: g.object.clone().unwrap_or_else(|| {
                    paths[i]
                        .file_stem()
                        .map(|s| s.to_string_lossy().into_owned())
                        .unwrap_or_default()
                }),
                index: g
                    .index
                    .as_ref()
                    .map(|v| v.to_string())
                    .unwrap_or_else(|| i.to_string()),
                success_rate: trials.iter().sum::<f64>() / trials.len() as f64,
                ours: values(&m, &c, &p),
                report: g.report_metrics.clone().unwrap_or_default(),
            })
        })
        .collect();
    scored.into_iter().collect()
}

/// The groups the predictive power is measured on: `all` rows, then each object's (objects
/// in file order, consecutive repeats merged).
fn groups(rows: &[Row]) -> Vec<(String, Vec<&Row>)> {
    let mut objects: Vec<String> = rows.iter().map(|r| r.object.clone()).collect();
    objects.dedup();
    let mut groups: Vec<(String, Vec<&Row>)> = vec![("all".into(), rows.iter().collect())];
    for o in &objects {
        groups.push((o.clone(), rows.iter().filter(|r| &r.object == o).collect()));
    }
    groups
}

/// Phase 4: per metric of [`COLUMNS`], Spearman's rho with the success rate in each group
/// (and the report's, where every row has its value), and the ROC AUC over all rows for
/// success >= 50 % (scores oriented so that higher is better).
fn predictive_power(rows: &[Row], groups: &[(String, Vec<&Row>)]) -> Power {
    let mut power = Power::new();
    for (name, lower_better, f) in COLUMNS {
        let mut entry = BTreeMap::new();
        for (g, rs) in groups {
            let x: Vec<f64> = rs.iter().map(|r| f(&r.ours)).collect();
            let y: Vec<f64> = rs.iter().map(|r| r.success_rate).collect();
            entry.insert(format!("spearman_{g}"), serde_json::json!(spearman(&x, &y)));
            let rep: Vec<f64> = rs
                .iter()
                .filter_map(|r| r.report.get(*name).copied())
                .collect();
            if rep.len() == rs.len() {
                entry.insert(
                    format!("report_spearman_{g}"),
                    serde_json::json!(spearman(&rep, &y)),
                );
            }
        }
        let score: Vec<f64> = rows
            .iter()
            .map(|r| {
                if *lower_better {
                    -f(&r.ours)
                } else {
                    f(&r.ours)
                }
            })
            .collect();
        let label: Vec<bool> = rows.iter().map(|r| r.success_rate >= 0.5).collect();
        entry.insert("roc_auc".into(), serde_json::json!(roc_auc(&score, &label)));
        entry.insert("lower_is_better".into(), serde_json::json!(lower_better));
        power.insert(name.to_string(), entry);
    }
    power
}

/// Phase 5 (text): the table of every grasp's metrics beside the report's and the success
/// rate, then the legend and the settings used.
fn print_rows(rows: &[Row], main: &ScoreSettings) -> Result<(), CliError> {
    let rep = |r: &Row, k: &str| num(r.report.get(k).copied());
    let table: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            let v = &r.ours;
            vec![
                r.object.clone(),
                r.index.clone(),
                num(Some(v.gravity_resistance)),
                rep(r, "gravity_resistance"),
                num(Some(v.gravity_resistance_norm)),
                num(Some(v.gravity_resistance_com)),
                num(Some(v.ferrari_canny)),
                num(Some(v.ferrari_canny_exact)),
                rep(r, "ferrari_canny"),
                num(Some(v.robust_force_closure)),
                rep(r, "robust_force_closure"),
                num(Some(v.robust_force_closure_pose)),
                format!("{:.0}%", r.success_rate * 100.0),
            ]
        })
        .collect();
    outln!(
        "{}",
        render(
            &[
                "object",
                "grasp",
                "GR",
                "GR report",
                "GR ||f||",
                "GR at COM",
                "FC",
                "FC exact",
                "FC report",
                "RFC",
                "RFC report",
                "RFC pose",
                "success"
            ],
            &table
        )
    )?;
    outln!("\nGR = sum of finger force magnitudes (N, lower is better); FC = Ferrari-Canny (1/N); RFC = robust force closure.")?;
    outln!("Frame: {:?}; g = {} m/s^2, mass = {} kg, mu = {}, gamma = {}, {} facets, {} samples, sigma = {} m.\n",
        main.frame, main.g, main.mass, main.mu, main.gamma, main.num_facets, main.samples, main.sigma)?;
    Ok(())
}

/// Phase 6 (text): the table of each metric's predictive power.
fn print_power(groups: &[(String, Vec<&Row>)], power: &Power) -> Result<(), CliError> {
    let mut head = vec!["metric".to_string()];
    for (g, _) in groups {
        head.push(format!("rho {g}"));
        head.push(format!("report rho {g}"));
    }
    head.push("ROC AUC".into());
    let fmt = |v: Option<&serde_json::Value>| {
        v.and_then(|v| v.as_f64())
            .map(|x| format!("{x:+.3}"))
            .unwrap_or("-".into())
    };
    let prow: Vec<Vec<String>> = COLUMNS
        .iter()
        .map(|(name, _, _)| {
            let e = &power[*name];
            let mut r = vec![name.to_string()];
            for (g, _) in groups {
                r.push(fmt(e.get(&format!("spearman_{g}"))));
                r.push(fmt(e.get(&format!("report_spearman_{g}"))));
            }
            r.push(
                e.get("roc_auc")
                    .and_then(|v| v.as_f64())
                    .map(|x| format!("{x:.3}"))
                    .unwrap_or("-".into()),
            );
            r
        })
        .collect();
    let h: Vec<&str> = head.iter().map(|s| s.as_str()).collect();
    outln!("Spearman rho with success rate (GR: negative is good), ROC AUC for success >= 50 %:")?;
    outln!("{}", render(&h, &prow))?;
    Ok(())
}
