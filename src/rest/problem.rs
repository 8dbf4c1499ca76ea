//! Errors as HTTP: a [`ServiceError`] (and the router's own failures: unknown route, wrong
//! method, wrong content type) as an RFC 9457 problem document (`application/problem+json`)
//! with the status of its row of the [`ErrorKind`] table.
//!
//! A [`Problem`] response carries the document in its extensions too; the
//! [`problem_documents`] middleware fills in `instance` (the request path, which an error
//! value does not know) and turns any other error response that is not yet a problem
//! document (axum's 405, a future layer's plain-text error) into one, so that EVERY error
//! response of the REST API is `application/problem+json`.

use crate::service::{ErrorKind, ServiceError};
use axum::body::Body;
use axum::extract::Request;
use axum::http::{header, HeaderValue, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use serde::Serialize;

/// The media type of problem documents.
pub const PROBLEM_JSON: &str = "application/problem+json";

/// Prefix of every problem `type` URI; the last segment is the error kind.
pub const TYPE_PREFIX: &str = "https://graspd.dev/problems/";

/// An RFC 9457 problem document: what went wrong, for a person (`detail` says what to fix)
/// and for a program (`type`, `status`, `field`).
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
#[schema(example = json!({
    "type": "https://graspd.dev/problems/invalid_argument",
    "title": "Invalid argument",
    "status": 400,
    "detail": "settings.muu: unknown field `muu`, expected one of `metrics`, `mu`, ... at line 1 column 28",
    "instance": "/v1/meshes/0123456789abcdef0123456789abcdef/score",
    "field": "settings.muu"
}))]
pub struct Problem {
    /// `https://graspd.dev/problems/<kind>`, the kind's name (`invalid_argument`,
    /// `not_found`, ...: see `ErrorKind`).
    #[serde(rename = "type")]
    #[schema(rename = "type")]
    pub type_uri: String,
    /// A short summary of the kind of problem.
    pub title: String,
    /// The HTTP status code.
    pub status: u16,
    /// What is wrong and how to fix it.
    pub detail: String,
    /// The request path.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub instance: Option<String>,
    /// The offending request field as a JSON path (`settings.mu`, `grasps[3].contacts`),
    /// when one field is to blame.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub field: Option<String>,
    /// `Retry-After` (seconds), for 429.
    #[serde(skip)]
    #[schema(ignore)]
    pub retry_after_s: Option<u64>,
}

impl Problem {
    /// A problem of `kind` (its `type`, `title` and `status` from the kind's row).
    pub fn new(kind: ErrorKind, detail: impl Into<String>) -> Self {
        let codes = kind.codes();
        Self::with_status(codes.http, codes.name, codes.title, detail)
    }

    /// A problem of a kind outside the table (a status no [`ErrorKind`] has).
    fn with_status(
        status: StatusCode,
        kind: &str,
        title: impl Into<String>,
        detail: impl Into<String>,
    ) -> Self {
        Self {
            type_uri: format!("{TYPE_PREFIX}{kind}"),
            title: title.into(),
            status: status.as_u16(),
            detail: detail.into(),
            instance: None,
            field: None,
            retry_after_s: None,
        }
    }

    /// 404 for a path no route serves.
    pub fn no_route(method: &axum::http::Method, path: &str) -> Self {
        Self::new(
            ErrorKind::NotFound,
            format!("no route for {method} {path}: the API is described at /openapi.json"),
        )
    }

    /// 415 for a request body that is not JSON.
    pub fn unsupported_media_type(got: Option<&str>) -> Self {
        let got = got.map_or_else(
            || "no Content-Type was given".to_string(),
            |g| format!("got {g:?}"),
        );
        Self::new(
            ErrorKind::UnsupportedMediaType,
            format!("send the request body as JSON with Content-Type: application/json ({got})"),
        )
    }

    /// 415 for a mesh upload sent as a multipart form (`curl -F`) instead of the file's bytes.
    pub fn multipart_upload() -> Self {
        Self::new(
            ErrorKind::UnsupportedMediaType,
            "send the mesh file's own bytes as the body, not a multipart form: \
             curl --data-binary @FILE (not -F file=@FILE)",
        )
    }

    /// A problem for an error response that is not one yet (`detail` from its body, if any).
    fn from_status(
        status: StatusCode,
        method: &str,
        path: &str,
        body: &str,
        allow: Option<&str>,
    ) -> Self {
        let kind = ErrorKind::from_http_status(status);
        let title = status.canonical_reason().unwrap_or("Error");
        let body = body.trim();
        let detail = if status == StatusCode::METHOD_NOT_ALLOWED {
            match allow.filter(|a| !a.is_empty()) {
                Some(a) => format!("{path} does not accept {method}; it accepts {a}"),
                None => format!("{path} does not accept {method}"),
            }
        } else if body.is_empty() {
            format!("{title} ({method} {path})")
        } else {
            body.to_string()
        };
        match kind {
            Some(kind) => Self::new(kind, detail),
            None => {
                let name = title.to_ascii_lowercase().replace([' ', '-'], "_");
                Self::with_status(status, &name, title, detail)
            }
        }
    }

    fn status_code(&self) -> StatusCode {
        StatusCode::from_u16(self.status).unwrap_or(StatusCode::INTERNAL_SERVER_ERROR)
    }

    fn body(&self) -> bytes::Bytes {
        serde_json::to_vec(self)
            .unwrap_or_else(|_| b"{}".to_vec())
            .into()
    }
}

impl From<ServiceError> for Problem {
    fn from(e: ServiceError) -> Self {
        let mut p = Problem::new(e.kind(), e.to_string());
        p.field = e.field().map(str::to_string);
        p.retry_after_s = e.retry_after().map(|d| d.as_secs().max(1));
        p
    }
}

