//! A plan as a glTF binary scene: the object, each grasp's contacts, and the gripper (fingers
//! at the pre-grasp opening and palm) at each planned pose, one node per grasp.

use crate::export::{to_glb, SceneBox, SceneGroup, SceneMesh, ScenePoint};
use crate::grasp::pose_from_matrix;
use crate::gripper::Gripper;
use crate::mesh::Mesh;
use crate::planner::{PlanResult, PlannedGrasp};
use nalgebra::Point3;

const PART_COLOURS: [[f32; 4]; 3] = [
    [0.85, 0.3, 0.2, 1.0],
    [0.2, 0.4, 0.85, 1.0],
    [0.5, 0.5, 0.5, 1.0],
];

/// The object of a scene: the welded mesh in metres, in the mesh frame, with its name.
fn object(mesh: &Mesh) -> SceneMesh<'_> {
    SceneMesh {
        name: mesh.name().unwrap_or("object"),
        vertices: mesh.vertices(),
        triangles: mesh.triangles(),
        color: [0.8, 0.75, 0.6, 1.0],
    }
}

/// The GLB scene of `mesh` alone (the [`plan_glb`] of no grasps, without a gripper).
///
/// # Errors
/// A mesh over the GLB format's 4 GiB.
pub fn mesh_glb(mesh: &Mesh) -> std::io::Result<Vec<u8>> {
    to_glb(&object(mesh), &[])
}

/// Writes `plan` on `mesh` as GLB to `w` ([`plan_glb`] of its grasps and gripper).
///
/// # Errors
/// As [`plan_glb`], plus any error of `w`.
pub fn write_plan_glb(
    mesh: &Mesh,
    plan: &PlanResult,
    mut w: impl std::io::Write,
) -> std::io::Result<()> {
    w.write_all(&plan_glb(mesh, &plan.grasps, &plan.gripper)?)
}

/// The GLB scene of planned `grasps` on `mesh` with `gripper` (the plan's gripper): the
/// object (the welded mesh, metres, the mesh frame), then per grasp a node at its tip pose
/// holding the fingers at its pre-grasp opening, the palm and its contacts. With no grasps
/// it is the object alone.
///
/// # Errors
/// `InvalidInput` for a tip pose that is not a rigid transform; a scene over the GLB
/// format's 4 GiB.
pub fn plan_glb(
    mesh: &Mesh,
    grasps: &[PlannedGrasp],
    gripper: &Gripper,
) -> std::io::Result<Vec<u8>> {
    let object = object(mesh);
    let mut groups = Vec::with_capacity(grasps.len());
    for g in grasps {
        let pose = pose_from_matrix(&g.tip_pose)
            .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidInput, e.to_string()))?;
        let boxes = gripper
            .boxes(g.opening, 0.0)
            .iter()
            .enumerate()
            .map(|(k, b)| SceneBox {
                name: format!("grasp {} {:?}", g.rank, b.part),
                pose: b.centre,
                half_extents: b.half_extents,
                color: PART_COLOURS[k.min(2)],
            })
            .collect();
        let points = g
            .contacts
            .iter()
            .enumerate()
            .map(|(k, c)| ScenePoint {
                name: format!("grasp {} contact {k}", g.rank),
                position: Point3::from(*c),
                radius: 0.002,
                color: [0.1, 0.8, 0.2, 1.0],
            })
            .collect();
        groups.push(SceneGroup {
            name: format!("grasp {}", g.rank),
            pose: Some(pose),
            boxes,
            points,
        });
    }
    to_glb(&object, &groups)
}
