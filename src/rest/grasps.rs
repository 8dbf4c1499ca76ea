//! `POST /v1/meshes/{id}/score` and `POST /v1/meshes/{id}/plan`: one JSON document, or an
//! NDJSON stream with `Accept: application/x-ndjson`.

use super::extract::{
    glb_response, ndjson_error_line, ndjson_line, ndjson_lines, request_context, wants_glb,
    wants_ndjson, JsonBody, MeshIdPath, Query, TimeoutParams,
};
use super::openapi::Binary;
use super::problem::Problem;
use super::AppState;
use crate::service::{
    collect_plan, collect_scores, MeshId, PlanCall, PlanStreamEvent, PlanSummary, ScoreItem,
    ScoreRequest, ServiceError,
};
use axum::extract::State;
use axum::http::HeaderMap;
use axum::response::{IntoResponse, Response};
use axum::Json;
use futures::StreamExt;
use graspd_core::planner::{PlanRequest, PlannedGrasp};
use serde::Serialize;

/// The body's request for the mesh `id` of the path: a body `mesh_id`, when given (not
/// empty), must equal it.
fn for_path(mut request: ScoreRequest, id: MeshId) -> Result<ScoreRequest, ServiceError> {
    if let Some(body) = request.mesh_id.as_ref().filter(|b| **b != id) {
        return Err(ServiceError::invalid(
            "mesh_id",
            format!(
                "the body names mesh {:?} but the path names {:?}: omit mesh_id or make them equal",
                body.as_str(),
                id.as_str()
            ),
        ));
    }
    request.mesh_id = Some(id);
    Ok(request)
}

/// The scores of a batch, in request order.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct ScoreResponse {
    /// One item per grasp, sorted by `index`: its scores, or why it could not be scored.
    pub results: Vec<ScoreItem>,
}

