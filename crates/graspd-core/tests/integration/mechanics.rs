//! The mechanics against closed-form truth, and the two force solvers against each other.

use crate::common::*;
use graspd_core::mechanics::contact::{Contact, ContactModel};
use graspd_core::mechanics::forces::Solver;
use graspd_core::mechanics::friction_cone::{ConeKind, FrictionCone};
use graspd_core::mechanics::grasp_map::GraspMap;
use graspd_core::mechanics::wrench::Wrench;
use graspd_core::metrics::*;
use nalgebra::{Point3, Vector3};
use rand::{Rng, SeedableRng};

const M: f64 = 0.25;
const G: f64 = 9.81;

#[test]
fn antipodal_box_faces_are_in_force_closure() {
    let g = box_side_grasp();
    assert!(line_test(&g.contacts, 0.5).in_closure);
    let cone = FrictionCone::default();
    let p = problem(&g, cone, Point3::new(0.0, 0.0, 0.03));
    assert!(force_closure(p.map(), &cone).in_closure);
    // A perfectly symmetric grasp has a continuum of worst wrenches (every torque about an
    // axis perpendicular to the grasp axis), so certification is slow; the bounds still hold.
    let e = ferrari_canny_exact(&p, 1e-3, 20_000);
    assert!(e.lower_bound > 0.0 && e.lower_bound <= e.value);
}

#[test]
fn contacts_on_one_face_are_not_in_force_closure() {
    let g = grasp(
        [0.025, -0.01, 0.03],
        [1.0, 0.0, 0.0],
        [0.025, 0.01, 0.03],
        [1.0, 0.0, 0.0],
    );
    let lt = line_test(&g.contacts, 0.5);
    assert!(!lt.in_closure);
    match &lt.failures[0] {
        ClosureFailure::OutsideCone {
            angle_deg,
            half_angle_deg,
            ..
        } => {
            assert!((angle_deg - 90.0).abs() < 1e-9);
            assert!((half_angle_deg - 0.5f64.atan().to_degrees()).abs() < 1e-9);
        }
        f => panic!("unexpected {f:?}"),
    }
    let cone = FrictionCone::default();
    let p = problem(&g, cone, Point3::new(0.0, 0.0, 0.03));
    assert!(!force_closure(p.map(), &cone).in_closure);
    assert_eq!(ferrari_canny_exact(&p, 1e-3, 100_000).value, 0.0);
}

#[test]
fn tilted_contact_reports_degrees_beyond_cone() {
    // Normal of contact 1 tilted 40 deg from the line: cone half-angle 26.57 deg.
    let t = 40f64.to_radians();
    let g = grasp(
        [-0.025, 0.0, 0.03],
        [-1.0, 0.0, 0.0],
        [0.025, 0.0, 0.03],
        [t.cos(), 0.0, t.sin()],
    );
    let lt = line_test(&g.contacts, 0.5);
    assert!(!lt.in_closure);
    let ClosureFailure::OutsideCone {
        contact,
        excess_deg,
        ..
    } = lt.failures[0]
    else {
        panic!()
    };
    assert_eq!(contact, 1);
    assert!((excess_deg - (40.0 - 0.5f64.atan().to_degrees())).abs() < 1e-9);
}

/// Side grasp with the centre of mass between the fingers: each finger carries mg/2 of
/// friction, so its normal force is mg/(2 mu) and Σ‖f_i‖ = mg sqrt(1 + 1/mu²).
#[test]
fn gravity_resistance_of_symmetric_side_grasp_matches_hand_derivation() {
    let g = box_side_grasp();
    let com = Point3::new(0.0, 0.0, 0.03);
    for mu in [0.3f64, 0.5, 1.0] {
        let expect = M * G * (1.0 + 1.0 / (mu * mu)).sqrt();
        for kind in [ConeKind::Pyramid, ConeKind::Exact] {
            let cone = FrictionCone {
                mu,
                kind,
                ..FrictionCone::default()
            };
            let p = problem(&g, cone, com);
            let gr = gravity_resistance(&p, M, G, &-Vector3::z(), &com, Some(40.0));
            assert!(
                (gr.value - expect).abs() < 1e-5 * expect,
                "{kind:?} mu {mu}: {} vs {expect}",
                gr.value
            );
            assert!((gr.norm - expect / 2f64.sqrt()).abs() < 1e-5 * expect);
            for f in &gr.fingers {
                assert!((f.normal - M * G / (2.0 * mu)).abs() < 1e-5);
                assert!((f.tangential - M * G / 2.0).abs() < 1e-5);
            }
            assert!((gr.required_grip_force - M * G / (2.0 * mu)).abs() < 1e-5);
            assert_eq!(gr.holds, Some(M * G / (2.0 * mu) <= 40.0));
        }
    }
}

