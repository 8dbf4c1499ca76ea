//! Scoring grasps: one request type and one function that computes the requested metrics for
//! a grasp on a mesh. The CLI (and the service) are thin adapters over [`score_grasp`].

use crate::grasp::{pose_to_matrix, Grasp, GraspError, GraspSpec, NormalsFrom};
use crate::gripper::approach::{check_pose, ApproachParams, PoseCheck};
use crate::gripper::{CollisionChecker, Gripper, SupportPlaneSpec};
use crate::mechanics::contact::ContactModel;
use crate::mechanics::forces::ForceProblem;
use crate::mechanics::friction_cone::{ConeKind, FrictionCone};
use crate::mechanics::grasp_map::GraspMap;
use crate::mesh::Mesh;
use crate::metrics::montecarlo::NEVER;
use crate::metrics::{
    ferrari_canny_exact, ferrari_canny_l1, ferrari_canny_sampled_until, force_closure,
    gravity_resistance, lift_probability_until, line_test, robust_force_closure_until,
    wrench_volume, ClosureFailure, ExactFerrariCanny, GravityResistance, L1Epsilon, LiftParams,
    LiftProbability, RobustForceClosure, RobustMode, RobustParams, WrenchVolume,
};
use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// A grasp quality metric.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum Metric {
    /// Two-contact line test and the general LP test.
    ForceClosure,
    /// Least contact force holding the object against gravity (N; lower is better).
    GravityResistance,
    /// Sampled Ferrari-Canny, the report's (1/N; higher is better). A grasp not in force
    /// closure has every sample infeasible, which the report reads as `inf` and so it is
    /// reported; wherever a higher score ranks better (the planner's ranking, `min_score`)
    /// it ranks as 0, the worst. Its wrench space mixes N and N·m unnormalised, so it grows
    /// with the object's size `L` as about `L` while torques dominate (a small part) and
    /// levels off once the forces do.
    FerrariCanny,
    /// Exact Ferrari-Canny: the L2 form's certified value by polytope refinement of the
    /// wrench set (1/N; higher is better; [`crate::metrics::ferrari_canny_exact()`]).
    FerrariCannyExact,
    /// Ferrari-Canny's L1 epsilon, GraspIt!'s and Dex-Net's "epsilon quality": the largest
    /// ball about the origin in the convex hull of the primitive contact wrenches (N, torques
    /// times `torque_scaling`; higher is better; [`crate::metrics::ferrari_canny_l1`]).
    FerrariCannyL1,
    /// The 6-D volume of the same hull (N⁶, torques times `torque_scaling`; higher is better;
    /// [`crate::metrics::wrench_volume`]; tens of milliseconds per grasp).
    WrenchVolume,
    /// Robust force closure probability (higher is better).
    RobustForceClosure,
    /// Probability that the gripper lifts the object: its pads close, settle and hold against
    /// gravity and a shake under pose noise ([`crate::metrics::lift`]; higher is better).
    LiftProbability,
}

impl Metric {
    /// Every metric.
    pub const ALL: [Metric; 8] = [
        Metric::ForceClosure,
        Metric::GravityResistance,
        Metric::FerrariCanny,
        Metric::FerrariCannyExact,
        Metric::FerrariCannyL1,
        Metric::WrenchVolume,
        Metric::RobustForceClosure,
        Metric::LiftProbability,
    ];

    /// The metrics computed when a request names none: every metric but the L1 epsilon and the
    /// wrench volume (tens of ms), which are computed only when asked for by name; exact
    /// Ferrari-Canny is in it since it met its 1 ms target (a median of about 0.6 ms per
    /// grasp on the reference grasps, BENCHMARKS.md).
    pub const DEFAULT: [Metric; 6] = [
        Metric::ForceClosure,
        Metric::GravityResistance,
        Metric::FerrariCanny,
        Metric::FerrariCannyExact,
        Metric::RobustForceClosure,
        Metric::LiftProbability,
    ];

    /// The snake_case name.
    pub fn name(self) -> &'static str {
        match self {
            Self::ForceClosure => "force_closure",
            Self::GravityResistance => "gravity_resistance",
            Self::FerrariCanny => "ferrari_canny",
            Self::FerrariCannyExact => "ferrari_canny_exact",
            Self::FerrariCannyL1 => "ferrari_canny_l1",
            Self::WrenchVolume => "wrench_volume",
            Self::RobustForceClosure => "robust_force_closure",
            Self::LiftProbability => "lift_probability",
        }
    }
}

