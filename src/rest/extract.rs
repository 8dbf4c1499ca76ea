//! Extractors whose rejections are problem documents ([`Problem`]), the `Accept`
//! negotiation between one JSON document and an NDJSON stream, and the NDJSON body.

use super::problem::Problem;
use super::AppState;
use crate::service::{MeshId, RequestContext, ServiceError, GLB_MEDIA_TYPE};
use axum::body::{Body, Bytes};
use axum::extract::{FromRequest, FromRequestParts, Request};
use axum::http::request::Parts;
use axum::http::{header, HeaderMap, HeaderValue};
use axum::response::{IntoResponse, Response};
use futures::{Stream, StreamExt};
use serde::de::DeserializeOwned;
use serde::Serialize;

/// The NDJSON media type.
pub const NDJSON: &str = "application/x-ndjson";

/// A JSON request body (see [`super::json::from_body_limited`]): `Content-Type:
/// application/json` (or any `+json` type) unless the body is empty; at most the service's
/// `limits.max_json_bytes` bytes, nested at most `limits.max_json_depth` deep, no array
/// longer than `limits.max_grasps_per_request`, at most `limits.max_json_values()` values;
/// parsed off the I/O threads.
pub struct JsonBody<T>(pub T);

fn is_json(content_type: &str) -> bool {
    let mime = content_type
        .split(';')
        .next()
        .unwrap_or("")
        .trim()
        .to_ascii_lowercase();
    mime == "application/json" || (mime.starts_with("application/") && mime.ends_with("+json"))
}

impl<T: DeserializeOwned + Send + 'static> FromRequest<AppState> for JsonBody<T> {
    type Rejection = Problem;

    async fn from_request(req: Request, state: &AppState) -> Result<Self, Problem> {
        let limits = *state.service.limits();
        let content_type = req
            .headers()
            .get(header::CONTENT_TYPE)
            .map(|v| v.to_str().unwrap_or("(not text)").to_string());
        let bytes = read_bounded(req.into_body(), limits.max_json_bytes, "max_json_bytes").await?;
        let empty = bytes.iter().all(u8::is_ascii_whitespace);
        match &content_type {
            Some(ct) if !is_json(ct) => return Err(Problem::unsupported_media_type(Some(ct))),
            None if !empty => return Err(Problem::unsupported_media_type(None)),
            _ => {}
        }
        // Parsed on a blocking thread: a 32 MB body takes a while, and the I/O threads keep
        // answering meanwhile (`/healthz` among them).
        let parsed =
            tokio::task::spawn_blocking(move || super::json::from_body_limited(&bytes, &limits))
                .await
                .map_err(|e| ServiceError::internal(format!("the body's parse failed: {e}")))??;
        Ok(JsonBody(parsed))
    }
}

/// Reads a whole body of at most `max` bytes.
async fn read_bounded(body: Body, max: usize, limit: &str) -> Result<Vec<u8>, ServiceError> {
    let mut out = Vec::new();
    let mut stream = body.into_data_stream();
    while let Some(chunk) = stream.next().await {
        let chunk = chunk.map_err(body_error)?;
        if out.len() + chunk.len() > max {
            drain(&mut stream).await;
            return Err(ServiceError::TooLarge {
                limit: limit.into(),
                value: (out.len() + chunk.len()) as u64,
                max: max as u64,
            });
        }
        out.extend_from_slice(&chunk);
    }
    Ok(out)
}

/// Most bytes [`drain`] reads.
pub const DRAIN_MAX_BYTES: usize = 16 << 20;
/// Longest time [`drain`] waits.
pub const DRAIN_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(2);

/// After an error found before the request body was read to its end (too large, not a
/// mesh), reads and discards the rest of it — at most [`DRAIN_MAX_BYTES`] within
/// [`DRAIN_TIMEOUT`] — so that a client still sending can finish and read the error
/// response, instead of seeing the connection reset under it.
pub async fn drain<S, E>(body: &mut S)
where
    S: Stream<Item = Result<Bytes, E>> + Unpin,
{
    let read = async {
        let mut n = 0usize;
        while let Some(Ok(chunk)) = body.next().await {
            n += chunk.len();
            if n > DRAIN_MAX_BYTES {
                break;
            }
        }
    };
    let _ = tokio::time::timeout(DRAIN_TIMEOUT, read).await;
}

/// A request body that could not be read (the client broke off or sent a malformed
/// chunked body).
pub fn body_error(e: axum::Error) -> ServiceError {
    ServiceError::invalid(
        "body",
        format!(
            "the request body could not be read ({e}): the upload was interrupted or malformed"
        ),
    )
}

