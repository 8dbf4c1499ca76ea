//! Robot-ready output of a planned grasp: the hand pose, the pre-grasp pose with its
//! approach, the retreat, the finger joint positions and the grip force, in the fields a
//! MoveIt pick needs (`moveit_msgs/Grasp`; see the README's "From a grasp to a robot").
//!
//! Everything is in the mesh's frame, named by [`RobotSettings::frame_id`] (m, unit
//! quaternions x, y, z, w, N).

use crate::gripper::{Gripper, Hand, MAX_GRIPPER_LENGTH};
use nalgebra::{Isometry3, Translation3, Vector3};
use serde::{Deserialize, Serialize};

/// The longest frame or joint name accepted (bytes).
pub const MAX_NAME_LEN: usize = 256;

/// The frame name used when a request names none and no mesh id is known (the command
/// line's `plan` on a file).
pub const DEFAULT_FRAME_ID: &str = "mesh";

/// The default retreat after the grasp (m): 0.1 m against gravity.
pub const DEFAULT_RETREAT_DISTANCE: f64 = 0.1;

/// Robot-output settings of a plan request. Every field is optional.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(default, deny_unknown_fields)]
pub struct RobotSettings {
    /// The name of the mesh's frame, stamped on every pose and direction (default: the mesh
    /// id over the service; `mesh` on the command line unless `--frame-id` is given).
    pub frame_id: Option<String>,
    /// The hand's mounting frame name (default the preset's: `panda_hand`,
    /// `robotiq_arg2f_base_link`, else `<gripper name>_hand`).
    pub hand_frame: Option<String>,
    /// The finger joint names (default the preset's; as many as the hand has joints).
    pub finger_joint_names: Option<Vec<String>>,
    /// The shortest approach MoveIt may accept (m; default half the desired one, the
    /// plan's `standoff`; at most `standoff`).
    pub min_approach_distance: Option<f64>,
    /// The retreat direction, object frame (default against gravity: −`gravity_direction`).
    pub retreat_direction: Option<[f64; 3]>,
    /// The retreat's desired distance (m; default 0.1).
    pub retreat_distance: Option<f64>,
    /// The shortest retreat MoveIt may accept (m; default half the desired one).
    pub min_retreat_distance: Option<f64>,
}

/// Why robot settings are unusable: the field and what is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("robot.{field}: {message}")]
pub struct RobotSettingsError {
    /// The field (under `robot.`).
    pub field: &'static str,
    /// What is wrong.
    pub message: String,
}

fn check_name(field: &'static str, name: &str) -> Result<(), RobotSettingsError> {
    if name.trim().is_empty() || name.len() > MAX_NAME_LEN || name.chars().any(char::is_control) {
        return Err(RobotSettingsError {
            field,
            message: format!(
                "must be a non-empty name of at most {MAX_NAME_LEN} bytes without control characters"
            ),
        });
    }
    Ok(())
}

fn check_distance(field: &'static str, v: Option<f64>) -> Result<(), RobotSettingsError> {
    match v {
        Some(d) if !(d.is_finite() && (0.0..=MAX_GRIPPER_LENGTH).contains(&d)) => {
            Err(RobotSettingsError {
                field,
                message: format!(
                    "must be between 0 and {MAX_GRIPPER_LENGTH} m, got {}",
                    crate::number::Short(d)
                ),
            })
        }
        _ => Ok(()),
    }
}

impl RobotSettings {
    /// The frame the output is in: `frame_id`, else [`DEFAULT_FRAME_ID`].
    pub fn frame(&self) -> &str {
        self.frame_id.as_deref().unwrap_or(DEFAULT_FRAME_ID)
    }

    /// Checks every field against `gripper` (whose hand fixes the number of joint names).
    ///
    /// # Errors
    /// [`RobotSettingsError`] naming the first bad field.
    pub fn validate(&self, gripper: &Gripper) -> Result<(), RobotSettingsError> {
        if let Some(f) = &self.frame_id {
            check_name("frame_id", f)?;
        }
        if let Some(f) = &self.hand_frame {
            check_name("hand_frame", f)?;
        }
        if let Some(names) = &self.finger_joint_names {
            let want = Hand::of(gripper).joint_names.len();
            if names.len() != want {
                return Err(RobotSettingsError {
                    field: "finger_joint_names",
                    message: format!(
                        "the {} hand has {want} finger joint(s), got {} name(s)",
                        gripper.name,
                        names.len()
                    ),
                });
            }
            for n in names {
                check_name("finger_joint_names", n)?;
            }
        }
        check_distance("min_approach_distance", self.min_approach_distance)?;
        check_distance("retreat_distance", self.retreat_distance)?;
        check_distance("min_retreat_distance", self.min_retreat_distance)?;
        if let (Some(min), Some(d)) = (self.min_retreat_distance, self.retreat_distance) {
            if min > d {
                return Err(RobotSettingsError {
                    field: "min_retreat_distance",
                    message: format!(
                        "must be at most retreat_distance ({} m)",
                        crate::number::Short(d)
                    ),
                });
            }
        }
        if let Some(d) = self.retreat_direction {
            let v = Vector3::from(d);
            if !(v.iter().all(|x| x.is_finite()) && v.norm() > 1e-12) {
                return Err(RobotSettingsError {
                    field: "retreat_direction",
                    message: "must be a finite, non-zero vector".into(),
                });
            }
        }
        Ok(())
    }
}