#[test]
fn gravity_off_centre_needs_more_force_and_infeasible_is_infinite() {
    let g = box_side_grasp();
    let cone = FrictionCone::default();
    let centred = gravity_resistance(
        &problem(&g, cone, Point3::origin()),
        M,
        G,
        &-Vector3::z(),
        &Point3::new(0.0, 0.0, 0.03),
        None,
    );
    let off = gravity_resistance(
        &problem(&g, cone, Point3::origin()),
        M,
        G,
        &-Vector3::z(),
        &Point3::new(0.0, 0.02, 0.03),
        None,
    );
    assert!(off.value > centred.value);
    // Frictionless fingers cannot hold against gravity.
    let c = FrictionCone {
        model: ContactModel::Frictionless,
        ..cone
    };
    let gr = gravity_resistance(
        &problem(&g, c, Point3::origin()),
        M,
        G,
        &-Vector3::z(),
        &Point3::new(0.0, 0.0, 0.03),
        Some(40.0),
    );
    assert!(gr.value.is_infinite());
    assert_eq!(gr.holds, Some(false));
}

#[test]
fn sphere_antipodal_grasp_matches_box_value() {
    // Normals given exactly radial at the equator: the same closed form as the box.
    let g = grasp(
        [-0.03, 0.0, 0.03],
        [-1.0, 0.0, 0.0],
        [0.03, 0.0, 0.03],
        [1.0, 0.0, 0.0],
    );
    let com = Point3::new(0.0, 0.0, 0.03);
    let p = problem(&g, FrictionCone::default(), com);
    let gr = gravity_resistance(&p, M, G, &-Vector3::z(), &com, None);
    assert!((gr.value - M * G * 5f64.sqrt()).abs() < 1e-6);
    // The mesh's centre of mass is the sphere's centre.
    let s = sphere_mesh();
    assert!((s.mass_properties().center_of_mass - com).norm() < 1e-4);
}

#[test]
fn hard_point_contacts_cannot_resist_torque_about_their_axis() {
    let g = box_side_grasp();
    let cone = FrictionCone {
        model: ContactModel::PointWithFriction,
        ..FrictionCone::default()
    };
    let p = problem(&g, cone, Point3::new(0.0, 0.0, 0.03));
    let fc = force_closure(p.map(), &cone);
    assert!(!fc.in_closure);
    let ClosureFailure::RankDeficient {
        rank, unresisted, ..
    } = &fc.failures[0]
    else {
        panic!("{:?}", fc.failures)
    };
    assert_eq!(*rank, 5);
    assert!(
        (unresisted[3].abs() - 1.0).abs() < 1e-9,
        "torque about x: {unresisted:?}"
    );
    // A pure torque about the axis is infeasible for both solvers.
    let w = Wrench::new(0.0, 0.0, 0.0, 1.0, 0.0, 0.0);
    assert!(p.solve_with(&w, Solver::Auto).is_none());
    assert!(p.solve_with(&w, Solver::Conic).is_none());
}

/// The pyramid is inscribed in the exact cone, so its least norm is never smaller and
/// converges to the exact cone's as facets are added.
#[test]
fn pyramid_converges_to_exact_cone() {
    let g = grasp(
        [-0.024, 0.003, 0.031],
        [-0.98, 0.1, 0.17],
        [0.025, -0.002, 0.028],
        [0.97, -0.2, 0.1],
    );
    let com = Point3::new(0.0, 0.0, 0.03);
    let w = Wrench::new(0.3, -0.2, 2.4, 0.01, 0.02, -0.005);
    let exact = problem(
        &g,
        FrictionCone {
            kind: ConeKind::Exact,
            ..FrictionCone::default()
        },
        com,
    )
    .solve(&w)
    .unwrap()
    .norm;
    let mut prev = f64::INFINITY;
    for facets in [4, 8, 16, 64, 256, 1024] {
        let cone = FrictionCone {
            num_facets: facets,
            ..FrictionCone::default()
        };
        let v = problem(&g, cone, com)
            .solve(&w)
            .map(|s| s.norm)
            .unwrap_or(f64::INFINITY);
        assert!(v >= exact * (1.0 - 1e-6), "{facets}: {v} < exact {exact}");
        assert!(
            v <= prev * (1.0 + 1e-6),
            "{facets}: not monotone {v} > {prev}"
        );
        prev = v;
    }
    assert!(
        (prev - exact).abs() < 1e-4 * exact,
        "1024 facets {prev} vs exact {exact}"
    );
}

