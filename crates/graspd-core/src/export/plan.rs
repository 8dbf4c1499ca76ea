//! A plan as a glTF binary scene: the object, each grasp's contacts, and the gripper (fingers
//! at the pre-grasp opening and palm) at each planned pose, one node per grasp.

use crate::export::{write_glb, SceneBox, SceneGroup, SceneMesh, ScenePoint};
use crate::grasp::pose_from_matrix;
use crate::mesh::Mesh;
use crate::planner::PlanResult;
use nalgebra::Point3;

const PART_COLOURS: [[f32; 4]; 3] = [
    [0.85, 0.3, 0.2, 1.0],
    [0.2, 0.4, 0.85, 1.0],
    [0.5, 0.5, 0.5, 1.0],
];

/// Writes `plan` on `mesh` as GLB to `w`.
pub fn write_plan_glb(
    mesh: &Mesh,
    plan: &PlanResult,
    w: impl std::io::Write,
) -> std::io::Result<()> {
    let object = SceneMesh {
        name: mesh.name().unwrap_or("object"),
        vertices: mesh.vertices(),
        triangles: mesh.triangles(),
        color: [0.8, 0.75, 0.6, 1.0],
    };
    let mut groups = Vec::with_capacity(plan.grasps.len());
    for g in &plan.grasps {
        let pose = pose_from_matrix(&g.tip_pose)
            .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidInput, e.to_string()))?;
        let boxes = plan
            .gripper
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
    write_glb(&object, &groups, w)
}
