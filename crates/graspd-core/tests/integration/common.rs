//! Shared test fixtures: generated meshes and grasps (no files from ../shared), and the
//! repository's paths as seen from this crate.

use graspd_core::grasp::{Grasp, NormalsFrom};
use graspd_core::mechanics::contact::Contact;
use graspd_core::mechanics::forces::ForceProblem;
use graspd_core::mechanics::friction_cone::FrictionCone;
use graspd_core::mechanics::grasp_map::GraspMap;
use graspd_core::mesh::{Mesh, RepairOptions};
use graspd_core::shapes;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use std::path::PathBuf;

/// The repository's root: this crate lives in `crates/graspd-core/`.
pub fn repo_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A 5 x 4 x 6 cm box standing on z = 0.
pub fn box_mesh() -> Mesh {
    Mesh::from_raw(
        shapes::box_mesh_subdivided(Vector3::new(0.05, 0.04, 0.06), 8),
        &RepairOptions::default(),
    )
    .unwrap()
}

/// A sphere of radius 3 cm, centre (0, 0, 0.03).
pub fn sphere_mesh() -> Mesh {
    Mesh::from_raw(shapes::icosphere(0.03, 3), &RepairOptions::default()).unwrap()
}

/// Cylinder r 2.5 cm, h 7 cm.
pub fn cylinder_mesh() -> Mesh {
    Mesh::from_raw(
        shapes::cylinder_subdivided(0.025, 0.07, 64, 16, 4),
        &RepairOptions::default(),
    )
    .unwrap()
}

/// The sample pawn ([`shapes::pawn`]), repaired.
pub fn pawn_mesh() -> Mesh {
    Mesh::from_raw(shapes::pawn(), &RepairOptions::default()).unwrap()
}

/// The sample nozzle with its bore ([`shapes::nozzle`]), repaired.
pub fn nozzle_mesh() -> Mesh {
    Mesh::from_raw(shapes::nozzle(), &RepairOptions::default()).unwrap()
}

/// Contacts at `a` and `b` with given outward normals, pose from the contacts.
pub fn grasp(a: [f64; 3], na: [f64; 3], b: [f64; 3], nb: [f64; 3]) -> Grasp {
    let contacts = [
        Contact::new(Point3::from(a), Vector3::from(na)),
        Contact::new(Point3::from(b), Vector3::from(nb)),
    ];
    Grasp {
        tip_pose: graspd_core::grasp::tip_pose_from_contacts(
            &contacts[0].point,
            &contacts[1].point,
        ),
        opening: (contacts[1].point - contacts[0].point).norm() + 0.01,
        contacts,
        normals_from: NormalsFrom::Input,
        warnings: vec![],
    }
}

/// The antipodal side grasp of the box across x at half height.
pub fn box_side_grasp() -> Grasp {
    grasp(
        [-0.025, 0.0, 0.03],
        [-1.0, 0.0, 0.0],
        [0.025, 0.0, 0.03],
        [1.0, 0.0, 0.0],
    )
}

/// The force problem of `g` with `cone`, torques about `reference`.
pub fn problem(g: &Grasp, cone: FrictionCone, reference: Point3<f64>) -> ForceProblem {
    ForceProblem::new(GraspMap::new(&g.contacts, cone.model, reference), cone)
}

/// A rigid motion from 6 numbers (rotation vector, translation).
pub fn motion(r: [f64; 3], t: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(t[0], t[1], t[2]),
        UnitQuaternion::from_scaled_axis(Vector3::from(r)),
    )
}

/// Ray-parity inside test (Möller–Trumbore along a fixed oblique direction), independent of
/// the crate's queries.
pub fn inside_by_parity(mesh: &Mesh, p: &Point3<f64>) -> bool {
    let dir = Vector3::new(0.5773, 0.5821, 0.5727).normalize();
    let v = mesh.vertices();
    let mut crossings = 0;
    for t in mesh.triangles() {
        let (a, b, c) = (v[t[0] as usize], v[t[1] as usize], v[t[2] as usize]);
        let (e1, e2) = (b - a, c - a);
        let q = dir.cross(&e2);
        let det = e1.dot(&q);
        if det.abs() < 1e-18 {
            continue;
        }
        let s = p - a;
        let u = s.dot(&q) / det;
        if !(0.0..=1.0).contains(&u) {
            continue;
        }
        let r = s.cross(&e1);
        let w = dir.dot(&r) / det;
        if w < 0.0 || u + w > 1.0 {
            continue;
        }
        if e2.dot(&r) / det > 0.0 {
            crossings += 1;
        }
    }
    crossings % 2 == 1
}

/// The Sawyer preset (the report's gripper), whose pads close tip poses.
pub fn sawyer() -> graspd_core::gripper::Gripper {
    graspd_core::gripper::Gripper::preset("sawyer").unwrap()
}

/// A GLB file read as a viewer reads it: the document parsed and validated by the `gltf`
/// crate, every buffer the file's own BIN chunk at least as long as the buffer declares, and
/// no images (graspd writes none). Returns the document and each buffer's bytes.
pub fn read_glb(bytes: &[u8]) -> (gltf::Document, Vec<Vec<u8>>) {
    let glb = gltf::Gltf::from_slice(bytes).expect("a valid glTF document");
    assert_eq!(glb.document.images().count(), 0, "graspd writes no images");
    let buffers = glb
        .document
        .buffers()
        .map(|b| {
            assert!(
                matches!(b.source(), gltf::buffer::Source::Bin),
                "buffer {} is not the GLB's BIN chunk",
                b.index()
            );
            let blob = glb.blob.clone().expect("a BIN chunk");
            assert!(
                blob.len() >= b.length(),
                "BIN chunk shorter than buffer {}",
                b.index()
            );
            blob
        })
        .collect();
    (glb.document, buffers)
}
