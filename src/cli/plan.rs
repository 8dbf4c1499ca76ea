//! `graspd plan --mesh FILE [--gripper ...] [--sampler ...] [--candidates N] [--metric M]
//! [--top K] [--seed S] [--json] [--export plan.glb]`.

use super::args::{load_gripper, FrameArg, LiftArgs, MeshArgs, MetricArgs, SupportPlaneArg};
use super::output::{outln, CliError};
use super::table::{num, render};
use graspd_core::planner::{
    plan, ApproachCone, PlanEvent, PlanPhase, PlanRequest, RobotSettings, SamplerKind,
};
use graspd_core::score::Metric;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Mutex;

/// Arguments of `plan`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Mesh file.
    #[arg(long)]
    mesh: PathBuf,
    /// Gripper: a preset (sawyer, robotiq-2f85, franka-hand) or a JSON file of custom parameters.
    #[arg(long, default_value = "sawyer")]
    gripper: String,
    /// Candidate sampler: antipodal or uniform_pairs (the report's).
    #[arg(long, default_value = "antipodal")]
    sampler: SamplerKind,
    /// Candidates to sample and score.
    #[arg(long, default_value_t = 1000)]
    candidates: usize,
    /// Metric ranking the candidates (robust_force_closure is the report's).
    #[arg(long, default_value = "lift_probability")]
    metric: Metric,
    /// Metrics reported per planned grasp (comma-separated).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "force_closure,gravity_resistance,ferrari_canny,robust_force_closure,lift_probability"
    )]
    metrics: Vec<Metric>,
    /// Also return grasps whose pad contacts fail force closure or the gravity check (each
    /// flagged with the failed checks).
    #[arg(long)]
    include_failing: bool,
    /// Minimum score of the ranking metric (higher is better; gravity resistance negated).
    #[arg(long)]
    min_score: Option<f64>,
    /// Grasps to return.
    #[arg(long, default_value_t = 5)]
    top: usize,
    /// Approach ring step (rad).
    #[arg(long, default_value_t = 0.001)]
    d_theta: f64,
    /// Approach path checked behind each pose (m).
    #[arg(long, default_value_t = 0.05)]
    standoff: f64,
    /// Non-maximum suppression distance (m).
    #[arg(long, default_value_t = 0.01)]
    nms_distance: f64,
    /// Gravity direction in the object frame, "x,y,z" (default straight down, -z).
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    gravity: Option<Vec<f64>>,
    /// Allowed approach directions: "dx,dy,dz,max_angle_rad" (a cone about d).
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    approach_cone: Option<Vec<f64>>,
    #[command(flatten)]
    support_plane: SupportPlaneArg,
    #[command(flatten)]
    metric_args: MetricArgs,
    #[command(flatten)]
    lift: LiftArgs,
    #[command(flatten)]
    frame: FrameArg,
    #[command(flatten)]
    mesh_args: MeshArgs,
    /// The mesh's frame name, stamped on every pose of the robot output (default the mesh
    /// file's name without its extension).
    #[arg(long)]
    frame_id: Option<String>,
    /// The retreat after the grasp (m; against gravity).
    #[arg(long)]
    retreat_distance: Option<f64>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
    /// Write a glTF binary scene (mesh, contacts, gripper at each pose).
    #[arg(long)]
    export: Option<PathBuf>,
}