impl std::str::FromStr for Metric {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Metric::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| {
                format!(
                    "unknown metric {s:?}: expected one of {}",
                    Metric::ALL.map(|m| m.name()).join(", ")
                )
            })
    }
}

/// Where torques are taken about and where gravity acts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum Frame {
    /// The mesh's centre of mass (default: metrics are then invariant under rigid motion).
    #[default]
    CenterOfMass,
    /// The mesh's origin (the report's reading: gravity at the origin, torques about it).
    Origin,
}

impl std::str::FromStr for Frame {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "com" | "center_of_mass" => Ok(Self::CenterOfMass),
            "origin" => Ok(Self::Origin),
            _ => Err(format!("unknown frame {s:?}: expected com or origin")),
        }
    }
}

/// Settings of a score request (SI units). Defaults are the report's constants, with
/// g = 9.81 m/s² and the centre-of-mass frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(default, deny_unknown_fields)]
#[cfg_attr(feature = "openapi", schema(default))]
pub struct ScoreSettings {
    /// Metrics to compute.
    pub metrics: Vec<Metric>,
    /// Friction coefficient.
    pub mu: f64,
    /// Torsional friction coefficient (m).
    pub gamma: f64,
    /// Pyramid edges.
    pub num_facets: usize,
    /// Pyramid or exact cone.
    pub cone: ConeKind,
    /// Contact model.
    pub contact_model: ContactModel,
    /// Object mass (kg).
    pub mass: f64,
    /// Gravitational acceleration (m/s²).
    pub g: f64,
    /// Gravity direction in the object frame (unit; default -z).
    pub gravity_direction: [f64; 3],
    /// Torque reference and gravity's point of action.
    pub frame: Frame,
    /// Monte Carlo samples (Ferrari-Canny and robust force closure).
    pub samples: usize,
    /// Robust force closure translation noise (m).
    pub sigma: f64,
    /// Robust force closure rotation noise, pose mode (rad).
    pub rotation_sigma: f64,
    /// Robust force closure mode.
    pub rfc_mode: RobustMode,
    /// Seed of every Monte Carlo metric.
    pub seed: u64,
    /// Relative tolerance of exact Ferrari-Canny.
    pub exact_tolerance: f64,
    /// Factor of the torque rows (1/m) in the L1 metrics' wrenches (`ferrari_canny_l1`,
    /// `wrench_volume`): 1 reads N and N·m as they are (Dex-Net's default); `1 / r` with
    /// `r` the object's size makes them size-independent.
    pub torque_scaling: f64,
    /// Gripper force limit (N) for `gravity.holds`.
    pub grip_force_limit: Option<f64>,
    /// Opening (m) for tip-pose grasps without one.
    pub default_opening: f64,
    /// When given, each grasp's tip pose is checked for collision with this gripper, and
    /// the collision-free run of approach angles around it is measured.
    #[cfg_attr(feature = "openapi", schema(schema_with = crate::schema::optional_gripper_choice))]
    #[serde(deserialize_with = "crate::gripper::deserialize_opt_gripper")]
    pub gripper: Option<Gripper>,
    /// Approach path checked behind the pose (m).
    pub standoff: f64,
    /// Approach ring step for the clearance margin (rad).
    pub approach_d_theta: f64,
    /// The support plane (table) for collisions of the gripper: under the mesh (`auto`, the
    /// default), `none` (an object held in free space), or a given plane. A plan takes its
    /// own `support_plane` instead.
    pub support_plane: SupportPlaneSpec,
    /// Parameters of lift probability.
    pub lift: LiftSettings,
}

/// Parameters of lift probability ([`crate::metrics::lift`]; SI units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(default, deny_unknown_fields)]
#[cfg_attr(feature = "openapi", schema(default))]
pub struct LiftSettings {
    /// Perturbed samples (default 64).
    pub samples: usize,
    /// Pose translation noise, standard deviation per axis (m; default 0.003).
    pub sigma: f64,
    /// Pose rotation noise, standard deviation per axis (rad; default 0.03).
    pub rotation_sigma: f64,
    /// Linear acceleration of the shake along each gripper axis (m/s²; default 9.81).
    pub shake_acceleration: f64,
    /// Angular acceleration of the shake about each gripper axis (rad/s²; default 20).
    pub shake_angular_acceleration: f64,
    /// Soft contact radius of a pad: the least distance of a holding contact to the pad's
    /// border (m; default 0.002).
    pub soft_radius: f64,
}