/// The planar fast path and Clarabel agree on random grasps and wrenches.
#[test]
fn planar_path_matches_clarabel() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let mut feasible = 0;
    for _ in 0..60 {
        let mut n0 = Vector3::new(
            -1.0,
            rng.random_range(-0.5..0.5),
            rng.random_range(-0.5..0.5),
        );
        let mut n1 = Vector3::new(
            1.0,
            rng.random_range(-0.5..0.5),
            rng.random_range(-0.5..0.5),
        );
        n0.normalize_mut();
        n1.normalize_mut();
        let c = [
            Contact::new(
                Point3::new(
                    -0.03,
                    rng.random_range(-0.01..0.01),
                    rng.random_range(0.0..0.05),
                ),
                n0,
            ),
            Contact::new(
                Point3::new(
                    0.03,
                    rng.random_range(-0.01..0.01),
                    rng.random_range(0.0..0.05),
                ),
                n1,
            ),
        ];
        let cone = FrictionCone {
            num_facets: [8, 16, 64][rng.random_range(0..3)],
            ..FrictionCone::default()
        };
        let p = graspd_core::mechanics::forces::ForceProblem::new(
            GraspMap::new(&c, cone.model, Point3::new(0.0, 0.0, 0.02)),
            cone,
        );
        assert!(p.is_planar());
        for _ in 0..5 {
            let w = ferrari_canny::random_unit_wrench(&mut rng);
            let fast = p.solve_with(&w, Solver::Auto);
            let slow = p.solve_with(&w, Solver::Conic);
            match (fast, slow) {
                (Some(a), Some(b)) => {
                    feasible += 1;
                    assert!(
                        (a.norm - b.norm).abs() <= 1e-5 * b.norm.max(1e-9),
                        "{} vs {}",
                        a.norm,
                        b.norm
                    );
                    // The fast solution satisfies G f = w.
                    let r = &p.map().matrix * &a.forces
                        - nalgebra::DVector::from_iterator(6, w.iter().copied());
                    assert!(r.norm() < 1e-9 * (1.0 + a.norm));
                }
                (None, None) => {}
                (a, b) => {
                    // Only borderline cases may disagree: then the feasible one's norm is huge
                    // relative to the wrench or the conic solver reports near-infeasibility.
                    panic!(
                        "feasibility disagrees: planar {:?} clarabel {:?}",
                        a.map(|s| s.norm),
                        b.map(|s| s.norm)
                    );
                }
            }
        }
    }
    assert!(
        feasible > 50,
        "too few feasible cases to compare ({feasible})"
    );
}

/// Sampled Ferrari-Canny never falls below the certified exact value and converges down to
/// it (samples of a seed are prefixes of each other: fixed chunks and streams).
#[test]
fn sampled_ferrari_canny_converges_down_to_exact() {
    let grasps = [
        grasp(
            [-0.025, 0.002, 0.03],
            [-1.0, 0.05, 0.1],
            [0.025, 0.0, 0.033],
            [1.0, 0.0, -0.05],
        ),
        grasp(
            [-0.024, 0.003, 0.031],
            [-0.98, 0.1, 0.17],
            [0.025, -0.002, 0.028],
            [0.97, -0.2, 0.1],
        ),
    ];
    for g in &grasps {
        let p = problem(g, FrictionCone::default(), Point3::new(0.0, 0.0, 0.03));
        let exact = ferrari_canny_exact(&p, 1e-4, 400_000);
        assert!(exact.certified);
        assert!(
            exact.lower_bound <= exact.value && exact.value <= exact.lower_bound * (1.0 + 2e-4)
        );
        let mut prev = f64::INFINITY;
        for n in [10, 100, 1000, 10_000, 50_000] {
            let s = ferrari_canny_sampled(&p, n, 7).value;
            assert!(
                s >= exact.lower_bound,
                "N={n}: sampled {s} below exact {}",
                exact.lower_bound
            );
            assert!(s <= prev, "N={n}: not monotone");
            prev = s;
        }
        let gap = (prev - exact.value) / exact.value;
        assert!(gap < 0.1, "50k samples still {gap:.3} above exact");
        // The worst-case wrench is a unit vector attaining the value.
        let w = Wrench::from_column_slice(&exact.worst_wrench);
        assert!((w.norm() - 1.0).abs() < 1e-9);
        assert!((1.0 / p.min_norm(&w).unwrap() - exact.value).abs() < 1e-9 * exact.value);
    }
}

