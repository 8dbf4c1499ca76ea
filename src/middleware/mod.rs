//! Tower middleware shared by both transports of `graspd serve`: one [`OpsLayer`] wraps the
//! axum router and the tonic server alike (gRPC is HTTP/2 requests and responses, so the same
//! layer sees both).
//!
//! Per request it:
//! - takes `x-request-id` from the request or generates one ([`request_id`]), runs the request
//!   in a tracing span (`transport`, `method`, `path`, `route`, `request_id`) and echoes the
//!   id in the response headers;
//! - checks the bearer token when API keys are configured ([`auth`]);
//! - counts the request and times it until its response body ends ([`record`], in the
//!   request families of [`crate::telemetry`]);
//! - ends it when the shutdown grace has passed ([`shutdown`]).
//!
//! [`listener`] and [`tls`] are the connection side: one accept loop per listener (plain TCP
//! or rustls) feeding both servers.

pub mod auth;
pub mod listener;
pub mod record;
pub mod request_id;
pub mod shutdown;
pub mod tls;

use crate::service::ServiceError;
use crate::telemetry::RequestFamilies;
use axum::http::{HeaderMap, Request, Response};
use bytes::Bytes;
use futures::future::BoxFuture;
use futures::FutureExt;
use http_body::{Body, Frame};
use std::future::Future;
use std::pin::Pin;
use std::task::{Context, Poll};
use std::time::Instant;
use tokio_util::sync::WaitForCancellationFutureOwned;
use tracing::Instrument;

/// A boxed error of a response body.
pub type BoxError = Box<dyn std::error::Error + Send + Sync>;

/// Which listener a request came in on (the `transport` label).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Transport {
    /// The REST listener.
    Http,
    /// The gRPC listener.
    Grpc,
}

impl Transport {
    /// `http` or `grpc`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Http => "http",
            Self::Grpc => "grpc",
        }
    }
}

/// The route template of a REST response (`/v1/meshes/{id}/score`), put in the response's
/// extensions by [`matched_path`] inside the router, read by the [`OpsLayer`] outside it.
#[derive(Debug, Clone)]
pub struct RouteLabel(pub String);

/// Route label of requests that matched no route (or were rejected before routing).
pub const UNMATCHED: &str = "unmatched";

/// axum middleware (a `route_layer` of the API router): copies axum's `MatchedPath` into the
/// response as a [`RouteLabel`].
pub async fn matched_path(
    req: axum::extract::Request,
    next: axum::middleware::Next,
) -> axum::response::Response {
    let route = req
        .extensions()
        .get::<axum::extract::MatchedPath>()
        .map(|m| m.as_str().to_string());
    let mut res = next.run(req).await;
    if let Some(r) = route {
        res.extensions_mut().insert(RouteLabel(r));
    }
    res
}

/// How the layer writes an error it answers itself (a refused key, a request aborted at
/// shutdown): one renderer per wire format, handed in by the server assembly, so that the
/// layer depends on neither adapter.
#[derive(Clone, Copy)]
pub struct ErrorRenderers {
    /// The REST answer (a problem document) to a request for `path`.
    pub http: fn(path: &str, e: ServiceError) -> Response<Bytes>,
    /// The gRPC answer (a trailers-only status response).
    pub grpc: fn(e: ServiceError) -> Response<Bytes>,
}

/// What the layer shares across requests and transports.
#[derive(Clone)]
pub struct Ops {
    /// The request families (counters and latency histograms).
    pub requests: RequestFamilies,
    /// Accepted API keys (none: auth off).
    pub keys: auth::ApiKeys,
    /// The shutdown switches.
    pub drain: shutdown::Drain,
    /// How errors of the layer's own are written.
    pub errors: ErrorRenderers,
}

/// The layer: see the module docs.
#[derive(Clone)]
pub struct OpsLayer {
    ops: Ops,
    transport: Transport,
}

impl OpsLayer {
    /// The layer for one transport.
    pub fn new(ops: Ops, transport: Transport) -> Self {
        Self { ops, transport }
    }
}

impl<S> tower::Layer<S> for OpsLayer {
    type Service = OpsService<S>;

