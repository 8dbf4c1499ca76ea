//! Operations routes: liveness, readiness, the Prometheus exposition and the OpenAPI
//! document.

use super::problem::Problem;
use super::AppState;
use crate::service::ServiceError;
use crate::telemetry::Format;
use axum::extract::State;
use axum::http::{header, HeaderMap, HeaderValue};
use axum::response::{IntoResponse, Response};
use axum::Json;
use serde::Serialize;

/// A health answer.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Status {
    /// `ok` (alive) or `ready` (taking traffic).
    #[schema(example = "ok")]
    pub status: &'static str,
}

/// Liveness: 200 while the process runs.
#[utoipa::path(
    get,
    path = "/healthz",
    tag = "operations",
    operation_id = "healthz",
    responses((status = 200, description = "The process is alive", body = Status))
)]
pub async fn healthz() -> Json<Status> {
    Json(Status { status: "ok" })
}

/// Readiness: 200 while the service takes traffic; 503 while starting or shutting down.
#[utoipa::path(
    get,
    path = "/readyz",
    tag = "operations",
    operation_id = "readyz",
    responses(
        (status = 200, description = "Ready", body = Status, example = json!({"status": "ready"})),
        (status = 503, description = "Not ready (starting up or shutting down)", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn readyz(State(app): State<AppState>) -> Result<Json<Status>, Problem> {
    if app.service.is_ready() {
        Ok(Json(Status { status: "ready" }))
    } else {
        Err(ServiceError::Unavailable {
            message: "not ready: the server is starting up or shutting down".into(),
        }
        .into())
    }
}

/// Metrics in the Prometheus text format 0.0.4 (OpenMetrics 1.0 when asked for): the
/// service's [`crate::telemetry::Telemetry`], whose module documentation lists every family.
///
/// Requests: `graspd_requests_total`, `graspd_request_duration_seconds`; store:
/// `graspd_meshes_stored`, `graspd_mesh_bytes_stored`, `graspd_store_up`; cache:
/// `graspd_cache_hits_total`, `graspd_cache_misses_total`, `graspd_cache_entries`,
/// `graspd_cache_bytes`, `graspd_mesh_parses_total`; compute pool:
/// `graspd_compute_jobs_in_flight`, `graspd_compute_jobs_total`,
/// `graspd_compute_jobs_panicked_total`, `graspd_compute_busy_seconds_total`,
/// `graspd_compute_admitted`, `graspd_compute_queued`, `graspd_compute_running`,
/// `graspd_compute_rejected_total`, `graspd_compute_op_seconds_total`,
/// `graspd_compute_threads`; `graspd_deadline_exceeded_total`, `graspd_ready`.
#[utoipa::path(
    get,
    path = "/metrics",
    tag = "operations",
    operation_id = "metrics",
    responses(
        (status = 200, description = "The metrics as of the scrape",
            content(
                (String = "text/plain; version=0.0.4"),
                (String = "application/openmetrics-text; version=1.0.0")
            )),
        (status = 500, description = "A bug", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn metrics(State(app): State<AppState>, headers: HeaderMap) -> Result<Response, Problem> {
    let format = Format::from_accept(headers.get(header::ACCEPT).and_then(|a| a.to_str().ok()));
    let text = app
        .service
        .telemetry()
        .render(&app.service, format)
        .await
        .map_err(|e| ServiceError::internal(format!("cannot encode the metrics: {e}")))?;
    Ok((
        [(
            header::CONTENT_TYPE,
            HeaderValue::from_static(format.content_type()),
        )],
        text,
    )
        .into_response())
}

/// This document: the OpenAPI 3.1 description of the REST API.
#[utoipa::path(
    get,
    path = "/openapi.json",
    tag = "operations",
    operation_id = "openapi",
    responses((status = 200, description = "The OpenAPI document", content_type = "application/json", body = Object))
)]
pub async fn openapi(State(app): State<AppState>) -> Response {
    (
        [(
            header::CONTENT_TYPE,
            HeaderValue::from_static("application/json"),
        )],
        app.openapi.clone(),
    )
        .into_response()
}
