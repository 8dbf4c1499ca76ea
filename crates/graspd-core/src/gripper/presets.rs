//! Built-in grippers: [`Gripper::preset`].
//!
//! Every number is either from a public source named next to it or marked as an estimate.

use super::error::GripperError;
use super::spec::{Gripper, DEFAULT_PREGRASP_CLEARANCE};

impl Gripper {
    /// Names accepted by [`Gripper::preset`].
    pub const PRESETS: &'static [&'static str] = &["sawyer", "robotiq-2f85", "franka-hand"];

    /// A built-in gripper by name (case-insensitive; `_` may stand for `-`):
    ///
    /// * `sawyer` — the course gripper of the reference report (Rethink Sawyer with its
    ///   electric parallel gripper). From the report's course constants
    ///   (`../shared/reference/grasps.json`, `course_constants`): opening 0.03–0.075 m
    ///   (`min_gripper_dist`, `max_gripper_dist`) and finger length 0.105 m
    ///   (`gripper_length`). The report gives no other size, so the rest are estimates:
    ///   fingers 0.02 m wide (x) × 0.01 m thick (y), a plain plate finger; palm 0.10 m (y) ×
    ///   0.05 m (x) × 0.04 m (z), just wider than the fingers at full opening
    ///   (0.075 + 2 × 0.01 = 0.095 m); contact 0.002 m behind the fingertip: the reference
    ///   data's `tip_pose` is the pose of the gripper *tip*, and its contacts lie at the
    ///   tips; grip force 35 N, a typical small electric parallel gripper and
    ///   under the 40 N `grip_force_limit` that `score` assumes by default.
    /// * `robotiq-2f85` — Robotiq 2F-85 (parallel fingertip grip). Data sheet: stroke
    ///   0–85 mm, grip force 20–235 N (max 235 N). Finger pad 22 mm wide (the pad box of
    ///   22 × 6.35 × 37.5 mm in Robotiq's ROS description `robotiq_arg2f_85`), so
    ///   `finger_width` 0.022 m and the contact at the pad centre, 0.019 m behind the tip.
    ///   Estimates: finger 0.02 m thick (pad plus distal phalanx), 0.06 m from the tip to
    ///   the housing; housing 0.15 m (y) × 0.075 m (x, the coupling's diameter) × 0.09 m (z).
    /// * `franka-hand` — Franka Emika Hand. Data sheet: stroke 0–80 mm (2 × 40 mm; the URDF
    ///   finger joints go 0–0.04 m), continuous grip force 70 N (140 N peak). From
    ///   `franka_description`: the fingers are mounted 0.0584 m in front of the hand frame
    ///   and the TCP is 0.1034 m in front of it. Estimates: fingers 0.054 m long (so the
    ///   fingertip is at ~0.112 m and the contact 0.009 m behind it, at the TCP), 0.02 m wide
    ///   × 0.02 m thick; hand body 0.20 m (y) × 0.07 m (x) × 0.0584 m (z).
    ///
    /// All presets use the default `pregrasp_clearance` of 0.005 m.
    ///
    /// # Errors
    /// [`GripperError::UnknownPreset`] listing the known names.
    pub fn preset(name: &str) -> Result<Gripper, GripperError> {
        let key = name.trim().to_ascii_lowercase().replace('_', "-");
        let g = match key.as_str() {
            "sawyer" => Gripper {
                name: "sawyer".into(),
                min_opening: 0.03,
                max_opening: 0.075,
                finger_length: 0.105,
                finger_width: 0.02,
                finger_thickness: 0.01,
                palm_width: 0.10,
                palm_thickness: 0.05,
                palm_depth: 0.04,
                contact_depth: 0.002,
                pregrasp_clearance: DEFAULT_PREGRASP_CLEARANCE,
                max_grip_force: Some(35.0),
            },
            "robotiq-2f85" | "robotiq-2f-85" => Gripper {
                name: "robotiq-2f85".into(),
                min_opening: 0.0,
                max_opening: 0.085,
                finger_length: 0.06,
                finger_width: 0.022,
                finger_thickness: 0.02,
                palm_width: 0.15,
                palm_thickness: 0.075,
                palm_depth: 0.09,
                contact_depth: 0.019,
                pregrasp_clearance: DEFAULT_PREGRASP_CLEARANCE,
                max_grip_force: Some(235.0),
            },
            "franka-hand" | "franka" | "panda-hand" => Gripper {
                name: "franka-hand".into(),
                min_opening: 0.0,
                max_opening: 0.08,
                finger_length: 0.054,
                finger_width: 0.02,
                finger_thickness: 0.02,
                palm_width: 0.20,
                palm_thickness: 0.07,
                palm_depth: 0.0584,
                contact_depth: 0.009,
                pregrasp_clearance: DEFAULT_PREGRASP_CLEARANCE,
                max_grip_force: Some(70.0),
            },
            _ => {
                return Err(GripperError::UnknownPreset {
                    name: name.to_string(),
                    known: Gripper::PRESETS.join(", "),
                })
            }
        };
        Ok(g)
    }
}
