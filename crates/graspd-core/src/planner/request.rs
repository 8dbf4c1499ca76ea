//! The plan request and result types (defined once; the CLI and the service convert into
//! and out of them).

use super::robot::{RobotGrasp, RobotSettings, RobotSettingsError};
use super::sampler::{SampleStats, SamplerKind};
use crate::grasp::{pose_to_matrix, Grasp};
use crate::gripper::approach::{Approach, ApproachCone};
use crate::gripper::{Gripper, GripperError, SupportPlaneSpec};
use crate::score::{GraspScore, Metric, ScoreSettings, SettingsError};
use serde::{Deserialize, Serialize};

/// A plan request (SI units). `score` holds the metric parameters (friction, mass, samples,
/// seed of each metric) and the metrics reported for each planned grasp.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(default, deny_unknown_fields)]
#[cfg_attr(feature = "openapi", schema(default))]
pub struct PlanRequest {
    /// The gripper: a preset name, a preset with overrides, or a full custom gripper.
    #[cfg_attr(feature = "openapi", schema(schema_with = crate::schema::gripper_choice))]
    #[serde(deserialize_with = "crate::gripper::deserialize_gripper")]
    pub gripper: Gripper,
    /// Candidate sampler.
    pub sampler: SamplerKind,
    /// Candidates to sample and score.
    pub candidates: usize,
    /// Sampler draws allowed per wanted candidate.
    pub attempts_per_candidate: usize,
    /// Metric ranking the candidates (default lift probability: the probability that the
    /// pads close on and lift the object under pose noise and a shake).
    pub metric: Metric,
    /// Adaptive Monte Carlo for the probability metrics, lift probability and robust force
    /// closure (stop sampling candidates clearly out of
    /// the top; the returned grasps' metrics always use the full sample count).
    pub adaptive: bool,
    /// Minimum oriented score (higher is better; gravity resistance is negated).
    pub min_score: Option<f64>,
    /// Grasps to return.
    pub top: usize,
    /// Seed.
    pub seed: u64,
    /// Approach ring step (rad).
    pub d_theta: f64,
    /// Straight approach path checked behind each pose (m).
    pub standoff: f64,
    /// Optional cone of allowed approach directions.
    pub approach_cone: Option<ApproachCone>,
    /// Support plane.
    pub support_plane: SupportPlaneSpec,
    /// Non-maximum suppression: grasp centres closer than this are one grasp (m)...
    pub nms_distance: f64,
    /// ... when their closing axes are also within this angle (rad).
    pub nms_angle: f64,
    /// Metric settings, and the metrics reported per grasp. Fields left out keep the
    /// planner's defaults: in particular the metrics default to `PLAN_METRICS`, not to
    /// every metric as in a score request.
    #[serde(deserialize_with = "deserialize_plan_score")]
    pub score: ScoreSettings,
    /// Also return grasps whose pad contacts fail the force-closure or gravity check (each
    /// flagged in [`PlannedGrasp::failed_checks`]); by default they are not returned.
    pub include_failing: bool,
    /// Robot output: the frame names, the approach's and the retreat's distances.
    pub robot: RobotSettings,
}

/// The metrics reported for each planned grasp unless `score.metrics` names others.
pub const PLAN_METRICS: [Metric; 5] = [
    Metric::ForceClosure,
    Metric::GravityResistance,
    Metric::FerrariCanny,
    Metric::RobustForceClosure,
    Metric::LiftProbability,
];

/// `deserialize_with` for [`PlanRequest::score`]: a partial [`ScoreSettings`] whose missing
/// `metrics` are [`PLAN_METRICS`] (the same merge as the gRPC conversion's).
fn deserialize_plan_score<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> Result<ScoreSettings, D::Error> {
    let mut v = serde_json::Value::deserialize(d)?;
    if let Some(obj) = v.as_object_mut() {
        obj.entry("metrics")
            .or_insert_with(|| serde_json::json!(PLAN_METRICS));
    }
    ScoreSettings::deserialize(v).map_err(serde::de::Error::custom)
}

