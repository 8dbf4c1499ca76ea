//! The REST adapter of `graspd serve` (axum): thin handlers over the [`Service`], JSON with
//! the proto's field names, RFC 9457 problem documents for every error, the Prometheus
//! exposition of [`crate::telemetry`] and an OpenAPI 3.1 document generated from the code.
//!
//! | route | answer |
//! | --- | --- |
//! | `POST /v1/meshes?format=&units=&name=` | the raw file bytes, streamed into the store → 200 `MeshInfo` + `Location` |
//! | `GET /v1/meshes?page_size=&page_token=&name=` | 200 `MeshPage` |
//! | `GET /v1/meshes/{id}` | 200 `MeshInfo` |
//! | `DELETE /v1/meshes/{id}` | 204 |
//! | `GET /v1/meshes/{id}/geometry` | 200 the mesh as GLB (`model/gltf-binary`) |
//! | `POST /v1/meshes/{id}/score` | 200 `{"results": [ScoreItem]}`, or NDJSON `ScoreItem`s |
//! | `POST /v1/meshes/{id}/plan` | 200 `{"grasps": [...], "summary": {...}}`, NDJSON `PlanStreamEvent`s, or a GLB scene |
//! | `GET /`, `GET /ui/{file}` | the web viewer ([`ui`]) |
//! | `GET /healthz`, `GET /readyz` | 200 / 503 |
//! | `GET /metrics` | Prometheus text 0.0.4 (OpenMetrics 1.0 when `Accept` asks for it) |
//! | `GET /openapi.json` | the OpenAPI document |
//!
//! NDJSON streams are chosen with `Accept: application/x-ndjson`; closing the connection
//! drops the service stream, which stops the computation behind it.

pub mod extract;
pub mod grasps;
pub mod json;
pub mod meshes;
pub mod openapi;
pub mod ops;
pub mod problem;
pub mod ui;

use crate::service::Service;
use axum::extract::DefaultBodyLimit;
use axum::http::{Method, Uri};
use axum::routing::{get, post};
use axum::Router;

/// What the handlers share.
#[derive(Clone)]
pub struct AppState {
    /// The service (with its telemetry, which `/metrics` renders).
    pub service: Service,
    /// The OpenAPI document, serialised once.
    pub openapi: axum::body::Bytes,
}

/// The HTTP router.
pub fn router(service: Service) -> Router {
    let state = AppState {
        service,
        openapi: openapi::document_json().into(),
    };
    let api = Router::new()
        .route(
            "/v1/meshes",
            // The upload streams its body into the service, which enforces `max_mesh_bytes`.
            post(meshes::upload_mesh)
                .layer(DefaultBodyLimit::disable())
                .get(meshes::list_meshes),
        )
        .route(
            "/v1/meshes/{id}",
            get(meshes::get_mesh).delete(meshes::delete_mesh),
        )
        .route("/v1/meshes/{id}/geometry", get(meshes::get_mesh_geometry))
        .route("/v1/meshes/{id}/score", post(grasps::score_grasps))
        .route("/v1/meshes/{id}/plan", post(grasps::plan_grasps))
        .route("/healthz", get(ops::healthz))
        .route("/readyz", get(ops::readyz))
        .route("/metrics", get(ops::metrics))
        .route("/openapi.json", get(ops::openapi))
        .route("/", get(ui::asset))
        .route("/ui/{*file}", get(ui::asset))
        // The route template, the `route` label of the requests `crate::middleware` counts.
        .route_layer(axum::middleware::from_fn(crate::middleware::matched_path))
        .fallback(no_route)
        .with_state(state);
    // The problem middleware wraps the whole API (not each route), so that it sees the
    // router's own answers complete (a 405 with its `Allow` header).
    Router::new()
        .fallback_service(api)
        .layer(axum::middleware::from_fn(problem::problem_documents))
        .layer(tower_http::trace::TraceLayer::new_for_http())
}

async fn no_route(method: Method, uri: Uri) -> problem::Problem {
    problem::Problem::no_route(&method, uri.path())
}
