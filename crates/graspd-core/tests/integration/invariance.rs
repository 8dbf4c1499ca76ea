//! Rigid motion of object and grasp together (and of gravity, which is given in the object
//! frame) leaves every metric unchanged.
//!
//! Proptest replays the failure cases saved in `tests/proptest-regressions/invariance.txt`
//! first: its default persistence keeps those of a module of this binary (whose root is
//! `tests/integration/main.rs`) in `tests/proptest-regressions/MODULE.txt`.

use crate::common::*;
use graspd_core::grasp::close_fingers;
use graspd_core::metrics::*;
use graspd_core::score::{score_grasp, Frame, Metric, ScoreSettings};
use nalgebra::Vector3;
use proptest::prelude::*;

fn settings(metrics: Vec<Metric>) -> ScoreSettings {
    ScoreSettings {
        metrics,
        samples: 300,
        exact_tolerance: 1e-3,
        frame: Frame::CenterOfMass,
        ..ScoreSettings::default()
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-12)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    #[test]
    fn metrics_are_invariant_under_rigid_motion(
        r in prop::array::uniform3(-3.0f64..3.0),
        t in prop::array::uniform3(-0.5f64..0.5),
        height in 0.035f64..0.055,
        yaw in 0.0f64..std::f64::consts::PI,
    ) {
        let mesh = pawn_mesh();
        // A horizontal grasp of the pawn found by closing the fingers.
        let pose = motion([0.0, 0.0, yaw], [0.0, 0.0, height]) * motion([std::f64::consts::PI, 0.0, 0.0], [0.0, 0.0, 0.0]);
        let contacts = close_fingers(&mesh, &pose, 0.06).unwrap();
        let g = graspd_core::grasp::Grasp { contacts, tip_pose: pose, opening: 0.06, normals_from: graspd_core::grasp::NormalsFrom::ClosingFingers, warnings: vec![] };
        let m = motion(r, t);
        let mesh2 = mesh.transformed(&m);
        let g2 = g.transformed(&m);
        let s1 = settings(vec![Metric::ForceClosure, Metric::GravityResistance, Metric::FerrariCannyExact, Metric::FerrariCannyL1, Metric::WrenchVolume]);
        let mut s2 = s1.clone();
        s2.gravity_direction = (m.rotation * Vector3::from(s1.gravity_direction)).into();
        let a = score_grasp(&mesh, &g, 0, &s1);
        let b = score_grasp(&mesh2, &g2, 0, &s2);
        prop_assert_eq!(a.force_closure, b.force_closure);
        let (ga, gb) = (a.gravity_resistance.unwrap(), b.gravity_resistance.unwrap());
        prop_assert!(ga.is_infinite() == gb.is_infinite());
        // The pyramid's edges are placed about each normal relative to the anti-gravity
        // direction, which moves with the object here: agreement to solver precision.
        let pyramid_tol = 1e-6;
        if ga.is_finite() { prop_assert!(rel(ga, gb) <= pyramid_tol, "gravity {} vs {}", ga, gb); }
        // With the exact cone the values agree to solver precision.
        let mut e1 = settings(vec![Metric::GravityResistance]);
        e1.cone = graspd_core::mechanics::friction_cone::ConeKind::Exact;
        let mut e2 = e1.clone();
        e2.gravity_direction = s2.gravity_direction;
        let (xa, xb) = (score_grasp(&mesh, &g, 0, &e1).gravity_resistance.unwrap(), score_grasp(&mesh2, &g2, 0, &e2).gravity_resistance.unwrap());
        if xa.is_finite() { prop_assert!(rel(xa, xb) < 1e-5, "exact-cone gravity {} vs {}", xa, xb); }
        let (ea, eb) = (a.ferrari_canny_exact_detail.unwrap(), b.ferrari_canny_exact_detail.unwrap());
        // Both bracket the same true value.
        prop_assert!(ea.lower_bound <= eb.value * (1.0 + pyramid_tol) && eb.lower_bound <= ea.value * (1.0 + pyramid_tol),
            "exact FC {:?} vs {:?}", (ea.lower_bound, ea.value), (eb.lower_bound, eb.value));
        // The L1 wrench space turns with the object (an orthogonal map of the wrenches about
        // the centre of mass): its epsilon and volume do not change.
        let (la, lb) = (a.ferrari_canny_l1.unwrap(), b.ferrari_canny_l1.unwrap());
        prop_assert!(rel(la, lb) <= pyramid_tol, "L1 epsilon {} vs {}", la, lb);
        let (va, vb) = (a.wrench_volume.unwrap(), b.wrench_volume.unwrap());
        prop_assert!(rel(va, vb) <= 1e-5, "wrench volume {} vs {}", va, vb);

        // Robust force closure, pose mode: noise lives in the gripper frame, so the same seed
        // draws the same perturbations; only borderline samples may flip.
        let p = RobustParams { samples: 300, mode: RobustMode::Pose, seed: 3, ..RobustParams::default() };
        let (ra, rb) = (robust_force_closure(&mesh, &g, &sawyer(), 0.5, &p), robust_force_closure(&mesh2, &g2, &sawyer(), 0.5, &p));
        prop_assert!((ra.successes as i64 - rb.successes as i64).abs() <= 3, "pose rfc {} vs {}", ra.successes, rb.successes);

        // Contacts mode perturbs world x and y (the report's): invariant under translation.
        let tr = motion([0.0; 3], t);
        let pc = RobustParams { samples: 300, seed: 3, ..RobustParams::default() };
        let rc = robust_force_closure(&mesh, &g, &sawyer(), 0.5, &pc);
        let rt = robust_force_closure(&mesh.transformed(&tr), &g.transformed(&tr), &sawyer(), 0.5, &pc);
        prop_assert!((rc.successes as i64 - rt.successes as i64).abs() <= 3, "contacts rfc {} vs {}", rc.successes, rt.successes);
    }
}