/// Largest allowed candidate count.
pub const MAX_CANDIDATES: usize = 100_000;
/// Smallest allowed approach step (rad).
pub const MIN_D_THETA: f64 = 1e-4;

impl Default for PlanRequest {
    /// The report's planner (Sawyer gripper, 1000 candidates, d_theta = 0.001 rad, top 5) with
    /// antipodal sampling, ranked by lift probability (the report ranks by robust force
    /// closure, N = 1000, sigma 5 mm: `metric: robust_force_closure`).
    fn default() -> Self {
        Self {
            gripper: Gripper::preset("sawyer").expect("sawyer preset"),
            sampler: SamplerKind::Antipodal,
            candidates: 1000,
            attempts_per_candidate: 200,
            metric: Metric::LiftProbability,
            adaptive: true,
            min_score: None,
            top: 5,
            seed: 0,
            d_theta: 0.001,
            standoff: 0.05,
            approach_cone: None,
            support_plane: SupportPlaneSpec::Auto,
            nms_distance: 0.01,
            nms_angle: 20f64.to_radians(),
            score: ScoreSettings {
                metrics: PLAN_METRICS.to_vec(),
                ..ScoreSettings::default()
            },
            include_failing: false,
            robot: RobotSettings::default(),
        }
    }
}

/// Why a plan request is unusable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// A plan parameter is out of range.
    #[error("{field}: {message}")]
    Invalid {
        /// Parameter name.
        field: &'static str,
        /// What is wrong.
        message: String,
    },
    /// The gripper is invalid.
    #[error("gripper: {0}")]
    Gripper(#[from] GripperError),
    /// The metric settings are invalid.
    #[error("score settings: {0}")]
    Settings(#[from] SettingsError),
    /// The robot-output settings are invalid.
    #[error("{0}")]
    Robot(#[from] RobotSettingsError),
}

impl PlanRequest {
    /// Checks every parameter.
    pub fn validate(&self) -> Result<(), PlanError> {
        self.gripper.validate()?;
        self.score.validate()?;
        self.robot.validate(&self.gripper)?;
        if let Some(m) = self.robot.min_approach_distance {
            if m > self.standoff {
                return Err(RobotSettingsError {
                    field: "min_approach_distance",
                    message: format!(
                        "must be at most the standoff ({} m), the approach the planner checks",
                        crate::number::Short(self.standoff)
                    ),
                }
                .into());
            }
        }
        let bad = |field, message: String| Err(PlanError::Invalid { field, message });
        if self.candidates == 0 || self.candidates > MAX_CANDIDATES {
            return bad(
                "candidates",
                format!(
                    "must be between 1 and {MAX_CANDIDATES}, got {}",
                    self.candidates
                ),
            );
        }
        if self.top == 0 || self.top > MAX_CANDIDATES {
            return bad(
                "top",
                format!(
                    "must be between 1 and {MAX_CANDIDATES} (the most candidates), got {}",
                    self.top
                ),
            );
        }
        if self.score.support_plane != SupportPlaneSpec::Auto {
            return bad(
                "score.support_plane",
                "a plan takes its support plane from its own support_plane field".into(),
            );
        }
        if !(self.d_theta.is_finite() && self.d_theta >= MIN_D_THETA && self.d_theta <= 0.5) {
            return bad(
                "d_theta",
                format!(
                    "must be between {MIN_D_THETA} and 0.5 rad, got {}",
                    crate::number::Short(self.d_theta)
                ),
            );
        }
        if !(self.standoff.is_finite() && self.standoff >= 0.0 && self.standoff <= 1.0) {
            return bad(
                "standoff",
                format!(
                    "must be between 0 and 1 m, got {}",
                    crate::number::Short(self.standoff)
                ),
            );
        }
        if !(self.nms_distance.is_finite()
            && self.nms_distance >= 0.0
            && self.nms_angle.is_finite()
            && self.nms_angle >= 0.0)
        {
            return bad(
                "nms_distance",
                "NMS distance and angle must be finite and >= 0".into(),
            );
        }
        if self.attempts_per_candidate == 0 || self.attempts_per_candidate > 100_000 {
            return bad(
                "attempts_per_candidate",
                format!(
                    "must be between 1 and 100000, got {}",
                    self.attempts_per_candidate
                ),
            );
        }
        if let Some(c) = &self.approach_cone {
            let d = nalgebra::Vector3::from(c.direction);
            if !d.iter().all(|v| v.is_finite())
                || d.norm() < 1e-12
                || !(c.max_angle.is_finite() && c.max_angle > 0.0)
            {
                return bad(
                    "approach_cone",
                    "needs a non-zero direction and a positive max_angle (rad)".into(),
                );
            }
        }
        if let SupportPlaneSpec::Custom { point, normal } = &self.support_plane {
            let n = nalgebra::Vector3::from(*normal);
            if !point.iter().chain(normal.iter()).all(|v| v.is_finite()) || n.norm() < 1e-12 {
                return bad(
                    "support_plane",
                    "needs a finite point and a non-zero normal".into(),
                );
            }
        }
        if let Some(m) = self.min_score {
            if m.is_nan() {
                return bad("min_score", "is NaN".into());
            }
        }
        Ok(())
    }
}

/// Planner phases reported in progress events.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum PlanPhase {
    /// Candidates sampled: `done` candidates of the `total` requested.
    Sampled,
    /// Candidates scored with the ranking metric: with adaptive Monte Carlo, `done` samples
    /// drawn of `total` = candidates x samples (the hopeless stop early, so a phase may end
    /// below `total`); otherwise `done` candidates of `total`.
    Scored,
    /// Approach searches: `done` candidates searched of `total` ranked candidates (the search
    /// stops once `top` grasps are found, usually far below `total`).
    ApproachSearched,
}

/// What the planner reports while it works.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "event", rename_all = "snake_case")]
pub enum PlanEvent {
    /// Progress of a phase (`done <= total`; the units are the phase's, see [`PlanPhase`]).
    Progress {
        /// Phase.
        phase: PlanPhase,
        /// Items done.
        done: usize,
        /// Items planned for the phase.
        total: usize,
    },
    /// A final grasp, in rank order, once the search has fixed the order of final scores.
    Grasp(Box<PlannedGrasp>),
}

/// Why a plan came back empty.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum EmptyReason {
    /// No contact pair fits the gripper's opening range.
    NoCandidatesInReach,
    /// No candidate is in force closure (or meets `min_score`).
    NoneInForceClosure,
    /// Every approach of every good candidate collides.
    AllApproachesCollide,
    /// Some good candidates have collision-free approaches, but none of their pads, closed
    /// there, touch the object and pass force closure and the gravity check.
    PadChecksFail,
    /// The plan was cancelled.
    Cancelled,
}