impl Default for LiftSettings {
    fn default() -> Self {
        Self {
            samples: LiftParams::SAMPLES,
            sigma: LiftParams::SIGMA,
            rotation_sigma: LiftParams::ROTATION_SIGMA,
            shake_acceleration: LiftParams::SHAKE_ACCELERATION,
            shake_angular_acceleration: LiftParams::SHAKE_ANGULAR_ACCELERATION,
            soft_radius: LiftParams::SOFT_RADIUS,
        }
    }
}

impl Default for ScoreSettings {
    fn default() -> Self {
        let c = FrictionCone::default();
        Self {
            metrics: Metric::DEFAULT.to_vec(),
            mu: c.mu,
            gamma: c.gamma,
            num_facets: c.num_facets,
            cone: c.kind,
            contact_model: c.model,
            mass: 0.25,
            g: 9.81,
            gravity_direction: [0.0, 0.0, -1.0],
            frame: Frame::CenterOfMass,
            samples: 1000,
            sigma: 0.005,
            rotation_sigma: 0.05,
            rfc_mode: RobustMode::Contacts,
            seed: 0,
            exact_tolerance: 1e-3,
            torque_scaling: 1.0,
            grip_force_limit: Some(40.0),
            default_opening: 0.075,
            gripper: None,
            standoff: 0.05,
            approach_d_theta: 0.001,
            support_plane: SupportPlaneSpec::Auto,
            lift: LiftSettings::default(),
        }
    }
}

/// Support queries the exact Ferrari-Canny refinement may make per grasp (the reference
/// grasps certify in 38-64; each query adds a vertex to the polytope, so this also bounds
/// its memory); past it the result carries its bounds with `certified: false`.
pub const EXACT_FC_BUDGET: usize = 1_000;

/// The most primitive wrenches (two contacts times each cone's generators) whose whole hull
/// `wrench_volume` builds: a 6-D hull of n points on cone edges has about n² facets (the
/// report's 256 give ~120,000, ~15 MB), so the count is bounded (num_facets <= 128 for soft
/// fingers).
pub const MAX_VOLUME_PRIMITIVES: usize = 512;

/// Hard caps on request sizes.
pub const MAX_SAMPLES: usize = 1_000_000;

/// Why score settings are unusable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SettingsError {
    /// A parameter is out of range; says which and why.
    #[error("{field}: {message}")]
    Invalid {
        /// Parameter name.
        field: &'static str,
        /// What is wrong.
        message: String,
    },
}

fn invalid(field: &'static str, message: impl Into<String>) -> SettingsError {
    SettingsError::Invalid {
        field,
        message: message.into(),
    }
}

impl ScoreSettings {
    /// The friction cone these settings describe.
    pub fn friction_cone(&self) -> FrictionCone {
        FrictionCone {
            mu: self.mu,
            gamma: self.gamma,
            num_facets: self.num_facets,
            kind: self.cone,
            model: self.contact_model,
        }
    }

    /// The settings of grasp `index` of a batch: its Monte Carlo seed is `seed + index`
    /// (wrapping), so the grasps of one request draw independent streams and a grasp's
    /// result does not depend on the batch's size or order of completion. Every door
    /// (CLI, REST, gRPC, Python) scores a batch through [`score_spec`], which applies it.
    pub fn for_grasp(&self, index: usize) -> ScoreSettings {
        ScoreSettings {
            seed: self.seed.wrapping_add(index as u64),
            ..self.clone()
        }
    }

    /// The gripper whose pads close tip poses and whose grasps lift probability judges: the
    /// settings' `gripper`, or the report's `sawyer` when none is given.
    pub fn pad_gripper(&self) -> Gripper {
        self.gripper
            .clone()
            .unwrap_or_else(|| Gripper::preset("sawyer").expect("the sawyer preset exists"))
    }