    fn layer(&self, inner: S) -> Self::Service {
        OpsService {
            inner,
            ops: self.ops.clone(),
            transport: self.transport,
        }
    }
}

/// The service of [`OpsLayer`].
#[derive(Clone)]
pub struct OpsService<S> {
    inner: S,
    ops: Ops,
    transport: Transport,
}

/// Whether a request is gRPC (`content-type: application/grpc[+proto]`).
pub fn is_grpc(headers: &HeaderMap) -> bool {
    headers
        .get(axum::http::header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| v.starts_with("application/grpc"))
}

impl<S, B, ResB> tower::Service<Request<B>> for OpsService<S>
where
    S: tower::Service<Request<B>, Response = Response<ResB>> + Clone + Send + 'static,
    S::Future: Send + 'static,
    S::Error: Send + 'static,
    B: Send + 'static,
    ResB: Body<Data = Bytes> + Send + 'static,
    ResB::Error: Into<BoxError>,
{
    type Response = Response<OpsBody<ResB>>;
    type Error = S::Error;
    type Future = BoxFuture<'static, Result<Self::Response, S::Error>>;

    fn poll_ready(&mut self, cx: &mut Context<'_>) -> Poll<Result<(), S::Error>> {
        self.inner.poll_ready(cx)
    }

    fn call(&mut self, mut req: Request<B>) -> Self::Future {
        let started = Instant::now();
        let id = request_id::of(req.headers());
        req.headers_mut()
            .insert(request_id::HEADER, id.header_value());
        req.extensions_mut().insert(id.clone());
        let grpc = is_grpc(req.headers());
        let path = req.uri().path().to_string();
        let span = tracing::info_span!(
            "request",
            transport = self.transport.as_str(),
            method = %req.method(),
            path = %path,
            route = tracing::field::Empty,
            request_id = %id.0,
        );
        let rejected = if auth::exempt(&path) {
            None
        } else {
            self.ops.keys.check(req.headers()).err()
        };
        // The clone that was not polled ready stays; the ready one serves this request.
        let clone = self.inner.clone();
        let mut inner = std::mem::replace(&mut self.inner, clone);
        let ops = self.ops.clone();
        let transport = self.transport;
        let fut = async move {
            let (mut res, routed) = match rejected {
                Some(e) => (error_response(&ops.errors, grpc, &path, e), false),
                None => {
                    let aborted = ops.drain.requests_aborted();
                    tokio::select! {
                        r = inner.call(req) => (r?.map(OpsBody::stream), true),
                        _ = aborted => (error_response(&ops.errors, grpc, &path, shutdown::aborted()), false),
                    }
                }
            };
            let route = match transport {
                Transport::Http => res
                    .extensions()
                    .get::<RouteLabel>()
                    .map_or_else(|| UNMATCHED.to_string(), |r| r.0.clone()),
                Transport::Grpc => record::grpc_route(&path, res.headers(), routed),
            };
            let span = tracing::Span::current();
            span.record("route", route.as_str());
            let status = if grpc {
                record::grpc_status(res.headers())
            } else {
                Some(res.status().as_str().to_string())
            };
            res.headers_mut()
                .insert(request_id::HEADER, id.header_value());
            let body = res.body_mut();
            body.span = span;
            body.abort = Some(Box::pin(ops.drain.requests_aborted()));
            body.record = Some(record::Record {
                requests: ops.requests.clone(),
                transport,
                grpc,
                route,
                status,
                started,
                quiet: auth::exempt(&path),
            });
            Ok(res)
        };
        fut.instrument(span).boxed()
    }
}

/// An error answered by the layer itself, written by the transport's renderer.
fn error_response<B>(
    errors: &ErrorRenderers,
    grpc: bool,
    path: &str,
    e: ServiceError,
) -> Response<OpsBody<B>> {
    let res = if grpc {
        (errors.grpc)(e)
    } else {
        (errors.http)(path, e)
    };
    res.map(OpsBody::full)
}

enum Inner<B> {
    Stream(Pin<Box<B>>),
    Full(Option<Bytes>),
    Done,
}