impl EmptyReason {
    /// A sentence.
    pub fn message(self) -> &'static str {
        match self {
            Self::NoCandidatesInReach => "no pair of surface points fits the gripper's opening range",
            Self::NoneInForceClosure => "no candidate grasp is in force closure (or meets min_score)",
            Self::AllApproachesCollide => "every approach direction of every good candidate collides with the object or the support plane",
            Self::PadChecksFail => "no candidate's pads, closed at a collision-free approach, touch the object and pass force closure and the gravity check",
            Self::Cancelled => "the plan was cancelled",
        }
    }
}

/// Counts and timings of a plan.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct PlanStats {
    /// Sampler counts.
    pub sampled: SampleStats,
    /// Candidates scored.
    pub scored: usize,
    /// Monte Carlo samples spent scoring (adaptive robust force closure).
    pub samples_used: usize,
    /// Candidates whose partial adaptive score was completed to the full sample count before
    /// their approach search.
    pub completed: usize,
    /// Candidates in force closure by the two-contact line test (unperturbed).
    pub in_force_closure: usize,
    /// Candidates whose approach ring was searched.
    pub approach_searched: usize,
    /// Candidates skipped as duplicates of a better grasp.
    pub suppressed: usize,
    /// Searched candidates with no valid approach.
    pub all_approaches_collide: usize,
    /// Searched candidates whose pads, closed at the chosen approach, touch nothing (or
    /// start inside the object).
    pub pads_missed: usize,
    /// Searched candidates not returned because their pad contacts fail force closure or the
    /// gravity check (or score nothing by the ranking metric) at the chosen pose.
    pub failed_checks: usize,
    /// Seconds sampling.
    pub sample_s: f64,
    /// Seconds scoring.
    pub score_s: f64,
    /// Seconds searching approaches.
    pub approach_s: f64,
    /// Seconds in all.
    pub total_s: f64,
}

