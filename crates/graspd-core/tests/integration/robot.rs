//! The robot output of planned grasps, checked the way a robot would use it: from the hand
//! pose and the finger joints alone (the hands' own kinematics, written here from their
//! descriptions), the closed fingers' inner faces must sit on the planned contacts.

use crate::common::*;
use graspd_core::gripper::Gripper;
use graspd_core::mesh::Mesh;
use graspd_core::planner::{plan, PlanError, PlanRequest, PlanResult, RobotPose, RobotSettings};
use graspd_core::score::{Metric, ScoreSettings};
use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use std::sync::atomic::AtomicBool;

fn request(gripper: &str) -> PlanRequest {
    PlanRequest {
        gripper: Gripper::preset(gripper).unwrap(),
        candidates: 150,
        top: 3,
        d_theta: 0.005,
        score: ScoreSettings {
            metrics: vec![Metric::ForceClosure],
            samples: 100,
            ..ScoreSettings::default()
        },
        ..PlanRequest::default()
    }
}

fn run(mesh: &Mesh, req: &PlanRequest) -> PlanResult {
    plan(mesh, req, &|_| {}, &AtomicBool::new(false)).unwrap()
}

fn isometry(p: &RobotPose) -> Isometry3<f64> {
    let [x, y, z, w] = p.orientation;
    let q = Quaternion::new(w, x, y, z);
    assert!(
        (q.norm() - 1.0).abs() < 1e-9,
        "not a unit quaternion: {q:?}"
    );
    Isometry3::from_parts(
        Translation3::from(Vector3::from(p.position)),
        UnitQuaternion::new_unchecked(q),
    )
}

/// Where a closed hand's fingers are, in the hand frame, from its joints: the inner faces'
/// distance from the centre (y) and the contact depth (z), per the hand's description.
fn fingers(gripper: &Gripper, joints: &[f64]) -> (f64, f64) {
    match gripper.name.as_str() {
        // franka_description: panda_finger_joint1/2 move each finger by the joint value;
        // panda_hand_tcp is 0.1034 m in front of panda_hand.
        "franka-hand" => {
            assert_eq!(joints[0], joints[1]);
            (joints[0], 0.1034)
        }
        // robotiq_arg2f_85_model_macro.xacro: the outer knuckle turns by finger_joint about x
        // at (0.0306011, 0.054904); the inner finger joint is (0.0315 + 0.0061, -0.0041 +
        // 0.0471) from it and the inner finger stays parallel; the pad's centre is
        // (-0.0220203446692936, 0.03242) from there, its inner face 0.003175 m further in.
        "robotiq-2f85" => {
            let t = joints[0];
            let (s, c) = t.sin_cos();
            let y = 0.0306011 + 0.0376 * c - 0.043 * s - 0.0220203446692936 - 0.003175;
            let z = 0.054904 + 0.0376 * s + 0.043 * c + 0.03242;
            (y, z)
        }
        // The generic hand sits at the palm's front face; prismatic joints of half the width.
        _ => (joints[0], gripper.finger_length - gripper.contact_depth),
    }
}

