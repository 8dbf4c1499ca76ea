//! `/v1/meshes`: upload (streamed), list, get, delete.

use super::extract::{
    body_error, drain, glb_response, request_context, MeshIdPath, Query, TimeoutParams,
};
use super::openapi::Binary;
use super::problem::Problem;
use super::AppState;
use crate::service::{ListMeshesRequest, MeshInfo, MeshPage, UploadMeta};
use axum::body::Body;
use axum::extract::State;
use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;
use futures::StreamExt;
use graspd_core::mesh::{MeshFormat, Units};
use serde::Deserialize;

/// The schema of `?format=`: a [`MeshFormat`] name, or `auto` (detect from the content; the
/// name's extension breaks ties).
fn format_choice() -> utoipa::openapi::schema::Object {
    let names = std::iter::once(MeshFormat::AUTO).chain(MeshFormat::ALL.map(MeshFormat::name));
    utoipa::openapi::schema::ObjectBuilder::new()
        .schema_type(utoipa::openapi::schema::Type::String)
        .enum_values(Some(names))
        .default(Some(MeshFormat::AUTO.into()))
        .build()
}

/// The query of `POST /v1/meshes` (the service's `UploadMeta`).
#[derive(Debug, Default, Deserialize, utoipa::IntoParams)]
#[serde(default, deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct UploadParams {
    /// How to read the bytes: `obj`, `stl`, `ply`, `off` or `auto` (default).
    #[param(schema_with = format_choice)]
    pub format: Option<String>,
    /// Unit of the file's coordinates (converted to metres): `m` (default), `mm`, `cm`, `in`.
    #[param(value_type = Option<Units>)]
    pub units: Option<String>,
    /// A display name, e.g. the file name (its extension breaks format-detection ties).
    pub name: Option<String>,
    /// Deadline of the upload's parse (ms, a positive integer); the server's default
    /// timeout applies when absent. Past it the answer is 504.
    #[param(value_type = Option<u64>, minimum = 1)]
    pub timeout_ms: Option<String>,
}

/// Uploads a mesh file.
///
/// The body is the file's bytes, streamed to the store (at most `max_mesh_bytes`). The
/// mesh is parsed once to validate it and compute its report. Content-addressed and
/// idempotent: the same bytes with the same format and units get the same id, and
/// uploading them again returns the stored mesh. Both answer 200 with the mesh and its
/// `Location`.
#[utoipa::path(
    post,
    path = "/v1/meshes",
    tag = "meshes",
    operation_id = "upload_mesh",
    params(UploadParams),
    request_body(
        description = "The mesh file's bytes (OBJ, STL, PLY or OFF), streamed; any Content-Type but a multipart form is accepted",
        content = inline(Binary), content_type = "application/octet-stream"
    ),
    responses(
        (status = 200, description = "The mesh is stored (now, or already by an earlier upload of the same bytes and options)",
            body = MeshInfo,
            headers(("Location" = String, description = "`/v1/meshes/{id}`"))),
        (status = 400, description = "A malformed query parameter (`format`, `units`, `name`, or an unknown one)", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "The file exceeds `max_mesh_bytes`, `max_triangles` or `max_vertices`", body = Problem, content_type = "application/problem+json"),
        (status = 429, description = "The compute pool is full (`max_queue`): retry after `Retry-After` seconds", body = Problem, content_type = "application/problem+json"),
        (status = 504, description = "The deadline (`timeout_ms` or the server's default) passed before the mesh was parsed", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "The body is a multipart form (`curl -F`): send the file's own bytes (`curl --data-binary @FILE`)", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "The bytes are not a usable mesh (empty, wrong format, unparsable, degenerate)", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "The mesh store is unavailable", body = Problem, content_type = "application/problem+json"),
        (status = 507, description = "The mesh store's disk is full (the free space is named): nothing was stored", body = Problem, content_type = "application/problem+json"),
        (status = 500, description = "A bug", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn upload_mesh(
    State(app): State<AppState>,
    Query(q): Query<UploadParams>,
    headers: axum::http::HeaderMap,
    body: Body,
) -> Result<Response, Problem> {
    let ctx = request_context(&headers, q.timeout_ms.as_deref())?;
    let mut chunks = body
        .into_data_stream()
        .map(|chunk| chunk.map_err(body_error));
    let multipart = headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| {
            v.trim_start()
                .to_ascii_lowercase()
                .starts_with("multipart/")
        });
    if multipart {
        drain(&mut chunks).await;
        return Err(Problem::multipart_upload());
    }
    let stored = match UploadMeta::parse(q.name, q.format.as_deref(), q.units.as_deref()) {
        Ok(meta) => app.service.upload_mesh(meta, &mut chunks, &ctx).await,
        Err(e) => Err(e),
    };
    let info = match stored {
        Ok(info) => info,
        Err(e) => {
            // The service may stop reading early (too large, not a mesh, a bad query):
            // let the client finish sending so that it reads the problem document.
            drain(&mut chunks).await;
            return Err(e.into());
        }
    };
    let location = format!("/v1/meshes/{}", info.id);
    Ok(([(header::LOCATION, location)], Json(info)).into_response())
}

/// The query of `GET /v1/meshes` (the service's `ListMeshesRequest`).
#[derive(Debug, Default, Deserialize, utoipa::IntoParams)]
#[serde(default, deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct ListParams {
    /// Meshes per page (default 100, at most 1000).
    #[param(minimum = 1, maximum = 1000)]
    pub page_size: Option<u32>,
    /// `next_page_token` of the previous page (empty or absent: the first page).
    pub page_token: Option<String>,
    /// Only meshes with this display name.
    pub name: Option<String>,
}

