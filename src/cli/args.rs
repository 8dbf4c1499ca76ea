//! Command-line arguments shared by several commands, each group flattened (`#[command(flatten)]`)
//! into the commands that use all of it, so that every command offers exactly the flags it uses:
//!
//! | group | flags | commands |
//! | --- | --- | --- |
//! | [`MeshArgs`] | `--units`, `--format` | `mesh-info`, `score`, `evaluate`, `plan` |
//! | [`MetricArgs`] | `--mu`, `--gamma`, `--num-facets`, `--cone`, `--mass`, `--g`, `--samples`, `--sigma`, `--rotation-sigma`, `--rfc-mode`, `--seed`, `--grip-force-limit` | `score`, `evaluate`, `plan` |
//! | [`FrameArg`] | `--frame` | `score`, `plan` (`evaluate` has `--eval-frame`, default origin) |
//! | [`OpeningArg`] | `--opening` | `score`, `evaluate` (a plan computes each grasp's opening) |
//!
//! `score --gripper` (collision check of given tip poses) and `plan --gripper` (the gripper to
//! plan for, default sawyer) are each command's own, with their own help and default; both
//! go through [`load_gripper`].

use graspd_core::gripper::Gripper;
use graspd_core::mechanics::friction_cone::ConeKind;
use graspd_core::mesh::{LoadOptions, Mesh, MeshFormat, Units};
use graspd_core::metrics::RobustMode;
use graspd_core::score::{Frame, Metric, ScoreSettings};
use std::path::{Path, PathBuf};

/// Mesh loading options shared by every command that reads a mesh.
#[derive(Debug, Clone, clap::Args)]
pub struct MeshArgs {
    /// Length unit of the mesh file: m, mm, cm or inch (converted to metres at load).
    #[arg(long, default_value = "m")]
    pub units: Units,
    /// Mesh format (obj, stl, ply, off); detected from the content when absent.
    #[arg(long)]
    pub format: Option<MeshFormat>,
}

impl MeshArgs {
    /// Loads and repairs the mesh at `path`, converted to metres.
    pub fn load(&self, path: &Path) -> Result<Mesh, String> {
        let opts = LoadOptions {
            format: self.format,
            units: self.units,
            ..LoadOptions::default()
        };
        Mesh::load_path(path, &opts).map_err(|e| format!("{}: {e}", path.display()))
    }
}

/// Metric settings shared by `score`, `evaluate` and `plan` (SI units; the defaults are the
/// report's constants, with g = 9.81 m/s²).
#[derive(Debug, Clone, clap::Args)]
pub struct MetricArgs {
    /// Friction coefficient.
    #[arg(long, default_value_t = 0.5)]
    pub mu: f64,
    /// Torsional friction coefficient (m).
    #[arg(long, default_value_t = 0.1)]
    pub gamma: f64,
    /// Friction pyramid edges.
    #[arg(long, default_value_t = 64)]
    pub num_facets: usize,
    /// Friction cone: pyramid (the report's) or exact.
    #[arg(long, default_value = "pyramid")]
    pub cone: ConeKind,
    /// Object mass (kg).
    #[arg(long, default_value_t = 0.25)]
    pub mass: f64,
    /// Gravitational acceleration (m/s^2).
    #[arg(long, default_value_t = 9.81)]
    pub g: f64,
    /// Monte Carlo samples (Ferrari-Canny, robust force closure).
    #[arg(long, default_value_t = 1000)]
    pub samples: usize,
    /// Robust force closure noise (m).
    #[arg(long, default_value_t = 0.005)]
    pub sigma: f64,
    /// Robust force closure rotation noise in pose mode (rad).
    #[arg(long, default_value_t = 0.05)]
    pub rotation_sigma: f64,
    /// Robust force closure mode: contacts (the report's) or pose.
    #[arg(long, default_value = "contacts")]
    pub rfc_mode: RobustMode,
    /// Seed of the Monte Carlo metrics.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Gripper force limit (N) deciding whether gravity resistance holds.
    #[arg(long, default_value_t = 40.0)]
    pub grip_force_limit: f64,
}

impl MetricArgs {
    /// The library's score settings for `metrics`, with torques taken about (and gravity
    /// acting at) `frame`. What these flags do not set (the tip-pose opening, a gripper to
    /// check poses against, ...) keeps [`ScoreSettings::default`]; the caller sets it.
    pub fn settings(&self, metrics: Vec<Metric>, frame: Frame) -> ScoreSettings {
        ScoreSettings {
            metrics,
            mu: self.mu,
            gamma: self.gamma,
            num_facets: self.num_facets,
            cone: self.cone,
            mass: self.mass,
            g: self.g,
            frame,
            samples: self.samples,
            sigma: self.sigma,
            rotation_sigma: self.rotation_sigma,
            rfc_mode: self.rfc_mode,
            seed: self.seed,
            grip_force_limit: Some(self.grip_force_limit),
            ..ScoreSettings::default()
        }
    }
}

/// The torque reference of `score` and `plan`.
#[derive(Debug, Clone, clap::Args)]
pub struct FrameArg {
    /// Torque reference and gravity's point of action: com (centre of mass) or origin (the
    /// report's reading).
    #[arg(long, default_value = "com")]
    pub frame: Frame,
}

/// The opening of tip-pose grasps, for `score` and `evaluate`.
#[derive(Debug, Clone, clap::Args)]
pub struct OpeningArg {
    /// Opening (m) for tip-pose grasps that give none.
    #[arg(long, default_value_t = 0.075)]
    pub opening: f64,
}

/// The gripper named by `spec`: a preset name ([`Gripper::PRESETS`]) or the path of a JSON
/// file of custom parameters (the `"gripper"` of any plan output).
pub fn load_gripper(spec: &str) -> Result<Gripper, String> {
    if Gripper::PRESETS.contains(&spec) {
        return Gripper::preset(spec).map_err(|e| e.to_string());
    }
    let path = PathBuf::from(spec);
    if path.exists() {
        return Gripper::from_path(&path).map_err(|e| format!("{}: {e}", path.display()));
    }
    Err(format!(
        "unknown gripper {spec:?}: expected one of {} or a JSON file",
        Gripper::PRESETS.join(", ")
    ))
}