#[test]
fn the_hand_pose_and_joints_put_the_closed_fingers_on_the_contacts() {
    for (name, mesh) in [("box", box_mesh()), ("pawn", pawn_mesh())] {
        for gripper in Gripper::PRESETS {
            let req = request(gripper);
            let g = &req.gripper;
            let r = run(&mesh, &req);
            assert!(!r.grasps.is_empty(), "{name} {gripper}: {:?}", r.reason);
            assert_eq!(r.frame_id, "mesh");
            for pg in &r.grasps {
                let what = format!("{name} ({gripper}) grasp {}", pg.rank);
                let o = &pg.robot;
                assert_eq!(o.frame_id, r.frame_id);
                let hand = isometry(&o.hand_pose);
                let tip = graspd_core::grasp::pose_from_matrix(&pg.tip_pose).unwrap();
                // Same axes as the tip frame: the approach is the hand's z.
                assert!(hand.rotation.angle_to(&tip.rotation) < 1e-9, "{what}");
                let z = hand.rotation * Vector3::z();
                assert!((z - Vector3::from(o.approach.direction)).norm() < 1e-9);
                let (face, depth) = fingers(g, &o.grasp_posture.positions);
                let inv = hand.inverse();
                // The tip frame's origin (the contact depth) is the hand's TCP: on its z axis
                // at the depth the hand's description gives for these joints.
                let o_tip = inv * Point3::from(tip.translation.vector);
                assert!(
                    o_tip.x.abs() < 1e-9 && (o_tip.z - depth).abs() < 1e-9,
                    "{what}: {o_tip}"
                );
                // The pads' faces where the planner closed them are where the joints put them.
                let [y0, y1] = pg.pad_faces.map(|y| y + o_tip.y);
                assert!(
                    (y0 + face).abs() < 1e-9 && (y1 - face).abs() < 1e-9,
                    "{what}: {y0} {y1} {face}"
                );
                for (k, c) in pg.contacts.iter().enumerate() {
                    let c = inv * Point3::from(*c);
                    let side = if k == 0 { -1.0 } else { 1.0 };
                    // On its finger's inner face (within the pad tilt the planner allows).
                    let gap = face - side * c.y;
                    let tilt = 0.5 * g.finger_width.max(g.finger_length) * 10f64.to_radians().tan();
                    assert!(
                        gap >= -1e-6 && gap <= 1e-6 + tilt,
                        "{what}: contact {k} is {gap} m from the face the joints give"
                    );
                    // Along the finger, from its tip back to its base, around the TCP.
                    let (front, back) = (g.contact_depth, g.finger_length - g.contact_depth);
                    assert!(
                        c.z <= depth + front + 1e-6 && c.z >= depth - back - 1e-6,
                        "{what}: contact {k} at hand z {} beside the TCP at {depth}",
                        c.z
                    );
                    assert!(
                        c.x.abs() <= 0.5 * g.finger_width + 1e-6,
                        "{what}: x {}",
                        c.x
                    );
                }
                // The fingers open wider before the grasp than after it.
                let (open, _) = fingers(g, &o.pre_grasp_posture.positions);
                assert!(open + 1e-12 >= face, "{what}: {open} < {face}");
                if g.name != "robotiq-2f85" {
                    assert!((2.0 * open - pg.opening).abs() < 1e-12, "{what}");
                }
                // The pre-grasp pose is the hand backed off along the approach.
                let pre = isometry(&o.pre_grasp_pose);
                let back = hand.translation.vector - pre.translation.vector;
                assert!(
                    (back - z * o.approach.desired_distance).norm() < 1e-12,
                    "{what}"
                );
                assert_eq!(o.approach.desired_distance, req.standoff);
                assert!(o.approach.min_distance <= o.approach.desired_distance);
                // Retreat against gravity (-z by default).
                assert_eq!(o.retreat.direction, [0.0, 0.0, 1.0], "{what}");
                assert_eq!(o.grip_force, g.max_grip_force.unwrap());
            }
        }
    }
}

#[test]
fn robot_settings_name_frames_and_are_validated() {
    let mesh = box_mesh();
    let mut req = request("franka-hand");
    req.score.gravity_direction = [0.0, -1.0, 0.0];
    req.robot = RobotSettings {
        frame_id: Some("box_link".into()),
        hand_frame: Some("fr3_hand".into()),
        finger_joint_names: Some(vec!["fr3_finger_joint1".into(), "fr3_finger_joint2".into()]),
        retreat_distance: Some(0.2),
        ..RobotSettings::default()
    };
    req.support_plane = graspd_core::gripper::SupportPlaneSpec::None;
    let r = run(&mesh, &req);
    assert_eq!(r.frame_id, "box_link");
    let o = &r.grasps[0].robot;
    assert_eq!(o.frame_id, "box_link");
    assert_eq!(o.hand_frame, "fr3_hand");
    assert_eq!(
        o.grasp_posture.joint_names,
        ["fr3_finger_joint1", "fr3_finger_joint2"]
    );
    assert_eq!(o.retreat.direction, [0.0, 1.0, 0.0]);
    assert_eq!(
        (o.retreat.desired_distance, o.retreat.min_distance),
        (0.2, 0.1)
    );

    let refused = |robot: RobotSettings| {
        let mut req = request("robotiq-2f85");
        req.robot = robot;
        match req.validate() {
            Err(PlanError::Robot(e)) => e.field,
            other => panic!("{other:?}"),
        }
    };
    let frame = |s: &str| RobotSettings {
        frame_id: Some(s.into()),
        ..RobotSettings::default()
    };
    assert_eq!(refused(frame(" ")), "frame_id");
    assert_eq!(refused(frame("a\nb")), "frame_id");
    assert_eq!(refused(frame(&"x".repeat(300))), "frame_id");
    let two_names = RobotSettings {
        finger_joint_names: Some(vec!["a".into(), "b".into()]),
        ..RobotSettings::default()
    };
    assert_eq!(refused(two_names), "finger_joint_names");
    let far = RobotSettings {
        min_approach_distance: Some(0.06),
        ..RobotSettings::default()
    };
    assert_eq!(refused(far), "min_approach_distance");
    let mm = RobotSettings {
        retreat_distance: Some(100.0),
        ..RobotSettings::default()
    };
    assert_eq!(refused(mm), "retreat_distance");
    let zero = RobotSettings {
        retreat_direction: Some([0.0; 3]),
        ..RobotSettings::default()
    };
    assert_eq!(refused(zero), "retreat_direction");
}