    /// The lift probability parameters these settings describe for an object of `mesh`'s
    /// mass properties (`mass` kg): the gripper's `max_grip_force`, else `grip_force_limit`,
    /// else 40 N per pad.
    pub fn lift_params(&self, mesh: &Mesh, gripper: &Gripper) -> LiftParams {
        let mp = mesh.mass_properties();
        LiftParams {
            samples: self.lift.samples,
            sigma: self.lift.sigma,
            rotation_sigma: self.lift.rotation_sigma,
            mu: self.mu,
            grip_force: gripper
                .max_grip_force
                .or(self.grip_force_limit)
                .unwrap_or(40.0),
            mass: self.mass,
            g: self.g,
            gravity_direction: Vector3::from(self.gravity_direction).normalize(),
            center_of_mass: mp.center_of_mass,
            inertia: mp.inertia_per_kg * self.mass,
            shake_acceleration: self.lift.shake_acceleration,
            shake_angular_acceleration: self.lift.shake_angular_acceleration,
            soft_radius: self.lift.soft_radius,
            seed: self.seed,
        }
    }

    /// The robust force closure parameters these settings describe.
    pub fn robust_params(&self) -> RobustParams {
        RobustParams {
            samples: self.samples,
            sigma: self.sigma,
            rotation_sigma: self.rotation_sigma,
            mode: self.rfc_mode,
            snap: true,
            seed: self.seed,
        }
    }

    /// Checks every parameter.
    pub fn validate(&self) -> Result<(), SettingsError> {
        self.friction_cone().validate().map_err(|e| {
            let field = match e {
                crate::mechanics::friction_cone::ConeError::Mu(_) => "mu",
                crate::mechanics::friction_cone::ConeError::Gamma(_) => "gamma",
                crate::mechanics::friction_cone::ConeError::Facets(_) => "num_facets",
            };
            invalid(field, e.to_string())
        })?;
        let pos = |field: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(invalid(
                    field,
                    format!(
                        "must be a positive finite number, got {}",
                        crate::number::Short(v)
                    ),
                ))
            }
        };
        pos("mass", self.mass)?;
        pos("g", self.g)?;
        pos("default_opening", self.default_opening)?;
        pos("exact_tolerance", self.exact_tolerance)?;
        pos("torque_scaling", self.torque_scaling)?;
        if self.metrics.contains(&Metric::WrenchVolume) {
            let per_contact = self.friction_cone().generators().len();
            if 2 * per_contact > MAX_VOLUME_PRIMITIVES {
                return Err(invalid(
                    "num_facets",
                    format!(
                        "wrench_volume builds the whole hull of the primitive wrenches: at most \
                         {MAX_VOLUME_PRIMITIVES} of them (num_facets {} gives {}; at most {} with this \
                         contact model)",
                        self.num_facets,
                        2 * per_contact,
                        self.num_facets * MAX_VOLUME_PRIMITIVES / (2 * per_contact)
                    ),
                ));
            }
        }
        if !(self.sigma.is_finite() && self.sigma >= 0.0) {
            return Err(invalid(
                "sigma",
                format!("must be >= 0 (m), got {}", crate::number::Short(self.sigma)),
            ));
        }
        if !(self.rotation_sigma.is_finite() && self.rotation_sigma >= 0.0) {
            return Err(invalid(
                "rotation_sigma",
                format!(
                    "must be >= 0 (rad), got {}",
                    crate::number::Short(self.rotation_sigma)
                ),
            ));
        }
        if self.samples == 0 || self.samples > MAX_SAMPLES {
            return Err(invalid(
                "samples",
                format!("must be between 1 and {MAX_SAMPLES}, got {}", self.samples),
            ));
        }
        let d = Vector3::from(self.gravity_direction);
        if !d.iter().all(|v| v.is_finite()) || d.norm() < 1e-12 {
            return Err(invalid(
                "gravity_direction",
                "must be a non-zero finite vector",
            ));
        }
        if let Some(l) = self.grip_force_limit {
            pos("grip_force_limit", l)?;
        }
        if let Some(g) = &self.gripper {
            g.validate()
                .map_err(|e| invalid("gripper", e.to_string()))?;
        }
        if !(self.standoff.is_finite() && (0.0..=1.0).contains(&self.standoff)) {
            return Err(invalid(
                "standoff",
                format!(
                    "must be between 0 and 1 m, got {}",
                    crate::number::Short(self.standoff)
                ),
            ));
        }
        let l = &self.lift;
        if l.samples == 0 || l.samples > MAX_SAMPLES {
            return Err(invalid(
                "lift.samples",
                format!("must be between 1 and {MAX_SAMPLES}, got {}", l.samples),
            ));
        }
        let non_negative = [
            ("lift.sigma", l.sigma, "m"),
            ("lift.rotation_sigma", l.rotation_sigma, "rad"),
            ("lift.shake_acceleration", l.shake_acceleration, "m/s²"),
            (
                "lift.shake_angular_acceleration",
                l.shake_angular_acceleration,
                "rad/s²",
            ),
            ("lift.soft_radius", l.soft_radius, "m"),
        ];
        for (field, v, unit) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return Err(invalid(
                    field,
                    format!("must be >= 0 ({unit}), got {}", crate::number::Short(v)),
                ));
            }
        }
        if let SupportPlaneSpec::Custom { point, normal } = &self.support_plane {
            let n = Vector3::from(*normal);
            if !point.iter().chain(normal.iter()).all(|v| v.is_finite()) || n.norm() < 1e-12 {
                return Err(invalid(
                    "support_plane",
                    "needs a finite point and a non-zero normal",
                ));
            }
        }
        if !(self.approach_d_theta.is_finite() && (1e-4..=0.5).contains(&self.approach_d_theta)) {
            return Err(invalid(
                "approach_d_theta",
                format!(
                    "must be between 1e-4 and 0.5 rad, got {}",
                    crate::number::Short(self.approach_d_theta)
                ),
            ));
        }
        Ok(())
    }
}

