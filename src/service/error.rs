//! The one error type of the service layer, [`ServiceError`], and the one table of its kinds,
//! [`ErrorKind`]: each kind's wire name, title, gRPC code and HTTP status side by side. The gRPC
//! adapter (`grpc::status`), the REST adapter (`rest::problem`), the tower layer's own
//! answers and per-item errors ([`super::ItemError`]) all read that table.

use std::time::Duration;

use axum::http::StatusCode;
use tonic::Code;

/// 499, nginx's "client closed request" (no standard code exists).
pub const CLIENT_CLOSED_REQUEST: StatusCode = match StatusCode::from_u16(499) {
    Ok(s) => s,
    Err(_) => StatusCode::BAD_REQUEST,
};

/// The kind of an error: of a [`ServiceError`], or of an error the REST router answers itself
/// (`MethodNotAllowed`, `UnsupportedMediaType`). Serialised as its [`name`](Self::name).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize, utoipa::ToSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum ErrorKind {
    /// A request field is malformed or out of range.
    InvalidArgument,
    /// The uploaded bytes are not a usable mesh.
    InvalidMesh,
    /// A size limit was exceeded.
    TooLarge,
    /// A gRPC message over the transport's size limit (gRPC's own code for it,
    /// RESOURCE_EXHAUSTED; the request's content limits are [`Self::TooLarge`]).
    MessageTooLarge,
    /// No such object, or no such route.
    NotFound,
    /// The server is at capacity; retry later.
    Overloaded,
    /// The deadline passed before the work was done.
    DeadlineExceeded,
    /// The client went away or cancelled.
    Cancelled,
    /// A dependency (the mesh store) is unreachable, or the server is shutting down.
    Unavailable,
    /// Missing or wrong credentials.
    Unauthenticated,
    /// A bug: the server could not finish a valid request.
    Internal,
    /// A REST route that does not accept the request's method.
    MethodNotAllowed,
    /// A REST request body of the wrong kind: not JSON where JSON is expected, or a
    /// multipart form where a file's own bytes are.
    UnsupportedMediaType,
    /// The mesh store's disk is full: nothing was stored.
    InsufficientStorage,
}

/// One row of the [`ErrorKind`] table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct KindCodes {
    /// The wire name: the problem document's `type` suffix, the `graspd-error-kind` gRPC
    /// metadata, [`super::ItemError::kind`].
    pub name: &'static str,
    /// A short human summary (the problem document's `title`).
    pub title: &'static str,
    /// The gRPC status code.
    pub grpc: Code,
    /// The HTTP status.
    pub http: StatusCode,
}

impl ErrorKind {
    /// Every kind, in table order.
    pub const ALL: [ErrorKind; 14] = [
        Self::InvalidArgument,
        Self::InvalidMesh,
        Self::TooLarge,
        Self::MessageTooLarge,
        Self::NotFound,
        Self::Overloaded,
        Self::DeadlineExceeded,
        Self::Cancelled,
        Self::Unavailable,
        Self::Unauthenticated,
        Self::Internal,
        Self::MethodNotAllowed,
        Self::UnsupportedMediaType,
        Self::InsufficientStorage,
    ];

    /// The table: one row per kind.
    pub const fn codes(self) -> KindCodes {
        use StatusCode as H;
        let (name, title, grpc, http) = match self {
            Self::InvalidArgument => (
                "invalid_argument",
                "Invalid argument",
                Code::InvalidArgument,
                H::BAD_REQUEST,
            ),
            Self::InvalidMesh => (
                "invalid_mesh",
                "Invalid mesh",
                Code::InvalidArgument,
                H::UNPROCESSABLE_ENTITY,
            ),
            Self::TooLarge => (
                "too_large",
                "Too large",
                Code::InvalidArgument,
                H::PAYLOAD_TOO_LARGE,
            ),
            Self::MessageTooLarge => (
                "message_too_large",
                "Message too large",
                Code::ResourceExhausted,
                H::PAYLOAD_TOO_LARGE,
            ),
            Self::NotFound => ("not_found", "Not found", Code::NotFound, H::NOT_FOUND),
            Self::Overloaded => (
                "overloaded",
                "Overloaded",
                Code::ResourceExhausted,
                H::TOO_MANY_REQUESTS,
            ),
            Self::DeadlineExceeded => (
                "deadline_exceeded",
                "Deadline exceeded",
                Code::DeadlineExceeded,
                H::GATEWAY_TIMEOUT,
            ),
            Self::Cancelled => (
                "cancelled",
                "Cancelled by the client",
                Code::Cancelled,
                CLIENT_CLOSED_REQUEST,
            ),
            Self::Unavailable => (
                "unavailable",
                "Unavailable",
                Code::Unavailable,
                H::SERVICE_UNAVAILABLE,
            ),
            Self::Unauthenticated => (
                "unauthenticated",
                "Unauthenticated",
                Code::Unauthenticated,
                H::UNAUTHORIZED,
            ),
            Self::Internal => (
                "internal",
                "Internal error",
                Code::Internal,
                H::INTERNAL_SERVER_ERROR,
            ),
            Self::MethodNotAllowed => (
                "method_not_allowed",
                "Method not allowed",
                Code::Unimplemented,
                H::METHOD_NOT_ALLOWED,
            ),
            Self::UnsupportedMediaType => (
                "unsupported_media_type",
                "Unsupported media type",
                Code::InvalidArgument,
                H::UNSUPPORTED_MEDIA_TYPE,
            ),
            Self::InsufficientStorage => (
                "insufficient_storage",
                "Insufficient storage",
                Code::ResourceExhausted,
                H::INSUFFICIENT_STORAGE,
            ),
        };
        KindCodes {
            name,
            title,
            grpc,
            http,
        }
    }

