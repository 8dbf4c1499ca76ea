//! [`Hand`]: how a gripper mounts on a robot: the name and place of its mounting frame, and
//! its finger joints as functions of the opening.
//!
//! Every frame here has the tip frame's axes (y the closing axis, z the approach): both
//! described hands (`panda_hand`, `robotiq_arg2f_base_link`) have their fingers moving along
//! y and pointing along +z in their URDFs, so the hand pose is the tip pose moved back along
//! its own z by the [tool-centre-point offset](Hand::tcp_offset).

use super::spec::Gripper;
use serde::Serialize;

/// How the finger joints follow the opening.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum FingerLinkage {
    /// Two prismatic joints, each moving one finger's inner face by half the opening from
    /// the centre (joint = opening / 2, m): the Franka Hand's `panda_finger_joint1/2`
    /// (limits 0-0.04 m in `franka_description`), and the generic hand.
    Prismatic,
    /// The Robotiq 2F-85's parallel four-bar linkage, driven by one revolute `finger_joint`
    /// (rad, 0 = open to 0.8 = closed; the other knuckles mimic it). From the kinematics of
    /// Robotiq's ROS description (`robotiq_arg2f_85_model_macro.xacro`, ros-industrial/robotiq):
    /// outer knuckle pivot at (y, z) = (0.0306011, 0.054904) m from the base link, the inner
    /// finger 0.0376 m out and 0.043 m up from it at θ = 0 (0.0315 + 0.0061, −0.0041 + 0.0471),
    /// the pad centre (−0.0220203, 0.03242) m from the inner finger, which stays parallel,
    /// and the pad's inner face 0.003175 m (half its 6.35 mm thickness) further in. So the
    /// inner face is `d(θ) = 0.0054058 + 0.0376 cos θ − 0.043 sin θ` from the centre
    /// (opening `2 d(θ)`: 0.0860 m at θ = 0, 0.0015 m at θ = 0.8) and the pad centre
    /// `z(θ) = 0.087324 + 0.0376 sin θ + 0.043 cos θ` in front of the base link: the pads
    /// advance 14 mm along the approach as they close.
    Robotiq2F85,
}

/// The 2F-85 linkage constants (m), see [`FingerLinkage::Robotiq2F85`].
mod robotiq {
    /// Inner face at θ = 0 minus the lever terms: 0.0306011 − 0.0220203446692936 − 0.003175.
    pub const FACE: f64 = 0.0306011 - 0.022_020_344_669_293_6 - 0.003175;
    /// Pad centre height minus the lever terms: 0.054904 + 0.03242.
    pub const HEIGHT: f64 = 0.054904 + 0.03242;
    /// The lever from the outer knuckle pivot to the inner finger joint, across (y) and up (z).
    pub const ACROSS: f64 = 0.0376;
    pub const UP: f64 = 0.043;
    /// `finger_joint` limits (rad).
    pub const OPEN: f64 = 0.0;
    pub const CLOSED: f64 = 0.8;
}

/// A gripper's hand: the robot-side frame it mounts by and its finger joints.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct Hand {
    /// The mounting frame's usual name (`panda_hand`, `robotiq_arg2f_base_link`; for other
    /// grippers `<name>_hand`, graspd's own frame at the palm's front face).
    pub frame: String,
    /// The finger joints' names, in the order of [`Hand::joint_positions`].
    pub joint_names: Vec<String>,
    /// How the joints follow the opening.
    pub linkage: FingerLinkage,
    /// For prismatic fingers: the hand frame's distance behind the finger bases (the palm's
    /// front face) along the approach (m). The Franka Hand's fingers are mounted 0.0584 m in
    /// front of `panda_hand` (`franka_description`); the generic hand's frame is at the palm
    /// face (0).
    pub mount_depth: f64,
}

impl Hand {
    /// The hand of `gripper`: by its preset name (`franka-hand`: `panda_hand` with
    /// `panda_finger_joint1/2`; `robotiq-2f85`: `robotiq_arg2f_base_link` with `finger_joint`),
    /// otherwise the generic hand `<name>_hand` at the palm face with prismatic
    /// `<name>_finger_joint1/2`. A preset with overrides keeps its hand: the fingers'
    /// overridden sizes move the TCP (prismatic hands) but not the mounting frame.
    pub fn of(gripper: &Gripper) -> Hand {
        match gripper.name.as_str() {
            "franka-hand" => Hand {
                frame: "panda_hand".into(),
                joint_names: vec!["panda_finger_joint1".into(), "panda_finger_joint2".into()],
                linkage: FingerLinkage::Prismatic,
                mount_depth: 0.0584,
            },
            "robotiq-2f85" => Hand {
                frame: "robotiq_arg2f_base_link".into(),
                joint_names: vec!["finger_joint".into()],
                linkage: FingerLinkage::Robotiq2F85,
                mount_depth: 0.0,
            },
            name => Hand {
                frame: format!("{name}_hand"),
                joint_names: vec![
                    format!("{name}_finger_joint1"),
                    format!("{name}_finger_joint2"),
                ],
                linkage: FingerLinkage::Prismatic,
                mount_depth: 0.0,
            },
        }
    }