/// Force closure output.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct ClosureOut {
    /// The two-contact line test (the report's course test).
    pub line_test: bool,
    /// The general test (rank 6 and a strictly interior internal force).
    pub general: bool,
    /// Reasons, when not in closure.
    pub failures: Vec<FailureOut>,
}

/// A failure with its message: serialised as the reason's fields (tagged by `kind`) and
/// `message`, once (a `rank_deficient` reason carries its own, the same sentence). Its
/// OpenAPI schema, one named schema per kind, is in `crate::schema`.
#[derive(Debug, Clone, PartialEq)]
pub struct FailureOut {
    /// Structured reason.
    pub reason: ClosureFailure,
    /// A sentence.
    pub message: String,
}

impl Serialize for FailureOut {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        struct Flat<'a> {
            #[serde(flatten)]
            reason: &'a ClosureFailure,
            #[serde(skip_serializing_if = "Option::is_none")]
            message: Option<&'a str>,
        }
        let own = matches!(self.reason, ClosureFailure::RankDeficient { .. });
        Flat {
            reason: &self.reason,
            message: (!own).then_some(self.message.as_str()),
        }
        .serialize(serializer)
    }
}

/// The scores of one grasp.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct GraspScore {
    /// Index of the grasp in the request.
    pub index: usize,
    /// Contacts used (m).
    pub contacts: [[f64; 3]; 2],
    /// Outward normals used.
    pub normals: [[f64; 3]; 2],
    /// Where the normals came from.
    pub normals_from: NormalsFrom,
    /// Tip pose used (4x4 row-major).
    pub tip_pose: [[f64; 4]; 4],
    /// Opening (m).
    pub opening: f64,
    /// Force closure by the line test (the report's), when requested.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub force_closure: Option<bool>,
    /// Details of force closure.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub force_closure_detail: Option<ClosureOut>,
    /// Gravity resistance headline (N, Σ‖f_i‖; lower is better; "inf" when infeasible).
    #[serde(
        skip_serializing_if = "Option::is_none",
        serialize_with = "crate::json::opt_f64_or_inf"
    )]
    #[cfg_attr(feature = "openapi", schema(schema_with = crate::schema::optional_number_or_inf))]
    pub gravity_resistance: Option<f64>,
    /// Gravity resistance details.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gravity: Option<GravityResistance>,
    /// Sampled Ferrari-Canny (1/N).
    #[serde(
        skip_serializing_if = "Option::is_none",
        serialize_with = "crate::json::opt_f64_or_inf"
    )]
    #[cfg_attr(feature = "openapi", schema(schema_with = crate::schema::optional_number_or_inf))]
    pub ferrari_canny: Option<f64>,
    /// Exact Ferrari-Canny (1/N).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ferrari_canny_exact: Option<f64>,
    /// Exact Ferrari-Canny details (bounds, worst wrench).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ferrari_canny_exact_detail: Option<ExactFerrariCanny>,
    /// Ferrari-Canny's L1 epsilon (N, torques times `torque_scaling`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ferrari_canny_l1: Option<f64>,
    /// L1 epsilon details (closure, worst wrench).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ferrari_canny_l1_detail: Option<L1Epsilon>,
    /// The L1 wrench space's 6-D volume (N⁶, torques times `torque_scaling`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wrench_volume: Option<f64>,
    /// Wrench volume details (hull size).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wrench_volume_detail: Option<WrenchVolume>,
    /// Robust force closure.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub robust_force_closure: Option<RobustForceClosure>,
    /// Lift probability.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lift_probability: Option<LiftProbability>,
    /// Collision check of the tip pose with `settings.gripper`, when given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub collision: Option<PoseCheck>,
    /// Notes.
    pub warnings: Vec<String>,
    /// Wall-clock seconds per metric.
    pub timing_s: std::collections::BTreeMap<&'static str, f64>,
}