/// The query string as `T` (unknown parameters are rejected when `T` denies them).
pub struct Query<T>(pub T);

impl<S: Send + Sync, T: DeserializeOwned> FromRequestParts<S> for Query<T> {
    type Rejection = Problem;

    async fn from_request_parts(parts: &mut Parts, _state: &S) -> Result<Self, Problem> {
        let q = parts.uri.query().unwrap_or("");
        let de = serde_urlencoded::Deserializer::new(form_urlencoded::parse(q.as_bytes()));
        serde_path_to_error::deserialize(de)
            .map(Query)
            .map_err(|e| {
                let path = e.path().to_string();
                let field = if path == "." { "query".into() } else { path };
                ServiceError::invalid(field, format!("query parameter: {}", e.into_inner())).into()
            })
    }
}

/// The `{id}` path segment as a [`MeshId`] (400 on the field `mesh_id` when malformed).
pub struct MeshIdPath(pub MeshId);

impl<S: Send + Sync> FromRequestParts<S> for MeshIdPath {
    type Rejection = Problem;

    async fn from_request_parts(parts: &mut Parts, state: &S) -> Result<Self, Problem> {
        match axum::extract::Path::<String>::from_request_parts(parts, state).await {
            Ok(axum::extract::Path(id)) => Ok(MeshIdPath(id.parse().map_err(ServiceError::from)?)),
            Err(e) => Err(ServiceError::invalid("mesh_id", e.body_text()).into()),
        }
    }
}

/// The `?timeout_ms=` of the score, plan and upload routes.
#[derive(Debug, Default, serde::Deserialize, utoipa::IntoParams)]
#[serde(default)]
#[into_params(parameter_in = Query)]
pub struct TimeoutParams {
    /// Deadline of the request (ms, a positive integer); the server's default timeout
    /// applies when absent (the earlier of the two). Past it the answer is 504 (or, in an
    /// NDJSON stream, a last line `{"error": problem}`).
    #[param(value_type = Option<u64>, minimum = 1)]
    pub timeout_ms: Option<String>,
}

/// Header carrying a request id (logged with the request).
pub const REQUEST_ID: &str = "x-request-id";

/// The request's context: its deadline from `timeout_ms` (400 unless a positive integer)
/// and its id from `x-request-id`.
pub fn request_context(
    headers: &HeaderMap,
    timeout_ms: Option<&str>,
) -> Result<RequestContext, ServiceError> {
    let mut ctx = match timeout_ms {
        None => RequestContext::default(),
        Some(t) => match t.trim().parse::<u64>() {
            Ok(ms) if ms > 0 => RequestContext::with_timeout(std::time::Duration::from_millis(ms)),
            // All digits, but past u64: a number, too large.
            Err(_) if !t.trim().is_empty() && t.trim().bytes().all(|b| b.is_ascii_digit()) => {
                return Err(ServiceError::invalid(
                    "timeout_ms",
                    format!(
                        "{} ms is too large: the largest timeout is {} ms",
                        t.trim(),
                        u64::MAX
                    ),
                ))
            }
            _ => {
                return Err(ServiceError::invalid(
                    "timeout_ms",
                    format!("must be a positive integer (milliseconds), got {t:?}"),
                ))
            }
        },
    };
    ctx.request_id = headers
        .get(REQUEST_ID)
        .and_then(|v| v.to_str().ok())
        .unwrap_or_default()
        .to_string();
    Ok(ctx)
}

/// The last line of an NDJSON stream that failed (e.g. its deadline passed):
/// `{"error": problem}`.
pub fn ndjson_error_line(e: ServiceError, instance: &str) -> Result<Bytes, std::io::Error> {
    #[derive(Serialize)]
    struct ErrorLine {
        error: Problem,
    }
    let mut error = Problem::from(e);
    error.instance = Some(instance.to_string());
    ndjson_line(&ErrorLine { error })
}

/// A GLB file as the answer, offered for download as `filename`.
pub fn glb_response(bytes: Vec<u8>, filename: &str) -> Response {
    (
        [
            (header::CONTENT_TYPE, GLB_MEDIA_TYPE.to_string()),
            (
                header::CONTENT_DISPOSITION,
                format!("attachment; filename=\"{filename}\""),
            ),
        ],
        bytes,
    )
        .into_response()
}

