//! Gripper presets, validation, box geometry and collision checking, with the collision truth
//! taken from independent test-side checks (closed-form solids, ray parity, parry directly).

use crate::common::inside_by_parity;
use graspd_core::gripper::{
    Collision, CollisionChecker, Gripper, GripperBox, GripperError, Obstacle, Part, SupportPlane,
};
use graspd_core::mesh::{Mesh, RepairOptions};
use graspd_core::shapes;
use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use parry3d_f64::query::intersection_test;
use parry3d_f64::shape::Cuboid;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Half sizes of the test box: 5 x 4 x 6 cm standing on z = 0.
const BOX_HALF: [f64; 2] = [0.025, 0.02];
const BOX_HEIGHT: f64 = 0.06;

fn box_mesh() -> Mesh {
    Mesh::from_raw(
        shapes::box_mesh_subdivided(Vector3::new(0.05, 0.04, BOX_HEIGHT), 8),
        &RepairOptions::default(),
    )
    .unwrap()
}

fn pawn_mesh() -> Mesh {
    Mesh::from_raw(shapes::pawn(), &RepairOptions::default()).unwrap()
}

fn inside_box_solid(p: &Point3<f64>) -> bool {
    p.x.abs() < BOX_HALF[0] && p.y.abs() < BOX_HALF[1] && p.z > 0.0 && p.z < BOX_HEIGHT
}

/// A 5 x 5 x 5 grid of points strictly inside `b` placed at `pose`, in the object frame.
fn grid_points(b: &GripperBox, pose: &Isometry3<f64>) -> Vec<Point3<f64>> {
    let t = |i: usize| -1.0 + 2.0 * (i as f64 + 0.5) / 5.0;
    let mut out = Vec::with_capacity(125);
    for i in 0..5 {
        for j in 0..5 {
            for k in 0..5 {
                let local = Point3::new(
                    t(i) * b.half_extents.x,
                    t(j) * b.half_extents.y,
                    t(k) * b.half_extents.z,
                );
                out.push(pose * (b.centre * local));
            }
        }
    }
    out
}

fn random_rotation(rng: &mut ChaCha8Rng) -> UnitQuaternion<f64> {
    let q = nalgebra::Quaternion::new(
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
    );
    UnitQuaternion::from_quaternion(q)
}

/// Tip pose with closing axis `y`, approach `z` (orthonormal), origin `centre`.
fn pose(centre: Point3<f64>, y: Vector3<f64>, z: Vector3<f64>) -> Isometry3<f64> {
    let x = y.cross(&z);
    let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]));
    Isometry3::from_parts(
        Translation3::from(centre.coords),
        UnitQuaternion::from_rotation_matrix(&r),
    )
}

fn sawyer() -> Gripper {
    Gripper::preset("sawyer").unwrap()
}

fn invalid_field(err: GripperError) -> &'static str {
    match err {
        GripperError::Invalid { field, .. } => field,
        other => panic!("expected an Invalid error, got {other:?}"),
    }
}

