//! `graspd score --mesh FILE --grasps GRASPS.json [--metrics ...] [...] [--json]`.

use super::args::{
    load_gripper, FrameArg, LiftArgs, MeshArgs, MetricArgs, OpeningArg, SupportPlaneArg,
};
use super::output::{outln, CliError};
use super::read_json;
use super::table::{num, render};
use graspd::service::{ErrorKind, ItemError};
use graspd_core::grasp::GraspSpec;
use graspd_core::score::{score_spec, GraspScore, Metric, ScoreSettings};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Arguments of `score`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Mesh file; without it each grasp's `mesh` field (relative to the grasps file) is used.
    #[arg(long)]
    mesh: Option<PathBuf>,
    /// Grasps JSON: {"grasps": [{"contacts": [[x,y,z],[x,y,z]], "normals"?, "tip_pose"?, "opening"?}]}.
    #[arg(long)]
    grasps: PathBuf,
    /// Comma-separated metrics (default: all but ferrari_canny_l1 and wrench_volume, which are
    /// computed only when named).
    #[arg(long, value_delimiter = ',')]
    metrics: Option<Vec<Metric>>,
    #[command(flatten)]
    metric_args: MetricArgs,
    #[command(flatten)]
    frame: FrameArg,
    #[command(flatten)]
    opening: OpeningArg,
    /// Check each tip pose for collision with this gripper (a preset or a JSON file) and
    /// measure the clearance margin around it.
    #[arg(long)]
    gripper: Option<String>,
    #[command(flatten)]
    support_plane: SupportPlaneArg,
    #[command(flatten)]
    lift: LiftArgs,
    #[command(flatten)]
    mesh_args: MeshArgs,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// One grasp's outcome in `score --json`'s `results`: its scores, or (as the service's
/// per-item errors) `{"index": i, "error": {"kind", "field", "message"}}`.
#[derive(Debug, Serialize)]
#[serde(untagged)]
enum Outcome {
    Scored(Box<GraspScore>),
    Failed { index: usize, error: ItemError },
}

/// A grasp of a grasps file: the spec plus an optional mesh path.
#[derive(Debug, Deserialize)]
pub struct FileGrasp {
    #[serde(flatten)]
    pub spec: GraspSpec,
    /// Mesh path relative to the grasps file.
    #[serde(default)]
    pub mesh: Option<String>,
    /// Robot trials (1 = success), when the file has them.
    #[serde(default)]
    pub trials: Option<Vec<f64>>,
    /// Object name.
    #[serde(default)]
    pub object: Option<String>,
    /// Index within its object.
    #[serde(default)]
    pub index: Option<serde_json::Value>,
    /// The report's metric values, when the file has them.
    #[serde(default)]
    pub report_metrics: Option<std::collections::BTreeMap<String, f64>>,
}

/// A grasps file.
#[derive(Debug, Deserialize)]
pub struct GraspsFile {
    pub grasps: Vec<FileGrasp>,
    #[serde(default)]
    pub course_constants: Option<std::collections::BTreeMap<String, f64>>,
}

