//! Command-line arguments shared by several commands, each group flattened (`#[command(flatten)]`)
//! into the commands that use all of it, so that every command offers exactly the flags it uses:
//!
//! | group | flags | commands |
//! | --- | --- | --- |
//! | [`MeshArgs`] | `--units`, `--format` | `mesh-info`, `score`, `evaluate`, `plan` |
//! | [`MetricArgs`] | `--mu`, `--gamma`, `--num-facets`, `--cone`, `--mass`, `--g`, `--samples`, `--sigma`, `--rotation-sigma`, `--rfc-mode`, `--seed`, `--grip-force-limit` | `score`, `evaluate`, `plan` |
//! | [`FrameArg`] | `--frame` | `score`, `plan` (`evaluate` has `--eval-frame`, default origin) |
//! | [`OpeningArg`] | `--opening` | `score`, `evaluate` (a plan computes each grasp's opening) |
//! | [`LiftArgs`] | `--lift-samples`, `--lift-sigma`, `--lift-rotation-sigma`, `--shake-acceleration`, `--shake-angular-acceleration`, `--soft-radius` | `score`, `plan` |
//! | [`SupportPlaneArg`] | `--support-plane` | `score`, `plan` |
//!
//! `score --gripper` (collision check of given tip poses) and `plan --gripper` (the gripper to
//! plan for, default sawyer) are each command's own, with their own help and default; both
//! go through [`load_gripper`].

use graspd_core::gripper::{Gripper, SupportPlaneSpec};
use graspd_core::mechanics::friction_cone::ConeKind;
use graspd_core::mesh::{LoadOptions, Mesh, MeshFormat, Units};
use graspd_core::metrics::LiftParams;
use graspd_core::metrics::RobustMode;
use graspd_core::score::{Frame, LiftSettings, Metric, ScoreSettings};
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
    /// Factor of the torque rows (1/m) in ferrari_canny_l1's and wrench_volume's wrenches
    /// (1: N and N·m as they are, Dex-Net's default).
    #[arg(long, default_value_t = 1.0)]
    pub torque_scaling: f64,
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
            torque_scaling: self.torque_scaling,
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

/// Lift probability's parameters ([`LiftSettings`]; SI units), for `score` and `plan`.
#[derive(Debug, Clone, clap::Args)]
pub struct LiftArgs {
    /// Lift probability: perturbed samples.
    #[arg(long, default_value_t = LiftParams::SAMPLES)]
    pub lift_samples: usize,
    /// Lift probability: pose translation noise, standard deviation per axis (m).
    #[arg(long, default_value_t = LiftParams::SIGMA)]
    pub lift_sigma: f64,
    /// Lift probability: pose rotation noise, standard deviation per axis (rad).
    #[arg(long, default_value_t = LiftParams::ROTATION_SIGMA)]
    pub lift_rotation_sigma: f64,
    /// Lift probability: shake acceleration along each gripper axis (m/s^2).
    #[arg(long, default_value_t = LiftParams::SHAKE_ACCELERATION)]
    pub shake_acceleration: f64,
    /// Lift probability: shake angular acceleration about each gripper axis (rad/s^2).
    #[arg(long, default_value_t = LiftParams::SHAKE_ANGULAR_ACCELERATION)]
    pub shake_angular_acceleration: f64,
    /// Lift probability: soft contact radius of a pad, the least distance of a contact to the pad's border (m).
    #[arg(long, default_value_t = LiftParams::SOFT_RADIUS)]
    pub soft_radius: f64,
}

impl LiftArgs {
    /// The library's lift settings.
    pub fn settings(&self) -> LiftSettings {
        LiftSettings {
            samples: self.lift_samples,
            sigma: self.lift_sigma,
            rotation_sigma: self.lift_rotation_sigma,
            shake_acceleration: self.shake_acceleration,
            shake_angular_acceleration: self.shake_angular_acceleration,
            soft_radius: self.soft_radius,
        }
    }
}

/// The support plane (table) of `score` and `plan`.
#[derive(Debug, Clone, clap::Args)]
pub struct SupportPlaneArg {
    /// Support plane the gripper must not enter: "auto" (under the mesh's lowest point along
    /// gravity), "none" (an object held in free space), or "px,py,pz,nx,ny,nz" (a point, m,
    /// and the upward normal).
    #[arg(long, default_value = "auto", value_parser = parse_plane)]
    pub support_plane: SupportPlaneSpec,
}

/// `auto`, `none`, or six numbers `px,py,pz,nx,ny,nz`.
fn parse_plane(s: &str) -> Result<SupportPlaneSpec, String> {
    match s {
        "auto" => Ok(SupportPlaneSpec::Auto),
        "none" => Ok(SupportPlaneSpec::None),
        _ => {
            let v: Vec<f64> = s
                .split(',')
                .map(|x| x.trim().parse::<f64>().map_err(|e| format!("{x:?}: {e}")))
                .collect::<Result<_, _>>()?;
            let [px, py, pz, nx, ny, nz] = v[..] else {
                return Err(format!(
                    "takes auto, none or 6 numbers (point, normal), got {}",
                    v.len()
                ));
            };
            Ok(SupportPlaneSpec::Custom {
                point: [px, py, pz],
                normal: [nx, ny, nz],
            })
        }
    }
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