    /// The wire name (`invalid_argument`, ...).
    pub const fn name(self) -> &'static str {
        self.codes().name
    }

    /// The gRPC status code.
    pub const fn grpc_code(self) -> Code {
        self.codes().grpc
    }

    /// The HTTP status.
    pub const fn http_status(self) -> StatusCode {
        self.codes().http
    }

    /// The kind an HTTP error status stands for, for error responses that no [`ServiceError`]
    /// made (the router's 404 and 405, a body limit's 413): the kind of the table with that
    /// status (422 excepted: only the service knows that a mesh is to blame); 408 is a
    /// deadline, any other 5xx internal. `None` for other statuses.
    pub fn from_http_status(status: StatusCode) -> Option<Self> {
        if status == StatusCode::REQUEST_TIMEOUT {
            return Some(Self::DeadlineExceeded);
        }
        Self::ALL
            .into_iter()
            .filter(|k| *k != Self::InvalidMesh)
            .find(|k| k.http_status() == status)
            .or_else(|| status.is_server_error().then_some(Self::Internal))
    }
}

impl std::fmt::Display for ErrorKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Why a service operation failed. Every variant's message says what is wrong and, where it
/// applies, which field or limit and how to fix it; [`ServiceError::kind`] gives its row of
/// the [`ErrorKind`] table (gRPC code, HTTP status).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ServiceError {
    /// A request field is malformed or out of range.
    #[error("{field}: {message}")]
    InvalidArgument {
        /// The offending field, as a JSON path (e.g. `settings.mu`, `grasps[3].contacts`).
        field: String,
        /// What is wrong and what is accepted.
        message: String,
    },
    /// The uploaded bytes are not a usable mesh.
    #[error("mesh: {message}")]
    InvalidMesh {
        /// What the parser or repair found, with the line or offset.
        message: String,
    },
    /// A size limit was exceeded.
    #[error("{limit}: {value} exceeds the limit of {max}")]
    TooLarge {
        /// The limit's name (e.g. `max_mesh_bytes`).
        limit: String,
        /// The value seen (or a lower bound of it).
        value: u64,
        /// The configured limit.
        max: u64,
    },
    /// A gRPC message over the transport's size limit.
    #[error("the message is {found} bytes, over the limit of {limit} bytes per gRPC message (send an upload as chunks of under 4 MiB, score grasps in smaller batches)")]
    MessageTooLarge {
        /// Its size (bytes, protobuf encoded).
        found: u64,
        /// The limit (bytes).
        limit: u64,
    },
    /// No such object.
    #[error("{what} {id:?} not found")]
    NotFound {
        /// What was looked up (e.g. `mesh`).
        what: &'static str,
        /// The id asked for.
        id: String,
    },
    /// The server is at capacity; retry later.
    #[error("overloaded: {message}; retry after {} s", retry_after.as_secs().max(1))]
    Overloaded {
        /// What is full.
        message: String,
        /// When to retry.
        retry_after: Duration,
    },
    /// The deadline passed before the work was done.
    #[error("deadline exceeded after {} ms", elapsed.as_millis())]
    DeadlineExceeded {
        /// Time spent.
        elapsed: Duration,
    },
    /// The client went away or cancelled.
    #[error("cancelled by the client")]
    Cancelled,
    /// A dependency (the mesh store) is unreachable, or the server is shutting down
    ///.
    #[error("unavailable: {message}")]
    Unavailable {
        /// What is unavailable.
        message: String,
    },
    /// The mesh store's disk is full; nothing was stored.
    #[error("insufficient storage: {message}")]
    InsufficientStorage {
        /// What could not be written, and the free space left.
        message: String,
    },
    /// Missing or wrong credentials.
    #[error("unauthenticated: {message}")]
    Unauthenticated {
        /// What was wrong with the credentials.
        message: String,
    },
    /// A bug: the server could not finish a valid request.
    #[error("internal error: {message}")]
    Internal {
        /// What failed.
        message: String,
    },
}