    /// The tool-centre-point offset (m): how far in front of the hand frame, along the
    /// approach (z), the tip frame's origin (the contact depth) is when the fingers' inner
    /// faces are `width` apart.
    ///
    /// Prismatic: `mount_depth + finger_length − contact_depth`, whatever the width (the
    /// Franka Hand: 0.0584 + 0.054 − 0.009 = 0.1034 m, `panda_hand_tcp`). The 2F-85: the pad
    /// centre's `z(θ(width))` ([`FingerLinkage::Robotiq2F85`]), from 0.1303 m open to
    /// 0.1443 m closed.
    pub fn tcp_offset(&self, gripper: &Gripper, width: f64) -> f64 {
        match self.linkage {
            FingerLinkage::Prismatic => {
                self.mount_depth + gripper.finger_length - gripper.contact_depth
            }
            FingerLinkage::Robotiq2F85 => {
                let t = robotiq_angle(width);
                robotiq::HEIGHT + robotiq::ACROSS * t.sin() + robotiq::UP * t.cos()
            }
        }
    }

    /// The finger joint positions (in the order of [`Hand::joint_names`]) that put the
    /// inner faces `width` metres apart: prismatic, `width / 2` each (m); the 2F-85,
    /// `finger_joint = θ` (rad) solving `2 d(θ) = width`, i.e.
    /// `θ = acos((width/2 − 0.0054058) / R) − φ` with `R = hypot(0.0376, 0.043)` and
    /// `φ = atan2(0.043, 0.0376)`, clamped to the joint's limits [0, 0.8] rad.
    pub fn joint_positions(&self, width: f64) -> Vec<f64> {
        match self.linkage {
            FingerLinkage::Prismatic => vec![0.5 * width; self.joint_names.len()],
            FingerLinkage::Robotiq2F85 => vec![robotiq_angle(width); self.joint_names.len()],
        }
    }
}

/// The 2F-85's `finger_joint` angle (rad) for an opening of `width` m, clamped to its limits.
fn robotiq_angle(width: f64) -> f64 {
    let r = robotiq::ACROSS.hypot(robotiq::UP);
    let phi = robotiq::UP.atan2(robotiq::ACROSS);
    let c = ((0.5 * width - robotiq::FACE) / r).clamp(-1.0, 1.0);
    (c.acos() - phi).clamp(robotiq::OPEN, robotiq::CLOSED)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The inner face's distance from the centre at `finger_joint = t`, by composing the
    /// URDF's transforms (rotation about x by t, then the fixed offsets) — the forward
    /// kinematics [`robotiq_angle`] inverts.
    fn face(t: f64) -> (f64, f64) {
        let (s, c) = t.sin_cos();
        // The inner finger joint in the base frame: pivot + R_x(t) (0.0376, 0.043).
        let y = 0.0306011 + 0.0376 * c - 0.043 * s;
        let z = 0.054904 + 0.0376 * s + 0.043 * c;
        // The inner finger stays parallel (its joint mimics −t): the pad offset is fixed.
        (y - 0.0220203446692936 - 0.003175, z + 0.03242)
    }

    #[test]
    fn the_robotiq_joint_inverts_its_linkage() {
        for k in 0..=80 {
            let t = k as f64 * 0.01;
            let (y, z) = face(t);
            let hand = Hand::of(&Gripper::preset("robotiq-2f85").unwrap());
            let back = hand.joint_positions(2.0 * y)[0];
            assert!((back - t).abs() < 1e-9, "{t} -> {back}");
            let g = Gripper::preset("robotiq-2f85").unwrap();
            assert!((hand.tcp_offset(&g, 2.0 * y) - z).abs() < 1e-12);
        }
        // The stroke: about 86 mm open, 1.5 mm at the closed limit; wider or narrower clamps.
        assert!((2.0 * face(0.0).0 - 0.0860).abs() < 1e-4);
        assert!((2.0 * face(0.8).0 - 0.0015).abs() < 1e-4);
        assert_eq!(robotiq_angle(0.2), 0.0);
        assert_eq!(robotiq_angle(0.0), 0.8);
    }

    #[test]
    fn the_franka_tcp_is_panda_hand_tcp() {
        let g = Gripper::preset("franka-hand").unwrap();
        let hand = Hand::of(&g);
        assert_eq!(hand.frame, "panda_hand");
        assert!((hand.tcp_offset(&g, 0.05) - 0.1034).abs() < 1e-12);
        assert_eq!(hand.joint_positions(0.05), vec![0.025, 0.025]);
    }

    #[test]
    fn other_grippers_get_a_generic_hand_at_the_palm_face() {
        let g = Gripper::preset("sawyer").unwrap();
        let hand = Hand::of(&g);
        assert_eq!(hand.frame, "sawyer_hand");
        assert_eq!(
            hand.joint_names,
            ["sawyer_finger_joint1", "sawyer_finger_joint2"]
        );
        // The palm's front face is finger_length − contact_depth behind the tip frame.
        assert!((hand.tcp_offset(&g, 0.04) - (0.105 - 0.002)).abs() < 1e-12);
    }
}