impl GraspScore {
    /// Takes the metrics of `other`, the same grasp scored with other metrics, that this score
    /// lacks, with their timings and any warning not already here.
    pub fn merge(&mut self, other: GraspScore) {
        fn fill<T>(a: &mut Option<T>, b: Option<T>) {
            if a.is_none() {
                *a = b;
            }
        }
        fill(&mut self.force_closure, other.force_closure);
        fill(&mut self.force_closure_detail, other.force_closure_detail);
        fill(&mut self.gravity_resistance, other.gravity_resistance);
        fill(&mut self.gravity, other.gravity);
        fill(&mut self.ferrari_canny, other.ferrari_canny);
        fill(&mut self.ferrari_canny_exact, other.ferrari_canny_exact);
        fill(
            &mut self.ferrari_canny_exact_detail,
            other.ferrari_canny_exact_detail,
        );
        fill(&mut self.ferrari_canny_l1, other.ferrari_canny_l1);
        fill(
            &mut self.ferrari_canny_l1_detail,
            other.ferrari_canny_l1_detail,
        );
        fill(&mut self.wrench_volume, other.wrench_volume);
        fill(&mut self.wrench_volume_detail, other.wrench_volume_detail);
        fill(&mut self.robust_force_closure, other.robust_force_closure);
        fill(&mut self.lift_probability, other.lift_probability);
        fill(&mut self.collision, other.collision);
        for w in other.warnings {
            if !self.warnings.contains(&w) {
                self.warnings.push(w);
            }
        }
        for (k, v) in other.timing_s {
            self.timing_s.entry(k).or_insert(v);
        }
    }
}