/// One planned grasp.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct PlannedGrasp {
    /// Rank (1 = best).
    pub rank: usize,
    /// Index of the candidate it came from.
    pub candidate: usize,
    /// The ranking metric's value (higher is better; gravity resistance negated).
    pub score: f64,
    /// Contacts (m).
    pub contacts: [[f64; 3]; 2],
    /// Outward normals.
    pub normals: [[f64; 3]; 2],
    /// Distance between the contacts (m).
    pub contact_distance: f64,
    /// Pre-grasp opening (m).
    pub opening: f64,
    /// Tip pose, 4x4 row-major (origin at the grasp centre, y the closing axis, z the approach).
    pub tip_pose: [[f64; 4]; 4],
    /// Tip position (m).
    pub position: [f64; 3],
    /// Tip orientation as a quaternion (x, y, z, w).
    pub quaternion: [f64; 4],
    /// Approach direction (unit, object frame).
    pub approach_direction: [f64; 3],
    /// Ring angle of the approach (rad; 0 = most downward).
    pub approach_angle: f64,
    /// Width of the collision-free run of approach angles around it (rad).
    pub clearance_margin: f64,
    /// Fraction of the checked approach directions that were collision-free.
    pub valid_fraction: f64,
    /// Every requested metric for this grasp, on its pad contacts.
    pub metrics: GraspScore,
    /// Where each finger's inner face stopped when the pads closed at the pose: its tip-frame
    /// y (m; finger 0 on the -y side, finger 1 on +y). Their difference is the closed width.
    pub pad_faces: [f64; 2],
    /// The closed gripper at the pose, as the planner checked it against the mesh: the two
    /// fingers with their inner faces at `pad_faces` and the palm, boxes of the tip frame
    /// ([`Gripper::closed_boxes`](crate::gripper::Gripper::closed_boxes)).
    pub gripper_boxes: Vec<crate::gripper::PartBox>,
    /// The checks its pad contacts fail (empty unless the request has `include_failing`).
    pub failed_checks: Vec<PlanCheck>,
    /// What a robot needs to execute it: the hand pose, the pre-grasp pose and approach,
    /// the retreat, the finger joints and the grip force, in the mesh's frame.
    pub robot: RobotGrasp,
}

/// A check a planned grasp's pad contacts must pass to be returned.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum PlanCheck {
    /// Force closure (the two-contact line test and the general test).
    ForceClosure,
    /// Gravity: squeezed with the grip force, the pads hold the object against gravity by
    /// the two-pad hold model of lift probability (without the shake).
    Gravity,
}

impl PlanCheck {
    /// The name in JSON and the proto.
    pub fn name(self) -> &'static str {
        match self {
            Self::ForceClosure => "force_closure",
            Self::Gravity => "gravity",
        }
    }
}

