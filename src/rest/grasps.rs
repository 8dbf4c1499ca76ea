//! `POST /v1/meshes/{id}/score` and `POST /v1/meshes/{id}/plan`: one JSON document, or an
//! NDJSON stream with `Accept: application/x-ndjson`.

use super::extract::{
    ndjson_error_line, ndjson_line, ndjson_lines, request_context, wants_ndjson, JsonBody,
    MeshIdPath, Query, TimeoutParams,
};
use super::problem::Problem;
use super::AppState;
use crate::planner::{PlanRequest, PlannedGrasp};
use crate::service::{
    PlanCall, PlanStreamEvent, PlanSummary, ScoreItem, ScoreRequest, ServiceError,
};
use axum::extract::State;
use axum::http::HeaderMap;
use axum::response::{IntoResponse, Response};
use axum::Json;
use futures::{StreamExt, TryStreamExt};
use serde::Serialize;

/// The body's request for the mesh `id` of the path: a body `mesh_id`, when given (not
/// empty), must equal it.
fn for_path(mut request: ScoreRequest, id: String) -> Result<ScoreRequest, ServiceError> {
    if !request.mesh_id.is_empty() && request.mesh_id != id {
        return Err(ServiceError::invalid(
            "mesh_id",
            format!(
                "the body names mesh {:?} but the path names {id:?}: omit mesh_id or make them equal",
                request.mesh_id
            ),
        ));
    }
    request.mesh_id = id;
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
        (status = 413, description = "Over a request limit (`max_grasps_per_request`, `max_samples`, `max_json_bytes`, `max_json_depth`): the detail names it and the value", body = Problem, content_type = "application/problem+json"),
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
    let mut results: Vec<ScoreItem> = items.try_collect().await?;
    results.sort_by_key(|r| r.index);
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
/// `summary`. Closing the connection cancels the plan.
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
                (PlanStreamEvent = "application/x-ndjson")
            )),
        (status = 400, description = "A malformed request: the problem's `field` names the offending value", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such mesh", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Over a request limit (`max_candidates`, `max_samples`, `max_json_bytes`, `max_json_depth`): the detail names it and the value", body = Problem, content_type = "application/problem+json"),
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
        // A plan stream ends with its summary, or with a line `{"error": problem}` (its
        // deadline passed, or the planner failed); one that ends with neither is aborted,
        // so the client sees a truncated response.
        let mut ended = false;
        let lines = events
            .map(Some)
            .chain(futures::stream::once(async { None }))
            .filter_map(move |e| {
                let line = match e {
                    Some(Ok(e)) => {
                        ended |= matches!(e, PlanStreamEvent::Summary(_));
                        Some(ndjson_line(&e))
                    }
                    Some(Err(e)) => {
                        ended = true;
                        Some(ndjson_error_line(e, &instance))
                    }
                    None if ended => None,
                    None => {
                        tracing::error!("a plan stream ended without a summary");
                        Some(Err(std::io::Error::other(
                            "the plan ended without a summary",
                        )))
                    }
                };
                futures::future::ready(line)
            });
        return Ok(ndjson_lines(lines));
    }
    let mut grasps = Vec::new();
    let mut summary = None;
    let mut events = events;
    while let Some(e) = events.next().await {
        match e? {
            PlanStreamEvent::Progress { .. } => {}
            PlanStreamEvent::Grasp(g) => grasps.push(*g),
            PlanStreamEvent::Summary(s) => summary = Some(*s),
        }
    }
    let summary = summary.ok_or_else(|| {
        ServiceError::internal(
            "the plan ended without a summary (the planner failed; see the server log)",
        )
    })?;
    Ok(Json(PlanResponse { grasps, summary }).into_response())
}