/// Scores grasps on a stored mesh.
///
/// Each grasp is two contact points (normals given or read from the mesh) or a gripper tip
/// pose with an opening width. A grasp that cannot be resolved gets an `error` item; the
/// others are still scored. With `Accept: application/x-ndjson` the items are streamed as
/// they finish (not in request order; each carries its `index`).
#[utoipa::path(
    post,
    path = "/v1/meshes/{id}/score",
    tag = "grasps",
    operation_id = "score_grasps",
    params(("id" = String, Path, description = "Mesh id (32 lowercase hex digits)"), TimeoutParams),
    request_body(content = ScoreRequest, content_type = "application/json",
        description = "Grasps and settings; keys may also be lowerCamelCase"),
    responses(
        (status = 200, description = "The scores: one JSON document, or with `Accept: application/x-ndjson` one ScoreItem per line as each finishes",
            content(
                (ScoreResponse = "application/json"),
                (ScoreItem = "application/x-ndjson")
            )),
        (status = 400, description = "A malformed request: the problem's `field` names the offending value", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such mesh", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Over a request limit (`max_grasps_per_request`, `max_samples`, `max_json_bytes`, `max_json_depth`, `max_json_values`): the detail names it and the value", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "The body is not `application/json`", body = Problem, content_type = "application/problem+json"),
        (status = 429, description = "The compute pool is full (`max_queue`): retry after `Retry-After` seconds", body = Problem, content_type = "application/problem+json"),
        (status = 504, description = "The deadline (`timeout_ms` or the server's default) passed", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "The mesh store is unavailable", body = Problem, content_type = "application/problem+json"),
        (status = 500, description = "A bug", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn score_grasps(
    State(app): State<AppState>,
    MeshIdPath(id): MeshIdPath,
    Query(q): Query<TimeoutParams>,
    headers: HeaderMap,
    JsonBody(request): JsonBody<ScoreRequest>,
) -> Result<Response, Problem> {
    let ctx = request_context(&headers, q.timeout_ms.as_deref())?;
    let instance = format!("/v1/meshes/{id}/score");
    let items = app.service.score(for_path(request, id)?, &ctx).await?;
    if wants_ndjson(&headers) {
        // A failed stream (its deadline passed) ends with a line `{"error": problem}`.
        let lines = items.map(move |item| match item {
            Ok(item) => ndjson_line(&item),
            Err(e) => ndjson_error_line(e, &instance),
        });
        return Ok(ndjson_lines(lines));
    }
    let results = collect_scores(items).await?;
    Ok(Json(ScoreResponse { results }).into_response())
}

/// A whole plan as one document.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct PlanResponse {
    /// The planned grasps, best first (rank 1, 2, ...).
    pub grasps: Vec<PlannedGrasp>,
    /// Counts, timings, the gripper used and, when there are no grasps, why.
    pub summary: PlanSummary,
}

/// Plans grasps on a stored mesh.
///
/// The body is the planner's request: every field is optional (defaults: the Sawyer
/// gripper, 1000 antipodal candidates ranked by robust force closure, the top 5). With
/// `Accept: application/x-ndjson` the plan is streamed as it runs, one event per line:
/// `progress` events, each `grasp` as soon as it is final (rank 1 first), then one
/// `summary`. Closing the connection cancels the plan. With `Accept: model/gltf-binary` the
/// answer is the plan as a GLB scene (the object, and each grasp's gripper and contacts at
/// its pose): the plan is seeded, so it is the plan of the same request as JSON.
#[utoipa::path(
    post,
    path = "/v1/meshes/{id}/plan",
    tag = "grasps",
    operation_id = "plan_grasps",
    params(("id" = String, Path, description = "Mesh id (32 lowercase hex digits)"), TimeoutParams),
    request_body(content = PlanRequest, content_type = "application/json",
        description = "Plan parameters (all optional; an empty body plans with the defaults); keys may also be lowerCamelCase"),
    responses(
        (status = 200, description = "The plan: one JSON document, or with `Accept: application/x-ndjson` one PlanStreamEvent per line as the planner goes",
            content(
                (PlanResponse = "application/json"),
                (PlanStreamEvent = "application/x-ndjson"),
                (inline(Binary) = "model/gltf-binary")
            )),
        (status = 400, description = "A malformed request: the problem's `field` names the offending value", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such mesh", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Over a request limit (`max_candidates`, `max_samples`, `max_json_bytes`, `max_json_depth`, `max_json_values`): the detail names it and the value", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "The body is not `application/json`", body = Problem, content_type = "application/problem+json"),
        (status = 429, description = "The compute pool is full (`max_queue`): retry after `Retry-After` seconds", body = Problem, content_type = "application/problem+json"),
        (status = 504, description = "The deadline (`timeout_ms` or the server's default) passed", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "The mesh store is unavailable", body = Problem, content_type = "application/problem+json"),
        (status = 500, description = "A bug (e.g. the plan ended without a summary)", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn plan_grasps(
    State(app): State<AppState>,
    MeshIdPath(id): MeshIdPath,
    Query(q): Query<TimeoutParams>,
    headers: HeaderMap,
    JsonBody(request): JsonBody<PlanRequest>,
) -> Result<Response, Problem> {
    let ctx = request_context(&headers, q.timeout_ms.as_deref())?;
    let instance = format!("/v1/meshes/{id}/plan");
    if wants_glb(&headers) {
        let filename = format!("plan-{id}.glb");
        let call = PlanCall {
            mesh_id: id,
            request,
        };
        return Ok(glb_response(
            app.service.plan_glb(call, &ctx).await?,
            &filename,
        ));
    }
    let events = app
        .service
        .plan(
            PlanCall {
                mesh_id: id,
                request,
            },
            &ctx,
        )
        .await?;
    if wants_ndjson(&headers) {
        // The stream ends with its summary or one error (the service's guarantee): an error
        // is a last line `{"error": problem}`.
        let lines = events.map(move |e| match e {
            Ok(e) => ndjson_line(&e),
            Err(e) => ndjson_error_line(e, &instance),
        });
        return Ok(ndjson_lines(lines));
    }
    let (grasps, summary) = collect_plan(events).await?;
    Ok(Json(PlanResponse { grasps, summary }).into_response())
}