pub fn run(a: Args) -> Result<(), CliError> {
    let mesh = a.mesh_args.load(&a.mesh)?;
    let gripper = load_gripper(&a.gripper)?;
    let mut score = a.metric_args.settings(a.metrics.clone(), a.frame.frame);
    score.lift = a.lift.settings();
    if let Some(g) = &a.gravity {
        let [x, y, z] = g[..] else {
            return Err(format!("--gravity takes 3 numbers x,y,z, got {}", g.len()).into());
        };
        score.gravity_direction = [x, y, z];
    }
    if a.approach_cone.as_ref().is_some_and(|c| c.len() != 4) {
        return Err("--approach-cone takes 4 numbers dx,dy,dz,max_angle_rad".into());
    }
    let req = PlanRequest {
        gripper,
        sampler: a.sampler,
        candidates: a.candidates,
        metric: a.metric,
        min_score: a.min_score,
        top: a.top,
        seed: a.metric_args.seed,
        d_theta: a.d_theta,
        standoff: a.standoff,
        nms_distance: a.nms_distance,
        approach_cone: a.approach_cone.as_ref().map(|c| ApproachCone {
            direction: [c[0], c[1], c[2]],
            max_angle: c[3],
        }),
        support_plane: a.support_plane.support_plane.clone(),
        score,
        include_failing: a.include_failing,
        robot: RobotSettings {
            frame_id: Some(a.frame_id.clone().unwrap_or_else(|| {
                a.mesh
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .filter(|s| !s.trim().is_empty())
                    .unwrap_or_else(|| graspd_core::planner::robot::DEFAULT_FRAME_ID.into())
            })),
            retreat_distance: a.retreat_distance,
            ..RobotSettings::default()
        },
        ..PlanRequest::default()
    };
    let bar = ProgressBar::new(req.candidates as u64);
    bar.set_style(
        ProgressStyle::with_template("{msg:>16} [{bar:30}] {pos}/{len} {elapsed}")
            .map_err(|e| e.to_string())?,
    );
    let bar = Mutex::new(bar);
    let on_event = |e: &PlanEvent| {
        if let (PlanEvent::Progress { phase, done, total }, Ok(b)) = (e, bar.lock()) {
            b.set_message(match phase {
                PlanPhase::Sampled => "sampled",
                PlanPhase::Scored => "scored",
                PlanPhase::ApproachSearched => "approach search",
            });
            b.set_length(*total as u64);
            b.set_position(*done as u64);
        }
    };
    let cancel = AtomicBool::new(false);
    let result = plan(&mesh, &req, &on_event, &cancel).map_err(|e| e.to_string())?;
    if let Ok(b) = bar.lock() {
        b.finish_and_clear();
    }
    if let Some(path) = &a.export {
        let mut buf = Vec::new();
        graspd_core::export::write_plan_glb(&mesh, &result, &mut buf).map_err(|e| e.to_string())?;
        std::fs::write(path, buf).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    if a.json {
        outln!(
            "{}",
            serde_json::to_string_pretty(&result).map_err(|e| e.to_string())?
        )?;
        return Ok(());
    }
    for w in &result.warnings {
        outln!("warning: {w}")?;
    }
    if let Some(m) = &result.message {
        outln!("no grasp found: {m}")?;
    }
    let rows: Vec<Vec<String>> = result
        .grasps
        .iter()
        .map(|g| {
            vec![
                g.rank.to_string(),
                num(Some(g.score)),
                format!("{:.1}", g.contact_distance * 1e3),
                format!("{:.1}", g.approach_angle.to_degrees()),
                format!("{:.1}", g.clearance_margin.to_degrees()),
                num(g.metrics.gravity_resistance),
                num(g.metrics.ferrari_canny),
                num(g.metrics.robust_force_closure.as_ref().map(|r| r.p)),
                num(g.metrics.lift_probability.as_ref().map(|r| r.p)),
                format!(
                    "[{:.4}, {:.4}, {:.4}]",
                    g.position[0], g.position[1], g.position[2]
                ),
                g.failed_checks
                    .iter()
                    .map(|c| c.name())
                    .collect::<Vec<_>>()
                    .join(", "),
            ]
        })
        .collect();
    outln!(
        "{}",
        render(
            &[
                "rank",
                "score",
                "width mm",
                "approach deg",
                "clearance deg",
                "gravity",
                "ferrari-canny",
                "robust fc",
                "lift",
                "position m",
                "fails"
            ],
            &rows
        )
    )?;
    let s = &result.stats;
    outln!(
        "candidates {} of {} draws ({:.1} % kept), {} in force closure, {} approach searches; {:.3} s (sample {:.3}, score {:.3}, approach {:.3})",
        s.sampled.kept,
        s.sampled.attempts,
        100.0 * s.sampled.kept_fraction(),
        s.in_force_closure,
        s.approach_searched,
        s.total_s,
        s.sample_s,
        s.score_s,
        s.approach_s
    )?;
    Ok(())
}
