//! What the layer records of each request when its response body ends (or is dropped): its
//! route label, its status and its latency, counted in the request families of
//! [`crate::telemetry`] (`graspd_requests_total`, `graspd_request_duration_seconds`), and
//! its `request done` log line.
//!
//! `route` is the route template (`/v1/meshes/{id}/score`) or the gRPC method
//! (`/graspd.v1.GraspPlanner/ScoreGrasps`), `unmatched` for unknown paths and requests
//! rejected before routing; `status` is the HTTP status code or the gRPC code name (`OK`,
//! `UNAUTHENTICATED`, ...; `CANCELLED` when the client went away mid-stream).

use super::Transport;
use crate::telemetry::RequestFamilies;
use axum::http::HeaderMap;
use std::time::Instant;

/// One request's pending measurement (finished when its body ends or is dropped).
pub(crate) struct Record {
    pub(crate) requests: RequestFamilies,
    pub(crate) transport: Transport,
    pub(crate) grpc: bool,
    pub(crate) route: String,
    /// HTTP status, or the gRPC status once seen (headers of a trailers-only answer, or the
    /// trailers).
    pub(crate) status: Option<String>,
    pub(crate) started: Instant,
    /// Log at debug rather than info (health and metrics probes).
    pub(crate) quiet: bool,
}

impl Record {
    /// Counts and times the request; `status` overrides the one seen.
    pub(crate) fn finish(self, status: Option<String>, span: &tracing::Span) {
        let status = status
            .or(self.status)
            .unwrap_or_else(|| "UNKNOWN".to_string());
        let elapsed = self.started.elapsed();
        self.requests
            .observe(self.transport.as_str(), self.route, status.clone(), elapsed);
        let ms = elapsed.as_secs_f64() * 1e3;
        if self.quiet {
            tracing::debug!(parent: span, %status, duration_ms = ms, "request done");
        } else {
            tracing::info!(parent: span, %status, duration_ms = ms, "request done");
        }
    }
}

/// The gRPC services graspd serves (their methods are route labels; other paths are not).
const GRPC_SERVICES: [&str; 4] = [
    "/graspd.v1.GraspPlanner/",
    "/grpc.health.v1.Health/",
    "/grpc.reflection.v1.ServerReflection/",
    "/grpc.reflection.v1alpha.ServerReflection/",
];

/// The route label of a gRPC request: its method path if a known service answered it (not
/// with UNIMPLEMENTED), else [`super::UNMATCHED`] (so that clients cannot grow the label set).
pub(crate) fn grpc_route(path: &str, headers: &HeaderMap, routed: bool) -> String {
    let known = GRPC_SERVICES.iter().any(|s| {
        path.strip_prefix(s)
            .is_some_and(|m| !m.is_empty() && m.bytes().all(|b| b.is_ascii_alphanumeric()))
    });
    let unimplemented = headers.get("grpc-status").is_some_and(|s| s == "12");
    if routed && known && !unimplemented {
        path.to_string()
    } else {
        super::UNMATCHED.to_string()
    }
}

/// The gRPC status in `headers` (a trailers-only response, or the trailers), as its name.
pub(crate) fn grpc_status(headers: &HeaderMap) -> Option<String> {
    let code: i32 = headers.get("grpc-status")?.to_str().ok()?.parse().ok()?;
    Some(code_name(code).to_string())
}

/// The canonical name of a gRPC status code.
pub fn code_name(code: i32) -> &'static str {
    match code {
        0 => "OK",
        1 => "CANCELLED",
        2 => "UNKNOWN",
        3 => "INVALID_ARGUMENT",
        4 => "DEADLINE_EXCEEDED",
        5 => "NOT_FOUND",
        6 => "ALREADY_EXISTS",
        7 => "PERMISSION_DENIED",
        8 => "RESOURCE_EXHAUSTED",
        9 => "FAILED_PRECONDITION",
        10 => "ABORTED",
        11 => "OUT_OF_RANGE",
        12 => "UNIMPLEMENTED",
        13 => "INTERNAL",
        14 => "UNAVAILABLE",
        15 => "DATA_LOSS",
        16 => "UNAUTHENTICATED",
        _ => "UNKNOWN",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grpc_routes_are_bounded() {
        let h = HeaderMap::new();
        let ok = "/graspd.v1.GraspPlanner/ScoreGrasps";
        assert_eq!(grpc_route(ok, &h, true), ok);
        assert_eq!(grpc_route(ok, &h, false), "unmatched");
        assert_eq!(grpc_route("/x.Y/Z", &h, true), "unmatched");
        assert_eq!(
            grpc_route("/graspd.v1.GraspPlanner/a/b", &h, true),
            "unmatched"
        );
        let mut unimpl = HeaderMap::new();
        unimpl.insert("grpc-status", "12".parse().unwrap());
        assert_eq!(grpc_route(ok, &unimpl, true), "unmatched");
        assert_eq!(grpc_status(&unimpl).as_deref(), Some("UNIMPLEMENTED"));
        assert_eq!(code_name(16), "UNAUTHENTICATED");
    }
}