/// Lists stored meshes, in id order, a page at a time.
#[utoipa::path(
    get,
    path = "/v1/meshes",
    tag = "meshes",
    operation_id = "list_meshes",
    params(ListParams),
    responses(
        (status = 200, description = "A page of meshes; `next_page_token` is empty on the last page", body = MeshPage),
        (status = 400, description = "A malformed query parameter", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "The mesh store is unavailable", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn list_meshes(
    State(app): State<AppState>,
    Query(q): Query<ListParams>,
) -> Result<Response, Problem> {
    let page = app
        .service
        .list_meshes(&ListMeshesRequest {
            page_size: q.page_size,
            page_token: q.page_token,
            name: q.name,
        })
        .await?;
    Ok(Json(page).into_response())
}

/// A stored mesh's metadata and report.
#[utoipa::path(
    get,
    path = "/v1/meshes/{id}",
    tag = "meshes",
    operation_id = "get_mesh",
    params(("id" = String, Path, description = "Mesh id (32 lowercase hex digits)")),
    responses(
        (status = 200, description = "The mesh", body = MeshInfo),
        (status = 400, description = "Not a mesh id", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such mesh", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "The mesh store is unavailable", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn get_mesh(
    State(app): State<AppState>,
    MeshIdPath(id): MeshIdPath,
) -> Result<Response, Problem> {
    Ok(Json(app.service.get_mesh(&id).await?).into_response())
}

/// A stored mesh's geometry as a GLB file (glTF 2.0 binary).
///
/// The welded, repaired mesh the metrics and the planner use: vertices in metres in the
/// mesh frame (the file's own axes), triangles wound outward where the mesh is closed.
/// The web viewer draws it; any glTF viewer opens it.
#[utoipa::path(
    get,
    path = "/v1/meshes/{id}/geometry",
    tag = "meshes",
    operation_id = "get_mesh_geometry",
    params(("id" = String, Path, description = "Mesh id (32 lowercase hex digits)"), TimeoutParams),
    responses(
        (status = 200, description = "The mesh as GLB", body = inline(Binary), content_type = "model/gltf-binary"),
        (status = 400, description = "Not a mesh id", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such mesh", body = Problem, content_type = "application/problem+json"),
        (status = 429, description = "The compute pool is full (`max_queue`): retry after `Retry-After` seconds", body = Problem, content_type = "application/problem+json"),
        (status = 504, description = "The deadline (`timeout_ms` or the server's default) passed", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "The mesh store is unavailable", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn get_mesh_geometry(
    State(app): State<AppState>,
    MeshIdPath(id): MeshIdPath,
    Query(q): Query<TimeoutParams>,
    headers: axum::http::HeaderMap,
) -> Result<Response, Problem> {
    let ctx = request_context(&headers, q.timeout_ms.as_deref())?;
    let bytes = app.service.mesh_glb(&id, &ctx).await?;
    Ok(glb_response(bytes, &format!("mesh-{id}.glb")))
}

/// Deletes a stored mesh.
#[utoipa::path(
    delete,
    path = "/v1/meshes/{id}",
    tag = "meshes",
    operation_id = "delete_mesh",
    params(("id" = String, Path, description = "Mesh id (32 lowercase hex digits)")),
    responses(
        (status = 204, description = "Deleted"),
        (status = 400, description = "Not a mesh id", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such mesh", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "The mesh store is unavailable", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn delete_mesh(
    State(app): State<AppState>,
    MeshIdPath(id): MeshIdPath,
) -> Result<StatusCode, Problem> {
    app.service.delete_mesh(&id).await?;
    Ok(StatusCode::NO_CONTENT)
}
