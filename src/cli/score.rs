//! `graspd score --mesh FILE --grasps GRASPS.json [--metrics ...] [...] [--json]`.

use super::args::{load_gripper, FrameArg, MeshArgs, MetricArgs, OpeningArg};
use super::output::{outln, CliError};
use super::read_json;
use super::table::{num, render};
use graspd_core::grasp::GraspSpec;
use graspd_core::score::{score_spec, GraspScore, Metric, ScoreSettings};
use rayon::prelude::*;
use serde::Deserialize;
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
    /// Comma-separated metrics (default: all).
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
    mesh_args: MeshArgs,
    /// Print JSON.
    #[arg(long)]
    json: bool,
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
    let metrics = a.metrics.clone().unwrap_or_else(|| Metric::ALL.to_vec());
    let settings = ScoreSettings {
        default_opening: a.opening.opening,
        gripper: a.gripper.as_deref().map(load_gripper).transpose()?,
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
    let mut results: Vec<GraspScore> = Vec::new();
    let mut paths = Vec::new();
    for (i, g) in file.grasps.iter().enumerate() {
        let path = match (&a.mesh, &g.mesh) {
            (Some(m), _) => m.clone(),
            (None, Some(m)) => base.join(m),
            (None, None) => {
                return Err(format!("grasp {i} names no mesh and --mesh is not given").into())
            }
        };
        if !meshes.contains_key(&path) {
            let m = a.mesh_args.load(&path)?;
            meshes.insert(path.clone(), m);
        }
        paths.push(path);
    }
    let scored: Vec<Result<GraspScore, String>> = file
        .grasps
        .par_iter()
        .enumerate()
        .map(|(i, g)| {
            let mut s = settings.clone();
            s.seed = settings.seed.wrapping_add(i as u64);
            score_spec(&meshes[&paths[i]], &g.spec, i, &s).map_err(|e| format!("grasp {i}: {e}"))
        })
        .collect();
    for r in scored {
        results.push(r?);
    }
    if a.json {
        let out = serde_json::json!({ "results": results, "settings": settings });
        outln!(
            "{}",
            serde_json::to_string_pretty(&out).map_err(|e| e.to_string())?
        )?;
        return Ok(());
    }
    let rows: Vec<Vec<String>> = results
        .iter()
        .map(|r| {
            vec![
                r.index.to_string(),
                r.force_closure.map(|b| b.to_string()).unwrap_or("-".into()),
                num(r.gravity_resistance),
                num(r.ferrari_canny),
                num(r.ferrari_canny_exact),
                num(r.robust_force_closure.as_ref().map(|x| x.p)),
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
                "robust fc",
                "95% ci",
                "gripper pose",
            ],
            &rows
        )
    )?;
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
    Ok(())
}