#[test]
fn monte_carlo_metrics_are_identical_on_1_and_4_threads() {
    let mesh = pawn_mesh();
    let pose = crate::common::motion([std::f64::consts::PI, 0.0, 0.0], [0.0, 0.0, 0.045]);
    let contacts = graspd_core::grasp::close_fingers(&mesh, &pose, 0.05).unwrap();
    let g = graspd_core::grasp::Grasp {
        contacts,
        tip_pose: pose,
        opening: 0.05,
        normals_from: graspd_core::grasp::NormalsFrom::ClosingFingers,
        warnings: vec![],
    };
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let p = problem(
                &g,
                FrictionCone::default(),
                mesh.mass_properties().center_of_mass,
            );
            let fc = ferrari_canny_sampled(&p, 3000, 5);
            let rc = robust_force_closure(
                &mesh,
                &g,
                &sawyer(),
                0.5,
                &RobustParams {
                    seed: 5,
                    ..RobustParams::default()
                },
            );
            let rp = robust_force_closure(
                &mesh,
                &g,
                &sawyer(),
                0.5,
                &RobustParams {
                    seed: 5,
                    mode: RobustMode::Pose,
                    ..RobustParams::default()
                },
            );
            (
                fc.value.to_bits(),
                fc.worst_wrench,
                rc.successes,
                rp.successes,
            )
        })
    };
    let one = run(1);
    assert_eq!(one, run(4));
    assert_eq!(one, run(3));
    // Different seeds differ.
    let p = problem(
        &g,
        FrictionCone::default(),
        mesh.mass_properties().center_of_mass,
    );
    assert_ne!(ferrari_canny_sampled(&p, 3000, 6).value.to_bits(), one.0);
}

#[test]
fn wilson_interval_brackets_robust_probability() {
    let mesh = box_mesh();
    let g = box_side_grasp();
    let r = robust_force_closure(&mesh, &g, &sawyer(), 0.5, &RobustParams::default());
    assert!(r.ci95[0] <= r.p && r.p <= r.ci95[1]);
    // A centred antipodal grasp on flat faces stays in closure under 5 mm noise unless a
    // perturbed point falls off the face (faces are 4-6 cm wide): most samples survive.
    assert!(r.p > 0.8, "{}", r.p);
    // Pose mode closes the pads from the perturbed pose: from the Sawyer's full opening (a
    // 5 mm margin per side would start a pad inside the box under 5 mm of noise), here with
    // translation noise only (a tilted rigid pad meets the box's top edge first and the
    // unsettled pose-mode test counts that as a failure; lift probability settles it).
    let wide = graspd_core::grasp::Grasp {
        opening: 0.075,
        ..g.clone()
    };
    let rp = robust_force_closure(
        &mesh,
        &wide,
        &sawyer(),
        0.5,
        &RobustParams {
            mode: RobustMode::Pose,
            rotation_sigma: 0.0,
            ..RobustParams::default()
        },
    );
    assert!(rp.p > 0.8, "pose mode {}", rp.p);
}

#[test]
fn closing_fingers_on_cylinder_finds_antipodal_contacts() {
    let mesh = cylinder_mesh();
    // Horizontal closing axis through the axis at mid-height, approach from above.
    let pose = crate::common::motion([std::f64::consts::PI, 0.0, 0.0], [0.0, 0.0, 0.035]);
    let c = graspd_core::grasp::close_fingers(&mesh, &pose, 0.07).unwrap();
    for k in &c {
        let r = (k.point.x.powi(2) + k.point.y.powi(2)).sqrt();
        assert!((r - 0.025).abs() < 1e-3, "radius {r}");
        assert!(k.normal.z.abs() < 1e-6);
    }
    assert!(line_test(&c, 0.5).in_closure);
    // Too narrow an opening starts the fingers inside the object.
    assert!(graspd_core::grasp::close_fingers(&mesh, &pose, 0.03).is_err());
}