impl PlannedGrasp {
    /// Assembles a planned grasp.
    pub fn new(
        rank: usize,
        candidate: usize,
        score: f64,
        g: &Grasp,
        a: Approach,
        metrics: GraspScore,
        robot: RobotGrasp,
    ) -> Self {
        let q = g.tip_pose.rotation;
        let t = g.tip_pose.translation.vector;
        let z = g.tip_pose.rotation * nalgebra::Vector3::z();
        Self {
            rank,
            candidate,
            score,
            contacts: g.contacts.map(|c| c.point.coords.into()),
            normals: g.contacts.map(|c| c.normal.into()),
            contact_distance: (g.contacts[1].point - g.contacts[0].point).norm(),
            opening: g.opening,
            tip_pose: pose_to_matrix(&g.tip_pose),
            position: t.into(),
            quaternion: [q.i, q.j, q.k, q.w],
            approach_direction: z.into(),
            approach_angle: a.theta,
            clearance_margin: a.clearance,
            valid_fraction: a.valid_fraction,
            metrics,
            pad_faces: [-0.5 * g.opening, 0.5 * g.opening],
            gripper_boxes: Vec::new(),
            failed_checks: Vec::new(),
            robot,
        }
    }
}

/// The plan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlanResult {
    /// Ranked grasps, best first (at most `top`).
    pub grasps: Vec<PlannedGrasp>,
    /// Why there are none, when there are none.
    pub reason: Option<EmptyReason>,
    /// The reason as a sentence, when there is one; for an object far outside the gripper's
    /// opening range it says so, with the sizes.
    pub message: Option<String>,
    /// The metric that ranked the grasps.
    pub metric: Metric,
    /// The frame of every pose and direction in the grasps: the mesh's
    /// ([`RobotSettings::frame_id`]).
    pub frame_id: String,
    /// What the caller should know about the plan: the mesh's units warning, when its size
    /// suggests the file was read in the wrong units.
    pub warnings: Vec<String>,
    /// The gripper used (so a client can rebuild its geometry).
    pub gripper: Gripper,
    /// The support plane the gripper was checked against, resolved for this mesh: `none`, or
    /// `custom` with its point (m) and upward normal (for `auto`, the plane under the mesh's
    /// lowest point along gravity).
    pub support_plane: SupportPlaneSpec,
    /// Counts and timings.
    pub stats: PlanStats,
    /// Whether the plan was cancelled before it finished.
    pub cancelled: bool,
}

/// How far the object's size is outside the gripper's opening range (m), when it is far
/// outside it: narrowest extent of the bounding box over twice the largest opening, or widest
/// extent under half the smallest opening (> 0).
pub(crate) fn size_note(extents: [f64; 3], gripper: &Gripper) -> Option<String> {
    let narrowest = extents.iter().copied().fold(f64::INFINITY, f64::min);
    let widest = extents.iter().copied().fold(0.0, f64::max);
    let short = |x: f64| crate::number::Short(x).to_string();
    if narrowest > 2.0 * gripper.max_opening {
        Some(format!(
            "the object is {} m across at its narrowest, more than twice the gripper's largest opening ({} m)",
            short(narrowest),
            short(gripper.max_opening)
        ))
    } else if gripper.min_opening > 0.0 && widest < gripper.min_opening / 2.0 {
        Some(format!(
            "the object is at most {} m across, less than half the gripper's smallest opening ({} m)",
            short(widest),
            short(gripper.min_opening)
        ))
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_partial_score_keeps_the_planner_metrics() {
        let r: PlanRequest = serde_json::from_str(r#"{"score": {"samples": 100}}"#).unwrap();
        assert_eq!(r.score.samples, 100);
        assert_eq!(r.score.metrics, PLAN_METRICS.to_vec());
        assert_eq!(r.score.mu, PlanRequest::default().score.mu);
        let r: PlanRequest =
            serde_json::from_str(r#"{"score": {"metrics": ["force_closure"]}}"#).unwrap();
        assert_eq!(r.score.metrics, vec![Metric::ForceClosure]);
        let e = serde_json::from_str::<PlanRequest>(r#"{"score": {"muu": 1}}"#).unwrap_err();
        assert!(e.to_string().contains("muu"), "{e}");
    }
}