impl Problem {
    /// The response: the document as the body, its status, `Content-Type`, `Retry-After`
    /// (429) and `WWW-Authenticate` (401); the problem itself in the extensions.
    fn into_http(self) -> axum::http::Response<bytes::Bytes> {
        let status = self.status_code();
        let mut res = axum::http::Response::new(self.body());
        *res.status_mut() = status;
        let h = res.headers_mut();
        h.insert(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_JSON));
        if let Some(s) = self.retry_after_s {
            h.insert(header::RETRY_AFTER, HeaderValue::from(s));
        }
        if status == StatusCode::UNAUTHORIZED {
            h.insert(header::WWW_AUTHENTICATE, HeaderValue::from_static("Bearer"));
        }
        res.extensions_mut().insert(self);
        res
    }
}

impl IntoResponse for Problem {
    fn into_response(self) -> Response {
        self.into_http().map(Body::from)
    }
}

/// The REST answer to a request for `path` that failed with `e`: the
/// [`crate::middleware::ErrorRenderers::http`] of the tower layer.
pub fn render(path: &str, e: ServiceError) -> axum::http::Response<bytes::Bytes> {
    let mut problem = Problem::from(e);
    problem.instance = Some(path.to_string());
    problem.into_http()
}

impl IntoResponse for ServiceError {
    fn into_response(self) -> Response {
        Problem::from(self).into_response()
    }
}

/// Largest error body read back to turn it into a problem document.
const MAX_ERROR_BODY: usize = 64 * 1024;

/// Middleware: every error response becomes a problem document with `instance` set to the
/// request path. Success responses (and their streams) pass through untouched.
pub async fn problem_documents(req: Request, next: Next) -> Response {
    let path = req.uri().path().to_string();
    let method = req.method().clone();
    let (mut parts, body) = next.run(req).await.into_parts();
    let mut problem = match parts.extensions.remove::<Problem>() {
        Some(p) => p,
        None if parts.status.is_client_error() || parts.status.is_server_error() => {
            let text = axum::body::to_bytes(body, MAX_ERROR_BODY)
                .await
                .map(|b| String::from_utf8_lossy(&b).into_owned())
                .unwrap_or_default();
            let allow = parts
                .headers
                .get(header::ALLOW)
                .and_then(|a| a.to_str().ok());
            let p = Problem::from_status(parts.status, method.as_str(), &path, &text, allow);
            parts
                .headers
                .insert(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_JSON));
            p
        }
        None => return Response::from_parts(parts, body),
    };
    problem.instance = Some(path);
    let path = problem.instance.as_deref().unwrap_or_default();
    if problem.status >= 500 {
        tracing::error!(%method, path, status = problem.status, detail = %problem.detail, "request failed");
    } else {
        tracing::debug!(%method, path, status = problem.status, detail = %problem.detail, "request rejected");
    }
    parts.headers.remove(header::CONTENT_LENGTH);
    let body = Body::from(problem.body());
    parts.extensions.insert(problem);
    Response::from_parts(parts, body)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn every_kind_maps_to_its_status() {
        let cases = [
            (ServiceError::invalid("settings.mu", "must be > 0"), 400),
            (
                ServiceError::InvalidMesh {
                    message: "x".into(),
                },
                422,
            ),
            (
                ServiceError::TooLarge {
                    limit: "max_mesh_bytes".into(),
                    value: 2,
                    max: 1,
                },
                413,
            ),
            (
                ServiceError::NotFound {
                    what: "mesh",
                    id: "a".into(),
                },
                404,
            ),
            (
                ServiceError::Overloaded {
                    message: "busy".into(),
                    retry_after: Duration::from_millis(2500),
                },
                429,
            ),
            (
                ServiceError::DeadlineExceeded {
                    elapsed: Duration::from_secs(1),
                },
                504,
            ),
            (ServiceError::Cancelled, 499),
            (
                ServiceError::Unavailable {
                    message: "x".into(),
                },
                503,
            ),
            (
                ServiceError::Unauthenticated {
                    message: "x".into(),
                },
                401,
            ),
            (ServiceError::internal("x"), 500),
        ];
        for (e, status) in cases {
            let kind = e.kind().name();
            let detail = e.to_string();
            let field = e.field().map(str::to_string);
            let res = e.into_response();
            assert_eq!(res.status().as_u16(), status, "{kind}");
            assert_eq!(res.headers()[header::CONTENT_TYPE], PROBLEM_JSON);
            let p = res.extensions().get::<Problem>().unwrap();
            assert_eq!(p.type_uri, format!("{TYPE_PREFIX}{kind}"));
            assert_eq!(p.status, status);
            assert_eq!(p.detail, detail);
            assert_eq!(p.field, field);
            match status {
                429 => assert_eq!(res.headers()[header::RETRY_AFTER], "2"),
                401 => assert_eq!(res.headers()[header::WWW_AUTHENTICATE], "Bearer"),
                _ => assert!(res.headers().get(header::RETRY_AFTER).is_none()),
            }
        }
    }

    #[test]
    fn document_has_the_rfc_9457_members() {
        let mut p = Problem::from(ServiceError::invalid(
            "page_size",
            "must be between 1 and 1000",
        ));
        p.instance = Some("/v1/meshes".into());
        let v = serde_json::to_value(&p).unwrap();
        assert_eq!(v["type"], "https://graspd.dev/problems/invalid_argument");
        assert_eq!(v["status"], 400);
        assert_eq!(v["field"], "page_size");
        assert_eq!(v["instance"], "/v1/meshes");
        assert!(v["detail"].as_str().unwrap().contains("between 1 and 1000"));
        assert!(v.get("retry_after_s").is_none());
    }
}