#[test]
fn presets_validate_and_round_trip() {
    assert_eq!(Gripper::PRESETS.len(), 3);
    for name in Gripper::PRESETS {
        let g = Gripper::preset(name).unwrap();
        assert_eq!(g.name, *name);
        g.validate().unwrap();
        assert!(g.max_grip_force.is_some_and(|f| f > 0.0));
        assert_eq!(g.pregrasp_clearance, 0.005);
        let back = Gripper::from_json_str(&g.to_json_string()).unwrap();
        assert_eq!(back, g);
    }
    let s = sawyer();
    assert_eq!((s.min_opening, s.max_opening), (0.03, 0.075));
    assert_eq!(s.finger_length, 0.105);
    assert_eq!(Gripper::preset("Robotiq_2F85").unwrap().max_opening, 0.085);
    assert_eq!(Gripper::preset("franka-hand").unwrap().max_opening, 0.08);
    match Gripper::preset("nope") {
        Err(GripperError::UnknownPreset { name, known }) => {
            assert_eq!(name, "nope");
            assert!(known.contains("sawyer") && known.contains("franka-hand"));
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn opening_helpers() {
    let s = sawyer();
    assert!(s.fits(0.05) && !s.fits(0.02) && !s.fits(0.08) && !s.fits(f64::NAN));
    assert!((s.pregrasp_opening(0.05).unwrap() - 0.06).abs() < 1e-15);
    assert_eq!(s.pregrasp_opening(0.072), Some(0.075));
    assert_eq!(s.pregrasp_opening(0.02), None);
}

#[test]
fn invalid_grippers_are_rejected_with_the_field_named() {
    type Edit = Box<dyn Fn(&mut Gripper)>;
    let cases: Vec<(&str, Edit)> = vec![
        ("min_opening", Box::new(|g| g.min_opening = 0.08)),
        ("min_opening", Box::new(|g| g.min_opening = -0.01)),
        ("max_opening", Box::new(|g| g.max_opening = 0.0)),
        ("finger_length", Box::new(|g| g.finger_length = -0.1)),
        ("finger_width", Box::new(|g| g.finger_width = f64::NAN)),
        ("finger_thickness", Box::new(|g| g.finger_thickness = 0.0)),
        ("palm_width", Box::new(|g| g.palm_width = f64::INFINITY)),
        ("palm_thickness", Box::new(|g| g.palm_thickness = -1.0)),
        ("palm_depth", Box::new(|g| g.palm_depth = 0.0)),
        ("contact_depth", Box::new(|g| g.contact_depth = 0.105)),
        ("contact_depth", Box::new(|g| g.contact_depth = -0.001)),
        (
            "pregrasp_clearance",
            Box::new(|g| g.pregrasp_clearance = -0.001),
        ),
        ("max_grip_force", Box::new(|g| g.max_grip_force = Some(0.0))),
    ];
    for (field, edit) in cases {
        let mut g = sawyer();
        edit(&mut g);
        let err = g.validate().unwrap_err();
        let msg = err.to_string();
        assert_eq!(invalid_field(err), field, "{msg}");
        assert!(msg.contains(field), "{msg}");
    }
    let mut g = sawyer();
    g.name = " ".into();
    assert_eq!(g.validate(), Err(GripperError::EmptyName));

    // The value is in the message.
    let mut g = sawyer();
    g.finger_length = -0.25;
    assert!(g.validate().unwrap_err().to_string().contains("-0.25"));

    // Dimensions in millimetres (the Sawyer's 85 mm opening, 105 mm fingers) are refused,
    // with the reading in metres suggested; one metre is the bound.
    let mut g = sawyer();
    g.max_opening = 85.0;
    g.finger_length = 105.0;
    let err = g.validate().unwrap_err();
    let msg = err.to_string();
    assert_eq!(invalid_field(err), "max_opening", "{msg}");
    assert!(msg.contains("metres") && msg.contains("0.085 m"), "{msg}");
    let mut g = sawyer();
    g.palm_width = graspd_core::gripper::MAX_GRIPPER_LENGTH;
    g.validate().unwrap();
    g.palm_width = 1.5;
    assert_eq!(invalid_field(g.validate().unwrap_err()), "palm_width");
}

#[test]
fn json_loading() {
    let json = r#"{"name": "custom", "min_opening": 0.0, "max_opening": 0.1,
        "finger_length": 0.05, "finger_width": 0.02, "finger_thickness": 0.01,
        "palm_width": 0.12, "palm_thickness": 0.04, "palm_depth": 0.03, "contact_depth": 0.0}"#;
    let g = Gripper::from_json_str(json).unwrap();
    assert_eq!(g.pregrasp_clearance, 0.005);
    assert_eq!(g.max_grip_force, None);

    let unknown = json.replace("\"name\"", "\"colour\": 1, \"name\"");
    match Gripper::from_json_str(&unknown) {
        Err(GripperError::Json(m)) => assert!(m.contains("colour"), "{m}"),
        other => panic!("{other:?}"),
    }
    let bad = json.replace("\"max_opening\": 0.1", "\"max_opening\": -0.1");
    assert_eq!(
        invalid_field(Gripper::from_json_str(&bad).unwrap_err()),
        "max_opening"
    );
    let missing = json.replace("\"palm_depth\": 0.03,", "");
    assert!(matches!(
        Gripper::from_json_str(&missing),
        Err(GripperError::Json(m)) if m.contains("palm_depth")
    ));

    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("g.json");
    std::fs::write(&path, json).unwrap();
    assert_eq!(Gripper::from_path(&path).unwrap(), g);
    assert!(matches!(
        Gripper::from_path(dir.path().join("missing.json")),
        Err(GripperError::Io { .. })
    ));
}

/// (min, max) of a box along each tip-frame axis.
fn span(b: &GripperBox) -> [(f64, f64); 3] {
    let c = b.corners();
    std::array::from_fn(|i| {
        c.iter()
            .map(|p| p[i])
            .fold((f64::MAX, f64::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)))
    })
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-12
}

#[test]
fn box_geometry() {
    let g = sawyer();
    let (o, cd, fl) = (0.07, g.contact_depth, g.finger_length);
    let boxes = g.boxes(o, 0.0);
    assert_eq!(
        boxes.map(|b| b.part),
        [Part::Finger0, Part::Finger1, Part::Palm]
    );
    let [f0, f1, palm] = boxes.map(|b| span(&b));
    // Inner faces at -/+ opening/2, finger 0 on -y.
    assert!(close(f0[1].1, -o / 2.0) && close(f0[1].0, -o / 2.0 - g.finger_thickness));
    assert!(close(f1[1].0, o / 2.0) && close(f1[1].1, o / 2.0 + g.finger_thickness));
    for f in [f0, f1] {
        assert!(close(f[0].0, -g.finger_width / 2.0) && close(f[0].1, g.finger_width / 2.0));
        assert!(close(f[2].1, cd) && close(f[2].0, cd - fl));
    }
    // Palm right behind the fingers.
    assert!(close(palm[2].1, cd - fl) && close(palm[2].0, cd - fl - g.palm_depth));
    assert!(close(palm[1].1, g.palm_width / 2.0) && close(palm[0].1, g.palm_thickness / 2.0));

    // The standoff lengthens every box backwards only.
    let s = 0.05;
    for (a, b) in g.boxes(o, 0.0).iter().zip(g.boxes(o, s).iter()) {
        let (a, b) = (span(a), span(b));
        assert!(close(a[2].1, b[2].1), "front face moved");
        assert!(
            close(a[2].0 - s, b[2].0),
            "back face not extended by the standoff"
        );
        assert!(close(a[0].0, b[0].0) && close(a[1].0, b[1].0) && close(a[1].1, b[1].1));
    }
    assert_eq!(g.boxes(o, -1.0), g.boxes(o, 0.0));
    let reach = g.reach(o, s);
    let far = g
        .boxes(o, s)
        .iter()
        .flat_map(|b| b.corners())
        .map(|p| p.coords.norm())
        .fold(0.0, f64::max);
    assert!(close(reach, far));
}

#[test]
fn serde_names() {
    assert_eq!(
        serde_json::to_string(&Part::Finger0).unwrap(),
        "\"finger0\""
    );
    assert_eq!(serde_json::to_string(&Part::Palm).unwrap(), "\"palm\"");
    assert_eq!(
        serde_json::to_string(&Obstacle::SupportPlane).unwrap(),
        "\"support_plane\""
    );
}

#[test]
fn support_plane_under_the_mesh() {
    let mesh = box_mesh();
    let p = SupportPlane::under(&mesh, &Vector3::new(0.0, 0.0, 2.0));
    assert!(p.point.z.abs() < 1e-12 && (p.normal - Vector3::z()).norm() < 1e-12);
    let side = SupportPlane::under(&mesh, &Vector3::x());
    assert!((side.point.x + 0.025).abs() < 1e-12);
}

/// Random poses near the box: every pose with a sampled gripper point inside the solid
/// collides (no false negatives), and the answer equals parry's cuboid–trimesh test plus
/// the inside test, done here directly.
#[test]
fn collisions_match_independent_checks_on_random_poses() {
    let mesh = box_mesh();
    assert!(mesh.is_watertight());
    let checker = CollisionChecker::new(&mesh, None);
    let g = sawyer();
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let (mut colliding, mut free, mut sampled_inside) = (0, 0, 0);
    for _ in 0..600 {
        let centre = Point3::new(
            rng.random_range(-0.09..0.09),
            rng.random_range(-0.09..0.09),
            rng.random_range(-0.06..0.14),
        );
        let pose =
            Isometry3::from_parts(Translation3::from(centre.coords), random_rotation(&mut rng));
        let boxes = g.boxes(rng.random_range(0.03..0.075), rng.random_range(0.0..0.05));
        let found = checker.collides(&boxes, &pose);
        if let Some(c) = found {
            assert_eq!(c.with, Obstacle::Mesh);
        }

        // Truth 1: sampled points against the closed-form solid.
        let inside = boxes
            .iter()
            .any(|b| grid_points(b, &pose).iter().any(inside_box_solid));
        if inside {
            sampled_inside += 1;
            assert!(found.is_some(), "missed collision at {pose:?}");
        }

        // Truth 2: parry directly (surface), then the box centre inside the solid.
        let expected = boxes.iter().find(|b| {
            let world = pose * b.centre;
            let surface = intersection_test(
                &world,
                &Cuboid::new(b.half_extents),
                &Isometry3::identity(),
                mesh.trimesh(),
            )
            .unwrap();
            surface || inside_box_solid(&Point3::from(world.translation.vector))
        });
        assert_eq!(found.map(|c| c.part), expected.map(|b| b.part), "{pose:?}");
        if found.is_some() {
            colliding += 1;
        } else {
            free += 1;
        }
    }
    assert!(
        sampled_inside > 100 && free > 100,
        "{colliding} {free} {sampled_inside}"
    );
}

/// The same with a curved closed mesh (the pawn) and the ray-parity inside test.
#[test]
fn no_false_negatives_on_the_pawn() {
    let mesh = pawn_mesh();
    assert!(mesh.is_watertight());
    let checker = CollisionChecker::new(&mesh, None);
    let g = Gripper::preset("franka-hand").unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let (mut inside_poses, mut free) = (0, 0);
    for _ in 0..200 {
        let centre = Point3::new(
            rng.random_range(-0.04..0.04),
            rng.random_range(-0.04..0.04),
            rng.random_range(-0.02..0.08),
        );
        let pose =
            Isometry3::from_parts(Translation3::from(centre.coords), random_rotation(&mut rng));
        let boxes = g.boxes(rng.random_range(0.0..0.08), 0.0);
        let found = checker.collides(&boxes, &pose);
        free += usize::from(found.is_none());
        let inside = boxes.iter().any(|b| {
            grid_points(b, &pose)
                .iter()
                .any(|p| inside_by_parity(&mesh, p))
        });
        if inside {
            inside_poses += 1;
            assert!(found.is_some(), "missed collision at {pose:?}");
        }
    }
    assert!(inside_poses > 20 && free > 20, "{inside_poses} {free}");
}

/// Contacts on the box's x faces at height `z`, approached from above.
fn side_grasp(z: f64) -> Isometry3<f64> {
    pose(Point3::new(0.0, 0.0, z), Vector3::x(), -Vector3::z())
}

#[test]
fn known_free_and_colliding_poses() {
    let mesh = box_mesh();
    let plane = SupportPlane::under(&mesh, &Vector3::z());
    let checker = CollisionChecker::new(&mesh, Some(plane));
    let g = sawyer();

    // Far away.
    let far = Isometry3::translation(1.0, 1.0, 1.0);
    assert_eq!(checker.collides(&g.boxes(0.07, 0.05), &far), None);

    // Antipodal side grasp across the 5 cm width at opening 0.07, from above.
    let grasp = side_grasp(0.04);
    for standoff in [0.0, 0.05, 0.2] {
        assert_eq!(checker.collides(&g.boxes(0.07, standoff), &grasp), None);
    }
    // Too narrow an opening: the fingers land in the box.
    let hit = checker.collides(&g.boxes(0.04, 0.0), &grasp).unwrap();
    assert_eq!(hit.with, Obstacle::Mesh);
    assert!(matches!(hit.part, Part::Finger0 | Part::Finger1));

    // Short fingers: the palm lands on the top face.
    let mut stubby = g.clone();
    stubby.finger_length = 0.02;
    assert_eq!(
        checker.collides(&stubby.boxes(0.07, 0.0), &grasp),
        Some(Collision {
            part: Part::Palm,
            with: Obstacle::Mesh
        })
    );

    // Pushed down into the table: the fingertips (contact_depth past the contacts) go below z = 0.
    let low = side_grasp(g.contact_depth * 0.5);
    assert_eq!(
        checker.collides(&g.boxes(0.07, 0.0), &low),
        Some(Collision {
            part: Part::Finger0,
            with: Obstacle::SupportPlane
        })
    );
    // Just above the tolerance band is free; without a plane the low pose is free too.
    assert_eq!(
        checker.collides(&g.boxes(0.07, 0.0), &side_grasp(g.contact_depth - 5e-7)),
        None
    );
    let no_plane = CollisionChecker::new(&mesh, None);
    assert_eq!(no_plane.collides(&g.boxes(0.07, 0.0), &low), None);

    // A gripper wholly inside a big closed solid collides (inside test, no surface hit).
    let big = Mesh::from_raw(
        shapes::box_mesh_subdivided(Vector3::new(1.0, 1.0, 1.0), 2),
        &RepairOptions::default(),
    )
    .unwrap();
    let inside = CollisionChecker::new(&big, None);
    assert_eq!(
        inside.collides(&g.boxes(0.07, 0.0), &Isometry3::translation(0.0, 0.0, 0.5)),
        Some(Collision {
            part: Part::Finger0,
            with: Obstacle::Mesh
        })
    );

    // A non-finite pose is never called free.
    let nan = Isometry3::translation(f64::NAN, 0.0, 0.0);
    assert!(checker.collides(&g.boxes(0.07, 0.0), &nan).is_some());
}

/// Compares local and full checkers on random poses about random centres near the surface;
/// returns (colliding, compared, crops that were local).
fn compare_crops(mesh: &Mesh, g: &Gripper, seed: u64, radii: &[f64]) -> (usize, usize, usize) {
    let plane = Some(SupportPlane::under(mesh, &Vector3::z()));
    let full = CollisionChecker::new(mesh, plane);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let bb = mesh.report().bounding_box;
    let (mut hits, mut compared, mut local_count) = (0, 0, 0);
    for _ in 0..20 {
        // A surface point: the closest point to a random point of the bounding box.
        let q = Point3::from(std::array::from_fn(|i| {
            rng.random_range(bb.min[i]..bb.max[i])
        }));
        let surface = mesh.closest_point(&q);
        let (centre, normal) = (surface.point, surface.normal);
        let (opening, standoff) = (rng.random_range(0.03..0.075), rng.random_range(0.0..0.05));
        let boxes = g.boxes(opening, standoff);
        for &radius in radii {
            let radius = if radius > 0.0 {
                radius
            } else {
                g.reach(opening, standoff)
            };
            let local = CollisionChecker::local(mesh, centre, radius, plane);
            assert!(local.surface_triangles() <= mesh.triangles().len());
            local_count += usize::from(local.is_local());
            for _ in 0..40 {
                // Half the poses at the surface point, half lifted off along the normal.
                let offset = if rng.random_bool(0.5) {
                    Vector3::zeros()
                } else {
                    normal * rng.random_range(0.0..0.1)
                        + Vector3::from(std::array::from_fn(|_| rng.random_range(-0.02..0.02)))
                };
                let pose = Isometry3::from_parts(
                    Translation3::from(centre.coords + offset),
                    random_rotation(&mut rng),
                );
                let a = full.collides(&boxes, &pose);
                assert_eq!(local.collides(&boxes, &pose), a, "{pose:?}");
                hits += usize::from(a.is_some());
                compared += 1;
            }
        }
    }
    (hits, compared, local_count)
}

#[test]
fn local_crop_agrees_with_the_full_mesh() {
    // A big sphere (the crop keeps a small cap) with the exact crop radius (0 = reach) and
    // a radius too small for the boxes (forcing the per-box full-mesh fallback).
    let sphere = Mesh::from_raw(shapes::icosphere(0.25, 4), &RepairOptions::default()).unwrap();
    let g = Gripper::preset("franka-hand").unwrap();
    let (hits, compared, local) = compare_crops(&sphere, &g, 11, &[0.0, 0.03]);
    assert_eq!(local, 40, "the crops should be local");
    assert!(hits > 100 && hits < compared - 100, "{hits} of {compared}");

    // The pawn fits inside the sawyer's reach: the crop falls back to the full mesh.
    let pawn = pawn_mesh();
    let (hits, compared, local) = compare_crops(&pawn, &sawyer(), 12, &[0.0, 0.02]);
    assert!(local < 40);
    assert!(hits > 100 && hits < compared - 50, "{hits} of {compared}");

    // An empty crop (ball in empty space) or an invalid radius falls back to the full mesh.
    let empty = CollisionChecker::local(&pawn, Point3::new(1.0, 0.0, 0.0), 0.01, None);
    assert!(!empty.is_local());
    assert_eq!(empty.surface_triangles(), pawn.triangles().len());
    assert!(!CollisionChecker::local(&pawn, Point3::origin(), f64::NAN, None).is_local());
    assert!(!CollisionChecker::local(&pawn, Point3::origin(), 1.0, None).is_local());
}

#[test]
fn checker_is_send_and_sync() {
    fn check<T: Send + Sync>() {}
    check::<CollisionChecker<'static>>();
    check::<Gripper>();
}

/// Whole arcs decided at once (inflated and eroded boxes) give the validity of checking every
/// direction on its own, on watertight and open meshes, thin walls, with and without a table
/// and an approach cone.
#[test]
fn the_ring_decided_by_arcs_is_the_ring_checked_direction_by_direction() {
    use graspd_core::gripper::approach::{
        ring_validity, ring_validity_exhaustive, ApproachCone, ApproachParams, Ring,
    };
    use graspd_core::mechanics::contact::Contact;
    let mut open = shapes::box_mesh_subdivided(Vector3::new(0.05, 0.04, 0.06), 6);
    open.triangles.truncate(open.triangles.len() - 8);
    let meshes = [
        ("pawn", pawn_mesh()),
        ("box", box_mesh()),
        (
            "mug",
            Mesh::from_raw(shapes::mug(), &RepairOptions::default()).unwrap(),
        ),
        (
            "tray",
            Mesh::from_raw(shapes::tray(), &RepairOptions::default()).unwrap(),
        ),
        (
            "open box",
            Mesh::from_raw(open, &RepairOptions::default()).unwrap(),
        ),
    ];
    assert!(!meshes[4].1.is_watertight());
    let grippers = [Gripper::preset("franka-hand").unwrap(), sawyer()];
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let (mut rings, mut mixed) = (0, 0);
    for (name, mesh) in &meshes {
        for case in 0..30 {
            let (a, na, _) = mesh.sample_surface(&mut rng);
            // The far side along the inward normal, or any point within reach.
            let b = mesh
                .cast_ray(&(a - na * 1e-6), &-na, 0.07)
                .map(|h| h.point)
                .unwrap_or_else(|| mesh.sample_surface(&mut rng).0);
            if (b - a).norm() < 1e-3 {
                continue;
            }
            let contacts = [Contact::new(a, na), Contact::new(b, -na)];
            let g = &grippers[case % 2];
            let Some(opening) = g.pregrasp_opening((b - a).norm()) else {
                continue;
            };
            let up = if case % 3 == 0 {
                random_rotation(&mut rng) * Vector3::z()
            } else {
                Vector3::z()
            };
            let plane = (case % 4 != 1).then(|| SupportPlane::under(mesh, &up));
            let checker = CollisionChecker::new(mesh, plane);
            let p = ApproachParams {
                d_theta: if case % 2 == 0 { 0.001 } else { 0.004 },
                standoff: [0.05, 0.0, 0.1][case % 3],
                up,
                cone: (case % 5 == 2).then_some(ApproachCone {
                    direction: (-up).into(),
                    max_angle: 1.0,
                }),
            };
            let ring = Ring::new(&contacts, &p.up);
            let boxes = g.boxes(opening, p.standoff);
            let arcs = ring_validity(&ring, &checker, &boxes, &p);
            let each = ring_validity_exhaustive(&ring, &checker, &boxes, &p);
            assert_eq!(arcs.1, each.1, "{name} case {case}: directions checked");
            let differ: Vec<usize> = (0..each.0.len())
                .filter(|&i| arcs.0[i] != each.0[i])
                .collect();
            assert!(
                differ.is_empty(),
                "{name} case {case}: directions {differ:?} differ"
            );
            rings += 1;
            let free = each.0.iter().filter(|&&v| v).count();
            mixed += usize::from(free > 0 && free < each.1);
        }
    }
    assert!(rings >= 50, "{rings} rings compared");
    // Rings with both free and colliding directions: where a wrong bound would show.
    assert!(
        mixed >= 15,
        "{mixed} of {rings} rings mix free and colliding directions"
    );
}