/// Resolves `spec` on `mesh` and scores it: the grasp as given (contacts, contacts and
/// normals, or a tip pose whose fingers close on the mesh from `opening`, default
/// `s.default_opening`), then the metrics `s.metrics` of [`score_grasp`]. `index` is the
/// grasp's place in a batch: copied into the result, and added to the Monte Carlo seed
/// ([`ScoreSettings::for_grasp`]).
///
/// # Errors
/// A [`GraspError`] when the grasp cannot be resolved (neither contacts nor a tip pose, not
/// two points, non-finite values, a pose that is not rigid, fingers that close on nothing).
///
/// # Example
///
/// A top-down grasp of a 5 x 4 x 6 cm box given as a tip pose: the fingers open 5 cm apart
/// along y, centred 3 cm up, and close until their pads touch the faces y = ±2 cm. The
/// Sawyer's pads (the default gripper) reach 2 mm below the tip, so each presses on its face
/// from z = 2.8 cm to the box's top at 6 cm, and the squeeze line runs through the middle of
/// that band, z = 4.4 cm.
///
/// ```
/// use graspd_core::grasp::{GraspSpec, NormalsFrom};
/// use graspd_core::mesh::{Mesh, RepairOptions};
/// use graspd_core::score::{score_spec, Metric, ScoreSettings};
/// use nalgebra::Vector3;
///
/// let raw = graspd_core::shapes::box_mesh(Vector3::new(0.05, 0.04, 0.06));
/// let mesh = Mesh::from_raw(raw, &RepairOptions::default()).unwrap();
/// // Row-major 4x4: x, y (closing) and z (approach, pointing down) axes, then the origin.
/// let grasp = GraspSpec {
///     tip_pose: Some([
///         [-1.0, 0.0, 0.0, 0.0],
///         [0.0, 1.0, 0.0, 0.0],
///         [0.0, 0.0, -1.0, 0.03],
///         [0.0, 0.0, 0.0, 1.0],
///     ]),
///     opening: Some(0.05),
///     ..GraspSpec::default()
/// };
/// let settings = ScoreSettings {
///     metrics: vec![Metric::ForceClosure, Metric::GravityResistance],
///     mu: 0.5,
///     ..ScoreSettings::default()
/// };
/// let score = score_spec(&mesh, &grasp, 7, &settings).unwrap();
/// assert_eq!(score.index, 7);
/// assert_eq!(score.normals_from, NormalsFrom::ClosingFingers);
/// for c in score.contacts {
///     assert!((c[1].abs() - 0.02).abs() < 1e-9 && (c[2] - 0.044).abs() < 1e-9);
/// }
/// assert_eq!(score.force_closure, Some(true));
/// // Gravity at the centre of mass (z = 3 cm) acts on the vertical through the squeeze line's
/// // midpoint: each finger carries half the weight m g by friction, its normal force m g / (2 mu),
/// // and the least total contact force Σ‖f_i‖ is m g sqrt(1 + 1/mu²) (0.25 kg, 9.81 m/s²).
/// let expect = 0.25 * 9.81 * (1.0f64 + 1.0 / 0.25).sqrt();
/// assert!((score.gravity_resistance.unwrap() - expect).abs() < 1e-6 * expect);
/// assert!(score.ferrari_canny.is_none(), "not requested");
/// ```
pub fn score_spec(
    mesh: &Mesh,
    spec: &GraspSpec,
    index: usize,
    s: &ScoreSettings,
) -> Result<GraspScore, GraspError> {
    score_spec_until(mesh, spec, index, s, &NEVER)
}

/// [`score_spec`] that stops once `stop` is raised: no further metric is started and the
/// Monte Carlo metrics stop drawing samples, so the result is then incomplete and to be
/// discarded (a caller raises `stop` at its deadline or when its client has gone).
///
/// # Errors
/// As [`score_spec`].
pub fn score_spec_until(
    mesh: &Mesh,
    spec: &GraspSpec,
    index: usize,
    s: &ScoreSettings,
    stop: &AtomicBool,
) -> Result<GraspScore, GraspError> {
    let grasp = spec.resolve(mesh, s.default_opening, &s.pad_gripper())?;
    let s = &s.for_grasp(index);
    Ok(score_grasp_until(
        mesh,
        &grasp,
        index,
        s,
        &s.pad_gripper(),
        stop,
    ))
}

/// Computes `s.metrics` for `grasp` on `mesh` (settings assumed validated), with the pads
/// of [`ScoreSettings::pad_gripper`].
pub fn score_grasp(mesh: &Mesh, grasp: &Grasp, index: usize, s: &ScoreSettings) -> GraspScore {
    score_grasp_by(mesh, grasp, index, s, &s.pad_gripper())
}

/// [`score_grasp`] with `gripper`'s pads closing the perturbed poses of robust force closure
/// (pose mode) and lift probability (the planner passes its own gripper; the collision
/// report still runs only when `s.gripper` is given).
pub fn score_grasp_by(
    mesh: &Mesh,
    grasp: &Grasp,
    index: usize,
    s: &ScoreSettings,
    gripper: &Gripper,
) -> GraspScore {
    score_grasp_until(mesh, grasp, index, s, gripper, &NEVER)
}