impl ServiceError {
    /// An [`ServiceError::InvalidArgument`].
    pub fn invalid(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self::InvalidArgument {
            field: field.into(),
            message: message.into(),
        }
    }

    /// An [`ServiceError::Internal`].
    pub fn internal(message: impl Into<String>) -> Self {
        Self::Internal {
            message: message.into(),
        }
    }

    /// The kind of error: its row of the [`ErrorKind`] table.
    pub fn kind(&self) -> ErrorKind {
        match self {
            Self::InvalidArgument { .. } => ErrorKind::InvalidArgument,
            Self::InvalidMesh { .. } => ErrorKind::InvalidMesh,
            Self::TooLarge { .. } => ErrorKind::TooLarge,
            Self::MessageTooLarge { .. } => ErrorKind::MessageTooLarge,
            Self::NotFound { .. } => ErrorKind::NotFound,
            Self::Overloaded { .. } => ErrorKind::Overloaded,
            Self::DeadlineExceeded { .. } => ErrorKind::DeadlineExceeded,
            Self::Cancelled => ErrorKind::Cancelled,
            Self::Unavailable { .. } => ErrorKind::Unavailable,
            Self::InsufficientStorage { .. } => ErrorKind::InsufficientStorage,
            Self::Unauthenticated { .. } => ErrorKind::Unauthenticated,
            Self::Internal { .. } => ErrorKind::Internal,
        }
    }

    /// The offending field, for [`ServiceError::InvalidArgument`].
    pub fn field(&self) -> Option<&str> {
        match self {
            Self::InvalidArgument { field, .. } => Some(field),
            _ => None,
        }
    }

    /// How long to wait before retrying, for [`ServiceError::Overloaded`].
    pub fn retry_after(&self) -> Option<Duration> {
        match self {
            Self::Overloaded { retry_after, .. } => Some(*retry_after),
            _ => None,
        }
    }
}

impl From<graspd_core::mesh::MeshError> for ServiceError {
    fn from(e: graspd_core::mesh::MeshError) -> Self {
        use graspd_core::mesh::MeshError;
        match e {
            MeshError::TooLarge { bytes, max } => Self::TooLarge {
                limit: "max_mesh_bytes".into(),
                value: bytes,
                max,
            },
            MeshError::TooManyTriangles { count, max } => Self::TooLarge {
                limit: "max_triangles".into(),
                value: count,
                max,
            },
            MeshError::TooManyVertices { count, max } => Self::TooLarge {
                limit: "max_vertices".into(),
                value: count,
                max,
            },
            MeshError::Io { .. } => Self::internal(e.to_string()),
            MeshError::InvalidUnits { name } => Self::invalid(
                "units",
                format!("unknown unit {name:?}: expected m, mm, cm or in"),
            ),
            other => Self::InvalidMesh {
                message: other.to_string(),
            },
        }
    }
}

impl From<graspd_core::score::SettingsError> for ServiceError {
    fn from(e: graspd_core::score::SettingsError) -> Self {
        let graspd_core::score::SettingsError::Invalid { field, message } = e;
        Self::invalid(format!("settings.{field}"), message)
    }
}

impl From<graspd_core::planner::PlanError> for ServiceError {
    fn from(e: graspd_core::planner::PlanError) -> Self {
        use graspd_core::planner::PlanError;
        match e {
            PlanError::Invalid { field, message } => Self::invalid(field, message),
            PlanError::Gripper(g) => Self::invalid("gripper", g.to_string()),
            PlanError::Settings(graspd_core::score::SettingsError::Invalid { field, message }) => {
                Self::invalid(format!("score.{field}"), message)
            }
            PlanError::Robot(r) => Self::invalid(format!("robot.{}", r.field), r.message),
        }
    }
}