pub fn run(a: Args) -> Result<(), CliError> {
    let file: GraspsFile = read_json(&a.grasps)?;
    let metrics = a
        .metrics
        .clone()
        .unwrap_or_else(|| Metric::DEFAULT.to_vec());
    let settings = ScoreSettings {
        default_opening: a.opening.opening,
        gripper: a.gripper.as_deref().map(load_gripper).transpose()?,
        support_plane: a.support_plane.support_plane.clone(),
        lift: a.lift.settings(),
        ..a.metric_args.settings(metrics, a.frame.frame)
    };
    settings.validate().map_err(|e| e.to_string())?;
    let base = a
        .grasps
        .parent()
        .map(|p| p.to_path_buf())
        .unwrap_or_default();
    let mut meshes: std::collections::HashMap<PathBuf, graspd_core::mesh::Mesh> =
        Default::default();
    // Each grasp's mesh path; a grasp that names none (without --mesh) is its own error.
    let mut paths: Vec<Option<PathBuf>> = Vec::new();
    for g in &file.grasps {
        let path = match (&a.mesh, &g.mesh) {
            (Some(m), _) => m.clone(),
            (None, Some(m)) => base.join(m),
            (None, None) => {
                paths.push(None);
                continue;
            }
        };
        if !meshes.contains_key(&path) {
            let m = a.mesh_args.load(&path)?;
            meshes.insert(path.clone(), m);
        }
        paths.push(Some(path));
    }
    // Every grasp is scored or has its error (as the service's score stream does); the
    // exit code says whether any failed.
    let outcomes: Vec<Outcome> = file
        .grasps
        .par_iter()
        .enumerate()
        .map(|(i, g)| {
            let Some(path) = &paths[i] else {
                let e = "the grasp names no mesh and --mesh is not given";
                return Outcome::Failed {
                    index: i,
                    error: ItemError::grasp(i, ErrorKind::InvalidArgument, e),
                };
            };
            match score_spec(&meshes[path], &g.spec, i, &settings) {
                Ok(r) => Outcome::Scored(Box::new(r)),
                Err(e) => Outcome::Failed {
                    index: i,
                    error: ItemError::grasp(i, ErrorKind::InvalidArgument, e.to_string()),
                },
            }
        })
        .collect();
    let failed: Vec<(usize, &str)> = outcomes
        .iter()
        .filter_map(|o| match o {
            Outcome::Failed { index, error } => Some((*index, error.message.as_str())),
            Outcome::Scored(_) => None,
        })
        .collect();
    let verdict = || -> Result<(), CliError> {
        if failed.is_empty() {
            return Ok(());
        }
        let (i, first) = failed[0];
        Err(format!(
            "{} of {} grasps could not be scored (the first, grasp {i}: {first})",
            failed.len(),
            outcomes.len()
        )
        .into())
    };
    if a.json {
        let out = serde_json::json!({ "results": outcomes, "settings": settings });
        outln!(
            "{}",
            serde_json::to_string_pretty(&out).map_err(|e| e.to_string())?
        )?;
        return verdict();
    }
    let results: Vec<&GraspScore> = outcomes
        .iter()
        .filter_map(|o| match o {
            Outcome::Scored(r) => Some(&**r),
            Outcome::Failed { .. } => None,
        })
        .collect();
    let rows: Vec<Vec<String>> = results
        .iter()
        .map(|r| {
            vec![
                r.index.to_string(),
                r.force_closure.map(|b| b.to_string()).unwrap_or("-".into()),
                num(r.gravity_resistance),
                num(r.ferrari_canny),
                num(r.ferrari_canny_exact),
                num(r.ferrari_canny_l1),
                num(r.robust_force_closure.as_ref().map(|x| x.p)),
                num(r.lift_probability.as_ref().map(|x| x.p)),
                r.robust_force_closure
                    .as_ref()
                    .map(|x| format!("[{:.3}, {:.3}]", x.ci95[0], x.ci95[1]))
                    .unwrap_or("-".into()),
                r.collision
                    .as_ref()
                    .map(|c| {
                        if c.collides {
                            "collides".to_string()
                        } else {
                            format!("free, {:.1} deg", c.clearance_margin.to_degrees())
                        }
                    })
                    .unwrap_or("-".into()),
            ]
        })
        .collect();
    outln!(
        "{}",
        render(
            &[
                "grasp",
                "force closure",
                "gravity (N)",
                "ferrari-canny",
                "fc exact",
                "fc l1 (N)",
                "robust fc",
                "95% ci",
                "lift",
                "gripper pose",
            ],
            &rows
        )
    )?;
    for (i, message) in &failed {
        outln!("grasp {i}: error: {message}")?;
    }
    for r in &results {
        if let Some(d) = &r.force_closure_detail {
            for f in &d.failures {
                outln!("grasp {}: {}", r.index, f.message)?;
            }
        }
        for w in &r.warnings {
            outln!("grasp {}: warning: {w}", r.index)?;
        }
    }
    verdict()
}
