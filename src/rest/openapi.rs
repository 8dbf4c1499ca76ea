//! The OpenAPI 3.1 document of the REST API (`GET /openapi.json`), generated from the code:
//! the routes' `#[utoipa::path]` attributes and the `ToSchema` derives of the request and
//! response types.
//!
//! Every schema is derived on the type it describes: the core's (`PlanRequest`,
//! `ScoreSettings`, `GraspSpec`, `GraspScore`, `PlannedGrasp`, `MeshReport`, `Gripper`, ...;
//! the shapes serde hides from the derive are in [`graspd_core::schema`]) and the service layer's
//! (`ScoreRequest`, `MeshInfo`, `MeshPage`, `ScoreItem`, `ItemError`, `PlanSummary`,
//! `PlanStreamEvent`). This module adds the routes, the REST adapter's own types (query
//! enums, `Problem`, the one-document responses) and the tags.

use crate::service::{ItemError, MeshInfo, MeshPage, PlanStreamEvent, PlanSummary, ScoreItem};
use graspd_core::gripper::Gripper;
use utoipa::OpenApi;

/// The OpenAPI document.
#[derive(OpenApi)]
#[openapi(
    info(
        title = "graspd",
        description = "Grasp planning for parallel-jaw grippers: upload a mesh, score grasps on it, plan grasps for a gripper. \
            JSON field names are the protobuf field names (snake_case); request bodies also accept lowerCamelCase keys. \
            Every error is an RFC 9457 problem document (`application/problem+json`) whose `detail` says what to fix."
    ),
    paths(
        super::meshes::upload_mesh,
        super::meshes::list_meshes,
        super::meshes::get_mesh,
        super::meshes::get_mesh_geometry,
        super::meshes::delete_mesh,
        super::grasps::score_grasps,
        super::grasps::plan_grasps,
        super::ops::healthz,
        super::ops::readyz,
        super::ops::metrics,
        super::ops::openapi,
    ),
    components(schemas(
        Gripper,
        graspd_core::mesh::MeshFormat,
        graspd_core::mesh::Units,
        super::problem::Problem,
        MeshInfo,
        MeshPage,
        ScoreItem,
        ItemError,
        PlanSummary,
        PlanStreamEvent,
    )),
    tags(
        (name = "meshes", description = "Stored meshes (content-addressed)"),
        (name = "grasps", description = "Scoring and planning grasps on a stored mesh"),
        (name = "operations", description = "Health, readiness, metrics, this document"),
    )
)]
pub struct ApiDoc;

/// The document as JSON text (built once per router).
pub fn document_json() -> String {
    ApiDoc::openapi()
        .to_json()
        .unwrap_or_else(|e| format!("{{\"error\":\"cannot serialise the OpenAPI document: {e}\"}}"))
}