/// [`score_grasp_by`] that stops once `stop` is raised (see [`score_spec_until`]).
pub fn score_grasp_until(
    mesh: &Mesh,
    grasp: &Grasp,
    index: usize,
    s: &ScoreSettings,
    gripper: &Gripper,
    stop: &AtomicBool,
) -> GraspScore {
    let cone = s.friction_cone();
    let com = mesh.mass_properties().center_of_mass;
    let reference = match s.frame {
        Frame::CenterOfMass => com,
        Frame::Origin => Point3::origin(),
    };
    let mut timing = std::collections::BTreeMap::new();
    let mut out = GraspScore {
        index,
        contacts: grasp.contacts.map(|c| c.point.coords.into()),
        normals: grasp.contacts.map(|c| c.normal.into()),
        normals_from: grasp.normals_from,
        tip_pose: pose_to_matrix(&grasp.tip_pose),
        opening: grasp.opening,
        force_closure: None,
        force_closure_detail: None,
        gravity_resistance: None,
        gravity: None,
        ferrari_canny: None,
        ferrari_canny_exact: None,
        ferrari_canny_exact_detail: None,
        ferrari_canny_l1: None,
        ferrari_canny_l1_detail: None,
        wrench_volume: None,
        wrench_volume_detail: None,
        robust_force_closure: None,
        lift_probability: None,
        collision: None,
        warnings: grasp.warnings.clone(),
        timing_s: std::collections::BTreeMap::new(),
    };
    let t = Instant::now();
    let up = -Vector3::from(s.gravity_direction).normalize();
    let problem = ForceProblem::new(
        GraspMap::with_up(&grasp.contacts, cone.model, reference, &up),
        cone,
    );
    timing.insert("setup", t.elapsed().as_secs_f64());
    for m in &s.metrics {
        if stop.load(Ordering::Relaxed) {
            break;
        }
        let t = Instant::now();
        match m {
            Metric::ForceClosure => {
                let line = line_test(&grasp.contacts, s.mu);
                let general = force_closure(problem.map(), &cone);
                let failures = line
                    .failures
                    .iter()
                    .chain(general.failures.iter())
                    .map(|r| FailureOut {
                        message: r.message(),
                        reason: r.clone(),
                    })
                    .collect();
                out.force_closure = Some(line.in_closure);
                out.force_closure_detail = Some(ClosureOut {
                    line_test: line.in_closure,
                    general: general.in_closure,
                    failures,
                });
            }
            Metric::GravityResistance => {
                let point = match s.frame {
                    Frame::CenterOfMass => com,
                    Frame::Origin => Point3::origin(),
                };
                let gr = gravity_resistance(
                    &problem,
                    s.mass,
                    s.g,
                    &Vector3::from(s.gravity_direction),
                    &point,
                    s.grip_force_limit,
                );
                out.gravity_resistance = Some(gr.value);
                out.gravity = Some(gr);
            }
            Metric::FerrariCanny => {
                out.ferrari_canny =
                    Some(ferrari_canny_sampled_until(&problem, s.samples, s.seed, stop).value);
            }
            Metric::FerrariCannyExact => {
                let e = ferrari_canny_exact(&problem, s.exact_tolerance, EXACT_FC_BUDGET);
                out.ferrari_canny_exact = Some(e.value);
                out.ferrari_canny_exact_detail = Some(e);
            }
            Metric::FerrariCannyL1 => {
                let e = ferrari_canny_l1(problem.map(), &cone, s.torque_scaling);
                out.ferrari_canny_l1 = Some(e.value);
                out.ferrari_canny_l1_detail = Some(e);
            }
            Metric::WrenchVolume => {
                let v = wrench_volume(problem.map(), &cone, s.torque_scaling);
                out.wrench_volume = Some(v.value);
                out.wrench_volume_detail = Some(v);
            }
            Metric::RobustForceClosure => {
                out.robust_force_closure = Some(robust_force_closure_until(
                    mesh,
                    grasp,
                    gripper,
                    s.mu,
                    &s.robust_params(),
                    stop,
                ));
            }
            Metric::LiftProbability => {
                let checker = CollisionChecker::new(mesh, s.support_plane.resolve(mesh, &up));
                out.lift_probability = Some(lift_probability_until(
                    mesh,
                    &checker,
                    gripper,
                    &grasp.tip_pose,
                    grasp.opening,
                    &s.lift_params(mesh, gripper),
                    stop,
                ));
            }
        }
        timing.insert(m.name(), t.elapsed().as_secs_f64());
    }
    if let Some(gripper) = s.gripper.as_ref().filter(|_| !stop.load(Ordering::Relaxed)) {
        let t = Instant::now();
        let p = ApproachParams {
            d_theta: s.approach_d_theta,
            standoff: s.standoff,
            up,
            cone: None,
        };
        out.collision = Some(check_pose(
            mesh,
            gripper,
            grasp,
            &p,
            s.support_plane.resolve(mesh, &up),
        ));
        timing.insert("collision", t.elapsed().as_secs_f64());
    }
    out.timing_s = timing;
    out
}