/// The qualities (RFC 9110 §12.5.1) that `Accept` gives JSON, NDJSON and GLB: each the
/// highest of its media types' ranges (`*/*` and `application/*` count for JSON).
struct Qualities {
    json: f32,
    ndjson: f32,
    glb: f32,
}

fn qualities(headers: &HeaderMap) -> Qualities {
    let mut q = Qualities {
        json: 0.0,
        ndjson: 0.0,
        glb: 0.0,
    };
    for value in headers.get_all(header::ACCEPT) {
        let Ok(value) = value.to_str() else { continue };
        for range in value.split(',') {
            let mut parts = range.split(';');
            let mime = parts.next().unwrap_or("").trim().to_ascii_lowercase();
            let weight = parts
                .filter_map(|p| p.trim().strip_prefix("q=").map(str::to_string))
                .filter_map(|q| q.trim().parse::<f32>().ok())
                .next()
                .unwrap_or(1.0);
            let slot = match mime.as_str() {
                "application/x-ndjson" | "application/ndjson" | "application/jsonl" => {
                    &mut q.ndjson
                }
                "application/json" | "application/*" | "*/*" => &mut q.json,
                m if m == GLB_MEDIA_TYPE => &mut q.glb,
                _ => continue,
            };
            *slot = slot.max(weight);
        }
    }
    q
}

/// Whether the client asked for an NDJSON stream: `Accept` gives `application/x-ndjson`
/// (or `application/ndjson`, `application/jsonl`) a quality at least that of JSON.
pub fn wants_ndjson(headers: &HeaderMap) -> bool {
    let q = qualities(headers);
    q.ndjson > 0.0 && q.ndjson >= q.json && q.ndjson >= q.glb
}

/// Whether the client asked for a GLB scene: `Accept` gives `model/gltf-binary` a quality
/// above those of JSON and NDJSON.
pub fn wants_glb(headers: &HeaderMap) -> bool {
    let q = qualities(headers);
    q.glb > 0.0 && q.glb > q.json && q.glb > q.ndjson
}

/// A streamed NDJSON response: one JSON document per line, each written (and flushed) as
/// soon as the stream yields it. Dropping the response (the client went away) drops
/// `items`, which stops the computation behind it.
pub fn ndjson<S, T>(items: S) -> Response
where
    S: Stream<Item = T> + Send + 'static,
    T: Serialize,
{
    ndjson_lines(items.map(|item| ndjson_line(&item)))
}

/// One NDJSON line.
pub fn ndjson_line<T: Serialize>(item: &T) -> Result<Bytes, std::io::Error> {
    let mut line = serde_json::to_vec(item).map_err(std::io::Error::other)?;
    line.push(b'\n');
    Ok(Bytes::from(line))
}

/// An NDJSON response from its lines; an `Err` line aborts the body (the client sees a
/// truncated response, not a complete one).
pub fn ndjson_lines<S>(lines: S) -> Response
where
    S: Stream<Item = Result<Bytes, std::io::Error>> + Send + 'static,
{
    let mut res = Body::from_stream(lines).into_response();
    let h = res.headers_mut();
    h.insert(header::CONTENT_TYPE, HeaderValue::from_static(NDJSON));
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-cache"));
    // Ask buffering reverse proxies (nginx) to pass each line on at once.
    h.insert("x-accel-buffering", HeaderValue::from_static("no"));
    res
}

#[cfg(test)]
mod tests {
    use super::*;

    fn accept(v: &str) -> HeaderMap {
        let mut h = HeaderMap::new();
        h.insert(header::ACCEPT, HeaderValue::from_str(v).unwrap());
        h
    }

    #[test]
    fn accept_negotiation() {
        assert!(!wants_ndjson(&HeaderMap::new()));
        assert!(wants_ndjson(&accept("application/x-ndjson")));
        assert!(wants_ndjson(&accept("application/x-ndjson, */*;q=0.1")));
        assert!(wants_ndjson(&accept("application/x-ndjson, */*")));
        assert!(!wants_ndjson(&accept("application/json")));
        assert!(!wants_ndjson(&accept("*/*")));
        assert!(!wants_ndjson(&accept(
            "application/json, application/x-ndjson;q=0.5"
        )));
        assert!(!wants_ndjson(&accept("application/x-ndjson;q=0")));
    }

    #[test]
    fn json_content_types() {
        assert!(is_json("application/json"));
        assert!(is_json("application/json; charset=utf-8"));
        assert!(is_json("Application/JSON"));
        assert!(is_json("application/merge-patch+json"));
        assert!(!is_json("text/plain"));
        assert!(!is_json("application/x-www-form-urlencoded"));
    }
}