/// The two exact Ferrari-Canny methods — polytope refinement through the support function
/// (`ferrari_canny_exact`) and branch and bound through `contact_forces_exist`
/// (`ferrari_canny_exact_bnb`) — bracket the same value: each one's certified lower bound is
/// below the other's value, on random two- and three-contact grasps, for every contact
/// model and both cone kinds (sampled Ferrari-Canny, never below the true value, where
/// branch and bound's force problems are slow); and which grasps are not in force closure
/// agrees with the force-closure test.
#[test]
fn exact_ferrari_canny_by_refinement_agrees_with_branch_and_bound() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(12);
    let mut closed = 0;
    let mut compared = 0;
    for case in 0..36 {
        let (kind, model) = [
            (ConeKind::Pyramid, ContactModel::SoftFinger),
            (ConeKind::Exact, ContactModel::SoftFinger),
            (ConeKind::Pyramid, ContactModel::PointWithFriction),
        ][case % 3];
        let cone = FrictionCone {
            kind,
            model,
            num_facets: [8, 16, 64][case % 3],
            mu: rng.random_range(0.2..0.9),
            ..FrictionCone::default()
        };
        let k = if case % 4 == 3 { 3 } else { 2 };
        let contacts: Vec<Contact> = (0..k)
            .map(|i| {
                // Points around a 3 cm ball, outward normals tilted from the radius.
                let dir = Vector3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                )
                .normalize();
                let dir = if i == 1 && k == 2 {
                    -Vector3::new(
                        rng.random_range(-0.3..0.3),
                        rng.random_range(-0.3..0.3),
                        1.0,
                    )
                    .normalize()
                } else if i == 0 && k == 2 {
                    Vector3::z()
                } else {
                    dir
                };
                let tilt = Vector3::new(
                    rng.random_range(-0.3..0.3),
                    rng.random_range(-0.3..0.3),
                    rng.random_range(-0.3..0.3),
                );
                Contact::new(Point3::from(0.03 * dir), dir + tilt)
            })
            .collect();
        let map = GraspMap::new(&contacts, model, Point3::new(0.001, -0.002, 0.003));
        let p = graspd_core::mechanics::forces::ForceProblem::new(map, cone);
        let a = ferrari_canny_exact(&p, 1e-3, 200_000);
        // Branch and bound where its force problems are fast (the planar path: two soft
        // fingers, pyramid); elsewhere sampled Ferrari-Canny (never below the true value).
        let fast = kind == ConeKind::Pyramid && model == ContactModel::SoftFinger && k == 2;
        if !fast {
            let s = ferrari_canny_sampled(&p, 2000, 3).value;
            let open = !force_closure(p.map(), &cone).in_closure;
            assert_eq!(a.value == 0.0, open, "case {case}: {a:?}, sampled {s}");
            assert!(
                open || a.lower_bound <= s,
                "case {case}: {a:?} above sampled {s}"
            );
            if !open {
                closed += 1;
                assert!(
                    a.certified && a.value <= a.lower_bound * (1.0 + 1e-3),
                    "{a:?}"
                );
            }
            continue;
        }
        let b = ferrari_canny_exact_bnb(&p, 1e-3, 30_000);
        if a.value == 0.0 || b.value == 0.0 {
            assert_eq!(
                a.value == 0.0,
                b.value == 0.0,
                "case {case}: refinement {a:?}, branch and bound {b:?}"
            );
            continue;
        }
        closed += 1;
        assert!(a.certified, "case {case}: {a:?}");
        assert!(a.lower_bound <= a.value && a.value <= a.lower_bound * (1.0 + 1e-3));
        if b.certified {
            compared += 1;
            assert!(
                a.lower_bound <= b.value * (1.0 + 1e-9) && b.lower_bound <= a.value * (1.0 + 1e-9),
                "case {case}: refinement [{}, {}], branch and bound [{}, {}]",
                a.lower_bound,
                a.value,
                b.lower_bound,
                b.value
            );
        }
        // The worst direction attains the value: its least contact-force norm is 1 / Q.
        let w = Wrench::from_column_slice(&a.worst_wrench);
        assert!((w.norm() - 1.0).abs() < 1e-9);
        let h = p.min_norm(&w).expect("the worst wrench is resistible");
        assert!(
            (1.0 / h - a.value).abs() <= 1e-9 * a.value,
            "case {case}: 1/h {} vs {}",
            1.0 / h,
            a.value
        );
    }
    assert!(
        closed >= 10 && compared >= 6,
        "{closed} closed, {compared} compared"
    );
}