/// The response body of [`OpsService`]: the inner body (or the layer's own answer), which
/// records the request when it ends (or is dropped) and ends early when the
/// shutdown grace has passed.
pub struct OpsBody<B> {
    inner: Inner<B>,
    record: Option<record::Record>,
    abort: Option<Pin<Box<WaitForCancellationFutureOwned>>>,
    span: tracing::Span,
}

impl<B> OpsBody<B> {
    fn stream(body: B) -> Self {
        Self::with(Inner::Stream(Box::pin(body)))
    }

    fn full(bytes: Bytes) -> Self {
        Self::with(Inner::Full(Some(bytes).filter(|b| !b.is_empty())))
    }

    fn with(inner: Inner<B>) -> Self {
        Self {
            inner,
            record: None,
            abort: None,
            span: tracing::Span::none(),
        }
    }

    fn finish(&mut self, status: Option<String>) {
        if let Some(r) = self.record.take() {
            r.finish(status, &self.span);
        }
    }
}

impl<B> Drop for OpsBody<B> {
    fn drop(&mut self) {
        // Not read to its end: the client went away (or the server aborted the connection).
        let ended = matches!(self.inner, Inner::Done | Inner::Full(None));
        if let Some(r) = self.record.take() {
            let cancelled = r.grpc && r.status.is_none() && !ended;
            r.finish(cancelled.then(|| "CANCELLED".to_string()), &self.span);
        }
    }
}

impl<B> Body for OpsBody<B>
where
    B: Body<Data = Bytes>,
    B::Error: Into<BoxError>,
{
    type Data = Bytes;
    type Error = BoxError;

    fn poll_frame(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
    ) -> Poll<Option<Result<Frame<Bytes>, BoxError>>> {
        let this = self.get_mut();
        let span = this.span.clone();
        let _enter = span.enter();
        match &mut this.inner {
            Inner::Done => Poll::Ready(None),
            Inner::Full(bytes) => match bytes.take() {
                Some(b) => Poll::Ready(Some(Ok(Frame::data(b)))),
                None => {
                    this.inner = Inner::Done;
                    this.finish(None);
                    Poll::Ready(None)
                }
            },
            Inner::Stream(body) => {
                if this
                    .abort
                    .as_mut()
                    .is_some_and(|a| a.as_mut().poll(cx).is_ready())
                {
                    this.inner = Inner::Done;
                    let grpc = this.record.as_ref().is_some_and(|r| r.grpc);
                    return if grpc {
                        this.finish(Some("UNAVAILABLE".into()));
                        Poll::Ready(Some(Ok(Frame::trailers(shutdown::grpc_trailers()))))
                    } else {
                        this.finish(None);
                        Poll::Ready(Some(Err(
                            "the server shut down before the response ended".into()
                        )))
                    };
                }
                match body.as_mut().poll_frame(cx) {
                    Poll::Pending => Poll::Pending,
                    Poll::Ready(None) => {
                        this.inner = Inner::Done;
                        this.finish(None);
                        Poll::Ready(None)
                    }
                    Poll::Ready(Some(Ok(frame))) => {
                        if let (Some(t), Some(r)) = (frame.trailers_ref(), this.record.as_mut()) {
                            if r.grpc {
                                r.status = record::grpc_status(t).or(r.status.take());
                            }
                        }
                        Poll::Ready(Some(Ok(frame)))
                    }
                    Poll::Ready(Some(Err(e))) => {
                        this.inner = Inner::Done;
                        this.finish(None);
                        Poll::Ready(Some(Err(e.into())))
                    }
                }
            }
        }
    }

    fn is_end_stream(&self) -> bool {
        match &self.inner {
            Inner::Done | Inner::Full(None) => true,
            Inner::Full(Some(_)) => false,
            Inner::Stream(b) => b.is_end_stream(),
        }
    }

    fn size_hint(&self) -> http_body::SizeHint {
        match &self.inner {
            Inner::Done | Inner::Full(None) => http_body::SizeHint::with_exact(0),
            Inner::Full(Some(b)) => http_body::SizeHint::with_exact(b.len() as u64),
            Inner::Stream(b) => b.size_hint(),
        }
    }
}
