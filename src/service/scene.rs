//! `GET /v1/meshes/{id}/geometry` and a plan as a scene: GLB (glTF 2.0 binary) files for
//! viewers, the web viewer at `/` among them.

use super::plan::collect_plan;
use super::types::PlanCall;
use super::{MeshId, RequestContext, Service, ServiceError};
use crate::telemetry::Op;

/// The media type of a GLB file (RFC 6838 registration of glTF 2.0).
pub const GLB_MEDIA_TYPE: &str = "model/gltf-binary";

impl Service {
    /// A stored mesh's geometry as GLB: the welded, repaired mesh the metrics and the planner
    /// use (vertices in metres, the mesh frame), with its name; no grasps.
    pub async fn mesh_glb(
        &self,
        id: &MeshId,
        ctx: &RequestContext,
    ) -> Result<Vec<u8>, ServiceError> {
        let _ticket = self.admit()?;
        let mesh = self.mesh(id, ctx).await?;
        self.pool()
            .run(Op::Export, move || graspd_core::export::mesh_glb(&mesh))
            .await?
            .map_err(|e| ServiceError::internal(format!("the mesh's GLB: {e}")))
    }

    /// A plan as a GLB scene: [`Service::plan`] run to its summary, then the object with each
    /// planned grasp's gripper and contacts at its pose
    /// ([`graspd_core::export::plan_glb`]). The plan is seeded, so it is the plan the same
    /// request gets as JSON.
    pub async fn plan_glb(
        &self,
        call: PlanCall,
        ctx: &RequestContext,
    ) -> Result<Vec<u8>, ServiceError> {
        let id = call.mesh_id.clone();
        let (grasps, summary) = collect_plan(self.plan(call, ctx).await?).await?;
        let _ticket = self.admit()?;
        let mesh = self.mesh(&id, ctx).await?;
        self.pool()
            .run(Op::Export, move || {
                graspd_core::export::plan_glb(&mesh, &grasps, &summary.gripper)
            })
            .await?
            .map_err(|e| ServiceError::internal(format!("the plan's GLB: {e}")))
    }
}
