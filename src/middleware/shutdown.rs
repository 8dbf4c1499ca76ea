//! The two switches of a shutdown whose grace has passed ([`Drain`]):
//!
//! 1. **abort requests**: requests still waiting for their response get 503 / UNAVAILABLE,
//!    response bodies still streaming end (gRPC: trailers with UNAVAILABLE; HTTP: the body
//!    fails, so the client sees a truncated response, not a complete one). Dropping a body
//!    drops the service stream behind it, which cancels its computation;
//! 2. **close connections**: every accepted connection's reads and writes fail, so idle or
//!    stuck connections go too and both servers can return.

use crate::service::ServiceError;
use axum::http::{HeaderMap, HeaderValue};
use tokio_util::sync::{CancellationToken, WaitForCancellationFutureOwned};

/// The shutdown switches shared by the layer and the listeners.
#[derive(Debug, Clone, Default)]
pub struct Drain {
    requests: CancellationToken,
    connections: CancellationToken,
}

impl Drain {
    /// Ends in-flight requests and response streams.
    pub fn abort_requests(&self) {
        self.requests.cancel();
    }

    /// Fails every connection's I/O.
    pub fn close_connections(&self) {
        self.connections.cancel();
    }

    /// Resolves when requests are aborted.
    pub fn requests_aborted(&self) -> WaitForCancellationFutureOwned {
        self.requests.clone().cancelled_owned()
    }

    /// Resolves when connections are closed.
    pub fn connections_closed(&self) -> WaitForCancellationFutureOwned {
        self.connections.clone().cancelled_owned()
    }
}

const MESSAGE: &str = "the server is shutting down: retry on another replica";

/// The error of an aborted request.
pub fn aborted() -> ServiceError {
    ServiceError::Unavailable {
        message: MESSAGE.into(),
    }
}

/// The trailers that end an aborted gRPC stream.
pub fn grpc_trailers() -> HeaderMap {
    let mut t = HeaderMap::new();
    t.insert("grpc-status", HeaderValue::from_static("14"));
    // Percent-encoding is only needed for non-ASCII and '%': the message has neither.
    t.insert("grpc-message", HeaderValue::from_static(MESSAGE));
    t
}