/// A pose: position (m) and orientation as a unit quaternion (x, y, z, w) — the fields of
/// `geometry_msgs/Pose`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct RobotPose {
    /// Position (m).
    pub position: [f64; 3],
    /// Orientation (x, y, z, w).
    pub orientation: [f64; 4],
}

impl From<&Isometry3<f64>> for RobotPose {
    fn from(p: &Isometry3<f64>) -> Self {
        let q = p.rotation;
        Self {
            position: p.translation.vector.into(),
            orientation: [q.i, q.j, q.k, q.w],
        }
    }
}

/// A straight motion of the hand: `moveit_msgs/GripperTranslation`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct HandMotion {
    /// Unit direction of the motion (object frame).
    pub direction: [f64; 3],
    /// The distance to move (m).
    pub desired_distance: f64,
    /// The shortest distance that still counts as done (m).
    pub min_distance: f64,
}

/// Finger joint positions: the points of a `trajectory_msgs/JointTrajectory` posture.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct FingerPosture {
    /// Joint names.
    pub joint_names: Vec<String>,
    /// Positions (m for prismatic joints, rad for revolute ones).
    pub positions: Vec<f64>,
}

/// What a robot needs to execute a planned grasp (all in `frame_id`, the mesh's frame).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct RobotGrasp {
    /// The frame every pose and direction here is in: the mesh's.
    pub frame_id: String,
    /// The hand's mounting frame, whose pose `hand_pose` is.
    pub hand_frame: String,
    /// The hand frame at the grasp: the tip pose moved back along its approach (z) by the
    /// hand's TCP offset at the closed width ([`Hand::tcp_offset`]), and along its closing
    /// axis (y) to the midpoint of the closed pads' faces (the fingers close symmetrically
    /// about the hand).
    pub hand_pose: RobotPose,
    /// The hand frame before the approach: `hand_pose` moved back along the approach by
    /// `approach.desired_distance`, fingers open at the pre-grasp opening.
    pub pre_grasp_pose: RobotPose,
    /// From the pre-grasp pose to the grasp: along the tip frame's z, `desired_distance` the
    /// plan's `standoff` (the straight path the planner checked free of collisions, fingers
    /// open: any start along it is free).
    pub approach: HandMotion,
    /// After closing: away from the support (default against gravity).
    pub retreat: HandMotion,
    /// Finger joints at the pre-grasp opening.
    pub pre_grasp_posture: FingerPosture,
    /// Finger joints at the closed width (the pads' touch): command it with `grip_force`.
    pub grasp_posture: FingerPosture,
    /// The grip force the metrics assumed (N): the gripper's `max_grip_force`, else the
    /// settings' `grip_force_limit`, else 40 N.
    pub grip_force: f64,
}

/// The robot output of a grasp at tip pose `tip` with pre-grasp opening `opening` (m) whose
/// pads closed with their inner faces at tip-frame y = `faces` (m; finger 0 first),
/// approached over `standoff` m, with gravity along `gravity`, squeezed with `grip_force` N.
#[allow(clippy::too_many_arguments)]
pub fn robot_grasp(
    settings: &RobotSettings,
    gripper: &Gripper,
    tip: &Isometry3<f64>,
    opening: f64,
    faces: [f64; 2],
    standoff: f64,
    gravity: &Vector3<f64>,
    grip_force: f64,
) -> RobotGrasp {
    let hand = Hand::of(gripper);
    // The fingers close symmetrically about the hand's centre: at the faces' midpoint.
    let centre = 0.5 * (faces[0] + faces[1]);
    let closed = faces[1] - faces[0];
    let at_grasp = tip * Translation3::new(0.0, centre, -hand.tcp_offset(gripper, closed));
    let approach = tip.rotation * Vector3::z();
    let pre = Translation3::from(-approach * standoff) * at_grasp;
    let retreat = settings
        .retreat_direction
        .map(|d| Vector3::from(d).normalize())
        .unwrap_or_else(|| -gravity.normalize());
    let retreat_distance = settings
        .retreat_distance
        .unwrap_or(DEFAULT_RETREAT_DISTANCE);
    let names = settings
        .finger_joint_names
        .clone()
        .unwrap_or_else(|| hand.joint_names.clone());
    // Directions without negative zeros.
    let unit = |v: Vector3<f64>| -> [f64; 3] { (v + Vector3::zeros()).into() };
    let posture = |width: f64| FingerPosture {
        joint_names: names.clone(),
        positions: hand.joint_positions(width),
    };
    RobotGrasp {
        frame_id: settings.frame().to_string(),
        hand_frame: settings.hand_frame.clone().unwrap_or(hand.frame.clone()),
        hand_pose: (&at_grasp).into(),
        pre_grasp_pose: (&pre).into(),
        approach: HandMotion {
            direction: unit(approach),
            desired_distance: standoff,
            min_distance: settings
                .min_approach_distance
                .unwrap_or(0.5 * standoff)
                .min(standoff),
        },
        retreat: HandMotion {
            direction: unit(retreat),
            desired_distance: retreat_distance,
            min_distance: settings
                .min_retreat_distance
                .unwrap_or(0.5 * retreat_distance)
                .min(retreat_distance),
        },
        pre_grasp_posture: posture(opening),
        grasp_posture: posture(closed),
        grip_force,
    }
}