/// The same grasp on the same cube at sides of 1 µm, 1 mm, 1 m and 1 km gives the same
/// verdicts: force closure, the gravity resistance (the centre of mass is the torque
/// reference, so it is the same force at every size), robust force closure with the contact
/// noise scaled with the cube (the same seeded draws, so the same probability), and
/// Ferrari-Canny finite and positive, sampled and exact. A mesh below the smallest size is
/// refused with an error naming it and the units option.
#[test]
fn verdicts_are_the_same_from_a_micrometre_to_a_kilometre() {
    use graspd_core::grasp::GraspSpec;
    use graspd_core::mesh::{Mesh, MeshError, RepairOptions};
    use graspd_core::score::score_spec;
    let cube = |a: f64| {
        Mesh::from_raw(
            graspd_core::shapes::box_mesh_subdivided(Vector3::new(a, a, a), 2),
            &RepairOptions::default(),
        )
    };
    let mut seen = Vec::new();
    for a in [1e-6, 1e-3, 1.0, 1e3] {
        let mesh = cube(a).unwrap();
        let bb = mesh.report().bounding_box;
        let mid = |k: usize| 0.5 * (bb.min[k] + bb.max[k]);
        let spec: GraspSpec = serde_json::from_value(serde_json::json!({
            "contacts": [[bb.min[0], mid(1), mid(2)], [bb.max[0], mid(1), mid(2)]]
        }))
        .unwrap();
        let s = ScoreSettings {
            metrics: vec![
                Metric::ForceClosure,
                Metric::GravityResistance,
                Metric::FerrariCanny,
                Metric::FerrariCannyExact,
                Metric::RobustForceClosure,
            ],
            samples: 200,
            sigma: 0.1 * a,
            exact_tolerance: 1e-2,
            frame: Frame::CenterOfMass,
            ..ScoreSettings::default()
        };
        let g = score_spec(&mesh, &spec, 0, &s).unwrap();
        let fc = g.ferrari_canny.unwrap();
        let exact = g.ferrari_canny_exact.unwrap();
        assert!(
            fc.is_finite() && fc > 0.0,
            "side {a}: sampled Ferrari-Canny {fc}"
        );
        assert!(
            exact.is_finite() && exact > 0.0,
            "side {a}: exact Ferrari-Canny {exact}"
        );
        seen.push((
            a,
            g.force_closure.unwrap(),
            g.gravity_resistance.unwrap(),
            g.robust_force_closure.unwrap().p,
        ));
    }
    let (_, fc0, gr0, p0) = seen[0];
    assert!(fc0, "{seen:?}");
    for &(a, fc, gr, p) in &seen[1..] {
        assert_eq!(fc, fc0, "side {a}: {seen:?}");
        assert!(
            rel(gr, gr0) < 1e-9,
            "side {a}: gravity resistance {gr} against {gr0}"
        );
        assert_eq!(p, p0, "side {a}: robust force closure {seen:?}");
    }
    match cube(1e-9) {
        Err(e @ MeshError::TooSmall { .. }) => assert!(e.to_string().contains("units"), "{e}"),
        other => panic!("a 1 nm cube: {other:?}"),
    }
}
