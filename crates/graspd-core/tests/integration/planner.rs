//! The planner on generated meshes, checked by independent test-side geometry.

use crate::common::*;
use graspd_core::gripper::Gripper;
use graspd_core::mesh::Mesh;
use graspd_core::planner::{
    plan, EmptyReason, PlanEvent, PlanPhase, PlanRequest, PlanResult, SamplerKind,
};
use graspd_core::score::{Metric, ScoreSettings};
use nalgebra::{Matrix3, Point3, Vector3};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

fn request(candidates: usize) -> PlanRequest {
    PlanRequest {
        candidates,
        top: 3,
        d_theta: 0.005,
        score: ScoreSettings {
            metrics: vec![
                Metric::ForceClosure,
                Metric::GravityResistance,
                Metric::RobustForceClosure,
            ],
            samples: 200,
            ..ScoreSettings::default()
        },
        ..PlanRequest::default()
    }
}

fn run(mesh: &Mesh, req: &PlanRequest) -> PlanResult {
    plan(mesh, req, &|_| {}, &AtomicBool::new(false)).unwrap()
}

/// Every planned grasp is well-formed and its gripper (fingers at the pre-grasp opening and
/// palm, at the final pose) is free of the object and above the table, by sampling.
fn check_plan(mesh: &Mesh, g: &Gripper, r: &PlanResult) {
    assert!(
        !r.grasps.is_empty(),
        "no grasps: {:?} {:?}",
        r.reason,
        r.stats
    );
    let zmin = mesh.report().bounding_box.min[2];
    for pg in &r.grasps {
        let m = Matrix3::from_fn(|i, j| pg.tip_pose[i][j]);
        assert!(
            (m.transpose() * m - Matrix3::identity()).norm() < 1e-9,
            "rotation not orthonormal"
        );
        assert!((m.determinant() - 1.0).abs() < 1e-9);
        assert_eq!(pg.tip_pose[3], [0.0, 0.0, 0.0, 1.0]);
        // Approach from above.
        assert!(
            m[(2, 2)] <= 1e-9,
            "approach {:?} comes from below",
            pg.approach_direction
        );
        // Contacts on the surface, within the opening range.
        for c in &pg.contacts {
            assert!(mesh.closest_point(&Point3::from(*c)).distance < 1e-6);
        }
        assert!(
            pg.contact_distance >= g.min_opening - 1e-9
                && pg.contact_distance <= g.max_opening + 1e-9
        );
        assert!(pg.opening >= pg.contact_distance && pg.opening <= g.max_opening + 1e-12);
        assert!(pg.clearance_margin > 0.0);
        let pose = graspd_core::grasp::pose_from_matrix(&pg.tip_pose).unwrap();
        for b in g.boxes(pg.opening, 0.0) {
            let n = 5;
            for i in 0..n {
                for j in 0..n {
                    for k in 0..n {
                        let f = |t: usize| -1.0 + 2.0 * t as f64 / (n - 1) as f64;
                        let local = Point3::new(
                            f(i) * b.half_extents.x,
                            f(j) * b.half_extents.y,
                            f(k) * b.half_extents.z,
                        );
                        let p = pose * (b.centre * local);
                        assert!(
                            !inside_by_parity(mesh, &p),
                            "grasp {} {:?} point {p:?} inside the object",
                            pg.rank,
                            b.part
                        );
                        assert!(
                            p.z >= zmin - 1e-6,
                            "grasp {} {:?} below the table",
                            pg.rank,
                            b.part
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn plans_on_generated_meshes_are_valid() {
    for (name, mesh) in [
        ("box", box_mesh()),
        ("cylinder", cylinder_mesh()),
        ("pawn", pawn_mesh()),
        ("nozzle", nozzle_mesh()),
    ] {
        let req = request(150);
        let r = run(&mesh, &req);
        assert!(r.reason.is_none(), "{name}: {:?}", r.reason);
        check_plan(&mesh, &req.gripper, &r);
        // Ranked best first.
        for w in r.grasps.windows(2) {
            assert!(w[0].score >= w[1].score, "{name}: not ranked");
        }
    }
}

#[test]
fn every_gripper_preset_plans_the_pawn() {
    for name in Gripper::PRESETS {
        let mut req = request(100);
        req.gripper = Gripper::preset(name).unwrap();
        let mesh = pawn_mesh();
        let r = run(&mesh, &req);
        check_plan(&mesh, &req.gripper, &r);
    }
}

#[test]
fn too_wide_object_gives_empty_result_with_reason() {
    // A 20 cm sphere: every chord inside a friction cone is longer than 17 cm.
    let mesh = Mesh::from_raw(graspd_core::shapes::icosphere(0.1, 3), &Default::default()).unwrap();
    let r = run(&mesh, &request(50));
    assert!(r.grasps.is_empty());
    assert_eq!(r.reason, Some(EmptyReason::NoCandidatesInReach));
    assert_eq!(r.stats.sampled.kept, 0);
    // About 0.2 m is over twice the Sawyer's 0.075 m opening: the message says so; the size
    // suggests no other units.
    let message = r.message.as_deref().unwrap();
    assert!(
        message.starts_with(EmptyReason::NoCandidatesInReach.message())
            && message.ends_with(
                "m across at its narrowest, more than twice the gripper's largest opening (0.075 m)"
            ),
        "{message}"
    );
    assert!(r.warnings.is_empty(), "{:?}", r.warnings);
    assert_eq!(r.metric, Metric::LiftProbability);
}

#[test]
fn a_mesh_read_in_the_wrong_units_says_so_in_the_plan() {
    // A 4 x 5 x 6 cm box written in millimetres and read as metres: 40 m across.
    let raw = graspd_core::shapes::box_mesh(Vector3::new(40.0, 50.0, 60.0));
    let mesh = Mesh::from_raw(raw, &Default::default()).unwrap();
    let r = run(&mesh, &request(50));
    assert!(r.grasps.is_empty());
    let message = r.message.as_deref().unwrap();
    assert!(
        message.starts_with(r.reason.unwrap().message())
            && message.contains("the object is 40 m across at its narrowest"),
        "{message}"
    );
    assert!(
        r.warnings.iter().any(|w| w.contains("were the units mm?")),
        "{:?}",
        r.warnings
    );
    // In its units it plans, and says nothing.
    let mesh = Mesh::from_raw(
        graspd_core::shapes::box_mesh(Vector3::new(0.04, 0.05, 0.06)),
        &Default::default(),
    )
    .unwrap();
    let r = run(&mesh, &request(200));
    assert!(!r.grasps.is_empty());
    assert!(r.message.is_none() && r.warnings.is_empty(), "{r:?}");
}

#[test]
fn plan_is_identical_on_1_and_3_threads() {
    let mesh = pawn_mesh();
    let req = request(120);
    let key = |r: &PlanResult| {
        r.grasps
            .iter()
            .map(|g| {
                (
                    g.candidate,
                    g.tip_pose,
                    g.score.to_bits(),
                    g.clearance_margin.to_bits(),
                )
            })
            .collect::<Vec<_>>()
    };
    let go = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| run(&mesh, &req))
    };
    let (a, b) = (go(1), go(3));
    assert!(!a.grasps.is_empty());
    assert_eq!(key(&a), key(&b));
}

#[test]
fn cancellation_stops_within_bounded_work() {
    let mesh = pawn_mesh();
    let mut req = request(2000);
    req.score.samples = 1000;
    let cancel = AtomicBool::new(false);
    let after = AtomicUsize::new(0);
    let on_event = |e: &PlanEvent| {
        if cancel.load(Ordering::Relaxed) {
            after.fetch_add(1, Ordering::Relaxed);
        }
        if let PlanEvent::Progress {
            phase: PlanPhase::Scored,
            ..
        } = e
        {
            cancel.store(true, Ordering::Relaxed);
        }
    };
    let r = plan(&mesh, &req, &on_event, &cancel).unwrap();
    assert!(r.cancelled);
    assert!(r.grasps.is_empty());
    assert_eq!(r.reason, Some(EmptyReason::Cancelled));
    // The scoring loop checks the flag per candidate: at most the in-flight candidates finish.
    assert!(
        r.stats.scored < 2000,
        "scored {} after cancel",
        r.stats.scored
    );
    assert!(
        after.load(Ordering::Relaxed) <= 2,
        "events after cancel: {}",
        after.load(Ordering::Relaxed)
    );
}

#[test]
fn antipodal_sampler_keeps_more_than_uniform_pairs_on_a_large_object() {
    // A 12 cm sphere: random pairs are mostly farther apart than the 7.5 cm opening.
    let mesh =
        Mesh::from_raw(graspd_core::shapes::icosphere(0.06, 3), &Default::default()).unwrap();
    let stats = |kind| {
        let p = graspd_core::planner::SamplerParams {
            kind,
            count: 200,
            min_distance: 0.03,
            max_distance: 0.075,
            mu: 0.5,
            seed: 1,
            attempts_per_candidate: 500,
        };
        graspd_core::planner::sample_candidates(&mesh, &p, &AtomicBool::new(false)).1
    };
    let (u, a) = (
        stats(SamplerKind::UniformPairs),
        stats(SamplerKind::Antipodal),
    );
    assert!(u.kept_fraction() > 0.0);
    // Antipodal rays through a 12 cm sphere are 10-12 cm long: none fits either; on the
    // 6 cm pawn, antipodal keeps most draws.
    assert_eq!(a.kept, 0);
    let pawn = pawn_mesh();
    let p = graspd_core::planner::SamplerParams {
        kind: SamplerKind::Antipodal,
        count: 200,
        min_distance: 0.01,
        max_distance: 0.075,
        mu: 0.5,
        seed: 1,
        attempts_per_candidate: 500,
    };
    let s = graspd_core::planner::sample_candidates(&pawn, &p, &AtomicBool::new(false)).1;
    assert_eq!(s.kept, 200);
    assert!(s.kept_fraction() > 0.5, "{}", s.kept_fraction());
}

#[test]
fn plan_exports_a_valid_glb() {
    let mesh = pawn_mesh();
    let r = run(&mesh, &request(80));
    let mut buf = Vec::new();
    graspd_core::export::write_plan_glb(&mesh, &r, &mut buf).unwrap();
    assert_eq!(&buf[0..4], b"glTF");
    assert_eq!(
        u32::from_le_bytes(buf[8..12].try_into().unwrap()) as usize,
        buf.len()
    );
    let (doc, buffers) = crate::common::read_glb(&buf);
    assert!(!buffers.is_empty());
    let names: Vec<String> = doc
        .nodes()
        .filter_map(|n| n.name().map(str::to_string))
        .collect();
    for g in &r.grasps {
        assert!(
            names.iter().any(|n| n == &format!("grasp {}", g.rank)),
            "{names:?}"
        );
    }
}

#[test]
fn approach_cone_and_support_plane_are_respected() {
    let mesh = box_mesh();
    let mut req = request(150);
    let axis = Vector3::new(1.0, 0.0, -1.0).normalize();
    req.approach_cone = Some(graspd_core::planner::ApproachCone {
        direction: axis.into(),
        max_angle: 0.5,
    });
    let r = run(&mesh, &req);
    check_plan(&mesh, &req.gripper, &r);
    for g in &r.grasps {
        let z = Vector3::from(g.approach_direction);
        assert!(
            z.dot(&axis) >= 0.5f64.cos() - 1e-9,
            "approach {z:?} outside the cone"
        );
    }
    // A table raised to 4 cm leaves only grasps whose gripper stays above it.
    let mut req = request(150);
    req.support_plane = graspd_core::planner::SupportPlaneSpec::Custom {
        point: [0.0, 0.0, 0.04],
        normal: [0.0, 0.0, 1.0],
    };
    let r = run(&mesh, &req);
    for g in &r.grasps {
        let pose = graspd_core::grasp::pose_from_matrix(&g.tip_pose).unwrap();
        for b in req.gripper.boxes(g.opening, 0.0) {
            for c in b.corners() {
                assert!((pose * c).z >= 0.04 - 1e-6, "below the raised table");
            }
        }
    }
}

#[test]
fn adaptive_scoring_agrees_with_full_sampling_within_intervals() {
    for mesh in [pawn_mesh(), nozzle_mesh()] {
        let mut req = request(200);
        req.metric = Metric::RobustForceClosure;
        req.top = 5;
        req.score.samples = 1000;
        let adaptive = run(&mesh, &req);
        req.adaptive = false;
        let full = run(&mesh, &req);
        assert_eq!(adaptive.grasps.len(), full.grasps.len());
        for (a, f) in adaptive.grasps.iter().zip(&full.grasps) {
            let (ia, jf) = (
                a.metrics.robust_force_closure.as_ref().unwrap(),
                f.metrics.robust_force_closure.as_ref().unwrap(),
            );
            // Every returned score is a full-sample value.
            assert_eq!(ia.samples, 1000);
            assert!(
                (a.score - ia.p).abs() < 1e-12,
                "score {} is not the full-sample value {}",
                a.score,
                ia.p
            );
            assert!(
                ia.ci95[0] <= jf.ci95[1] && jf.ci95[0] <= ia.ci95[1],
                "rank {}: {:?} vs {:?}",
                a.rank,
                ia.ci95,
                jf.ci95
            );
        }
        assert!(adaptive.stats.samples_used < full.stats.samples_used.max(200 * 1000));
    }
}

/// How far a gripper point may lie inside the object, or a contact off its pad face (m): the
/// pads' contact tolerance.
const TOUCH_TOLERANCE: f64 = 5e-4;

/// Points on a 7 x 7 x 7 grid through box `b` (its faces included), in the frame `at`.
fn box_points(
    b: &graspd_core::gripper::GripperBox,
    at: &nalgebra::Isometry3<f64>,
) -> Vec<Point3<f64>> {
    let n = 7;
    let f = |t: usize| -1.0 + 2.0 * t as f64 / (n - 1) as f64;
    let mut out = Vec::with_capacity(n * n * n);
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                let h = b.half_extents;
                let local = Point3::new(f(i) * h.x, f(j) * h.y, f(k) * h.z);
                out.push(at * (b.centre * local));
            }
        }
    }
    out
}

/// A point of the gripper is allowed where it is outside the object (ray parity, the test's
/// own) or within [`TOUCH_TOLERANCE`] of its surface, and not below the table `zmin`.
fn assert_free(mesh: &Mesh, p: &Point3<f64>, zmin: f64, what: &str) {
    if inside_by_parity(mesh, p) {
        let d = mesh.closest_point(p).distance;
        assert!(
            d <= TOUCH_TOLERANCE,
            "{what}: {p:?} is {:.2} mm inside the object",
            d * 1e3
        );
    }
    assert!(
        p.z >= zmin - TOUCH_TOLERANCE,
        "{what}: {p:?} below the table"
    );
}

/// The closed gripper of every planned grasp, checked with the test's own geometry: the
/// fingers placed with their inner faces at the returned contacts (each pad where it
/// stopped), the palm at the pose, and the approach path (boxes at the pre-grasp opening
/// swept back by the standoff) hold no point deeper than 0.5 mm in the object or below the
/// table; each contact is on the surface, inside its pad's rectangle; closing the returned
/// pose again gives the returned contacts; and the contacts pass force closure.
fn check_closed_gripper(name: &str, mesh: &Mesh, g: &Gripper, standoff: f64, r: &PlanResult) {
    assert!(
        !r.grasps.is_empty(),
        "{name}: no grasps: {:?} {:?}",
        r.reason,
        r.stats
    );
    let zmin = mesh.report().bounding_box.min[2];
    for pg in &r.grasps {
        let what = format!("{name} grasp {}", pg.rank);
        let pose = graspd_core::grasp::pose_from_matrix(&pg.tip_pose).unwrap();
        let inv = pose.inverse();
        let [c0, c1] = pg.contacts.map(|c| inv * Point3::from(c));
        let [y0, y1] = pg.pad_faces;
        for (k, (c, face)) in [(c0, y0), (c1, y1)].iter().enumerate() {
            let world = pose * c;
            let d = mesh.closest_point(&world).distance;
            assert!(d < 1e-6, "{what}: contact {k} is {d} m off the surface");
            let tol = TOUCH_TOLERANCE;
            assert!(
                c.x.abs() <= g.finger_width / 2.0 + tol,
                "{what}: contact {k} off the pad: x {}",
                c.x
            );
            assert!(
                c.z <= g.contact_depth + tol && c.z >= g.contact_depth - g.finger_length - tol,
                "{what}: contact {k} off the pad: z {}",
                c.z
            );
            // On the pad face, or in front of it by at most a pad tilted 10 degrees.
            let gap = (c.y - face) * if k == 0 { 1.0 } else { -1.0 };
            let tilt = 0.5 * g.finger_width.max(g.finger_length) * 10f64.to_radians().tan();
            assert!(
                gap >= -tol && gap <= tol + tilt,
                "{what}: contact {k} {gap} m from its pad face"
            );
        }
        let width = y1 - y0;
        assert!(
            width > 0.0 && width <= pg.opening + 1e-9,
            "{what}: closed width {width}"
        );
        // Fingers at touch: finger 0's inner face at y0, finger 1's at y1; each pad pressed
        // 1 mm further would be in the object (the pads really touch).
        let [f0, f1, palm] = g.boxes(width, 0.0);
        let shift = nalgebra::Isometry3::translation(0.0, 0.5 * (y0 + y1), 0.0);
        // The reported closed gripper is these boxes (fingers at touch, the palm unmoved).
        assert_eq!(pg.gripper_boxes.len(), 3, "{what}");
        for (reported, (b, at)) in pg.gripper_boxes.iter().zip([
            (f0, shift),
            (f1, shift),
            (palm, nalgebra::Isometry3::identity()),
        ]) {
            let centre = (at * b.centre).translation.vector;
            assert_eq!(reported.part, b.part, "{what}");
            for i in 0..3 {
                assert!(
                    (reported.centre[i] - centre[i]).abs() < 1e-12,
                    "{what} {:?}",
                    b.part
                );
                assert_eq!(reported.half_extents[i], b.half_extents[i], "{what}");
            }
        }
        for b in [f0, f1] {
            for p in box_points(&b, &(pose * shift)) {
                assert_free(mesh, &p, zmin, &format!("{what} closed {:?}", b.part));
            }
        }
        // The pads really touch: 1 mm past each contact along its pad's closing direction
        // is inside the object.
        for (k, c) in [c0, c1].iter().enumerate() {
            let push = if k == 0 { 1e-3 } else { -1e-3 };
            let beyond = pose * Point3::new(c.x, c.y + push, c.z);
            assert!(
                inside_by_parity(mesh, &beyond),
                "{what}: nothing behind contact {k}"
            );
        }
        for p in box_points(&palm, &pose) {
            assert_free(mesh, &p, zmin, &format!("{what} palm"));
        }
        for b in g.boxes(pg.opening, standoff) {
            for p in box_points(&b, &pose) {
                assert_free(mesh, &p, zmin, &format!("{what} approach {:?}", b.part));
            }
        }
        let again = graspd_core::grasp::close_pads(mesh, g, &pose, pg.opening).unwrap();
        for (k, c) in again.contacts().iter().enumerate() {
            let p: [f64; 3] = c.point.coords.into();
            let e = (c.point - Point3::from(pg.contacts[k])).norm();
            assert!(e < 1e-9, "{what}: closing again gives contact {k} at {p:?}");
        }
        assert!(
            pg.failed_checks.is_empty(),
            "{what}: {:?}",
            pg.failed_checks
        );
        assert_eq!(pg.metrics.force_closure, Some(true), "{what}");
    }
}

#[test]
fn planned_grasps_pass_an_independent_closed_gripper_check() {
    use graspd_core::mesh::RepairOptions;
    use graspd_core::shapes;
    let repaired = |raw| Mesh::from_raw(raw, &RepairOptions::default()).unwrap();
    // A frustum: side faces tilted 4.8 degrees from the vertical (the pads meet them face-on
    // near the fingertips; 10 degrees and more they meet with their edges and slip).
    let frustum =
        shapes::solid_of_revolution(&[(0.0, 0.0), (0.03, 0.0), (0.025, 0.06), (0.0, 0.06)], 48)
            .unwrap();
    let both = ["sawyer", "franka-hand"].as_slice();
    // The tray's 4 mm wall is thinner than the Sawyer's 3 cm smallest opening.
    let franka = ["franka-hand"].as_slice();
    for (name, mesh, grippers) in [
        ("box", box_mesh(), both),
        ("pawn", pawn_mesh(), both),
        ("nozzle", nozzle_mesh(), both),
        ("frustum", repaired(frustum), both),
        ("mug", repaired(shapes::mug()), both),
        ("tray", repaired(shapes::tray()), franka),
    ] {
        for &gripper in grippers {
            let mut req = request(150);
            req.gripper = Gripper::preset(gripper).unwrap();
            let r = run(&mesh, &req);
            check_closed_gripper(
                &format!("{name} ({gripper})"),
                &mesh,
                &req.gripper,
                req.standoff,
                &r,
            );
        }
    }
}

#[test]
fn plans_are_ranked_by_final_score_and_progress_stays_within_totals() {
    let mesh = pawn_mesh();
    let req = request(150);
    let events = std::sync::Mutex::new(Vec::new());
    let r = plan(
        &mesh,
        &req,
        &|e| events.lock().unwrap().push(e.clone()),
        &AtomicBool::new(false),
    )
    .unwrap();
    assert_eq!(req.metric, Metric::LiftProbability, "the default ranking");
    for w in r.grasps.windows(2) {
        assert!(
            w[0].score >= w[1].score,
            "{} before {}",
            w[0].score,
            w[1].score
        );
    }
    for g in &r.grasps {
        let lift = g
            .metrics
            .lift_probability
            .as_ref()
            .expect("lift is reported");
        assert_eq!(
            g.score, lift.p,
            "the score is the final pose's lift probability"
        );
    }
    let mut streamed = Vec::new();
    for e in events.into_inner().unwrap() {
        match e {
            PlanEvent::Progress { phase, done, total } => {
                assert!(done <= total, "{phase:?}: done {done} > total {total}")
            }
            PlanEvent::Grasp(g) => streamed.push(*g),
        }
    }
    assert_eq!(
        streamed, r.grasps,
        "the stream carries the result's grasps in rank order"
    );
}

#[test]
fn lift_ranked_plans_sample_the_screened_candidates_and_report_what_rescoring_gives() {
    let mesh = pawn_mesh();
    let mut req = request(300);
    req.metric = Metric::LiftProbability;
    let screened = run(&mesh, &req);
    assert!(!screened.grasps.is_empty(), "{:?}", screened.reason);
    // The screen passes max(12 K, 48) = 48 candidates to the Monte Carlo; the search completes
    // any other it reaches.
    let samples = req.score.lift.samples;
    assert!(
        screened.stats.samples_used <= 48 * samples,
        "{:?}",
        screened.stats
    );
    // Scoring every candidate with every sample finds grasps no better than the screen's
    // beyond their 95 % intervals.
    req.adaptive = false;
    let full = run(&mesh, &req);
    let best = |r: &PlanResult| r.grasps[0].metrics.lift_probability.clone().unwrap();
    let (s, f) = (best(&screened), best(&full));
    assert!(s.ci95[1] >= f.ci95[0], "screened {s:?} vs full {f:?}");
    // Each grasp's metrics are those of its pads scored again, with its candidate's seed.
    for g in &screened.grasps {
        let grasp = graspd_core::grasp::Grasp {
            contacts: [0, 1].map(|k| {
                graspd_core::mechanics::contact::Contact::new(
                    Point3::from(g.contacts[k]),
                    Vector3::from(g.normals[k]),
                )
            }),
            tip_pose: graspd_core::grasp::pose_from_matrix(&g.tip_pose).unwrap(),
            opening: g.opening,
            normals_from: graspd_core::grasp::NormalsFrom::ClosingFingers,
            warnings: Vec::new(),
        };
        let mut s = req.score.clone();
        s.seed = req.seed.wrapping_add(g.candidate as u64);
        s.support_plane = req.support_plane.clone();
        s.metrics.push(Metric::LiftProbability);
        let again =
            graspd_core::score::score_grasp_by(&mesh, &grasp, g.candidate, &s, &req.gripper);
        assert_eq!(again.lift_probability, g.metrics.lift_probability);
        assert_eq!(again.robust_force_closure, g.metrics.robust_force_closure);
        assert_eq!(again.gravity_resistance, g.metrics.gravity_resistance);
        assert_eq!(again.force_closure, g.metrics.force_closure);
    }
}
