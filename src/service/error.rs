//! The one error type of the service layer. Each transport maps it once: the gRPC adapter to
//! a `tonic::Code`, the REST adapter to an HTTP status and an RFC 9457 problem document.

use std::time::Duration;

/// Why a service operation failed. Every variant's message says what is wrong and, where it
/// applies, which field or limit and how to fix it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ServiceError {
    /// A request field is malformed or out of range (gRPC INVALID_ARGUMENT, HTTP 400).
    #[error("{field}: {message}")]
    InvalidArgument {
        /// The offending field, as a JSON path (e.g. `settings.mu`, `grasps[3].contacts`).
        field: String,
        /// What is wrong and what is accepted.
        message: String,
    },
    /// The uploaded bytes are not a usable mesh (gRPC INVALID_ARGUMENT, HTTP 422).
    #[error("mesh: {message}")]
    InvalidMesh {
        /// What the parser or repair found, with the line or offset.
        message: String,
    },
    /// A size limit was exceeded (gRPC INVALID_ARGUMENT, HTTP 413).
    #[error("{limit}: {value} exceeds the limit of {max}")]
    TooLarge {
        /// The limit's name (e.g. `max_mesh_bytes`).
        limit: String,
        /// The value seen (or a lower bound of it).
        value: u64,
        /// The configured limit.
        max: u64,
    },
    /// No such object (gRPC NOT_FOUND, HTTP 404).
    #[error("{what} {id:?} not found")]
    NotFound {
        /// What was looked up (e.g. `mesh`).
        what: &'static str,
        /// The id asked for.
        id: String,
    },
    /// The server is at capacity; retry later (gRPC RESOURCE_EXHAUSTED, HTTP 429 + Retry-After).
    #[error("overloaded: {message}; retry after {} s", retry_after.as_secs().max(1))]
    Overloaded {
        /// What is full.
        message: String,
        /// When to retry.
        retry_after: Duration,
    },
    /// The deadline passed before the work was done (gRPC DEADLINE_EXCEEDED, HTTP 504).
    #[error("deadline exceeded after {} ms", elapsed.as_millis())]
    DeadlineExceeded {
        /// Time spent.
        elapsed: Duration,
    },
    /// The client went away or cancelled (gRPC CANCELLED, HTTP 499).
    #[error("cancelled by the client")]
    Cancelled,
    /// A dependency (the mesh store) is unreachable, or the server is shutting down
    /// (gRPC UNAVAILABLE, HTTP 503).
    #[error("unavailable: {message}")]
    Unavailable {
        /// What is unavailable.
        message: String,
    },
    /// Missing or wrong credentials (gRPC UNAUTHENTICATED, HTTP 401).
    #[error("unauthenticated: {message}")]
    Unauthenticated {
        /// What was wrong with the credentials.
        message: String,
    },
    /// A bug: the server could not finish a valid request (gRPC INTERNAL, HTTP 500).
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

    /// A short machine-readable name of the kind of error (`invalid_argument`, ...), used as
    /// the last segment of the problem document's `type` URI and in metrics labels.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::InvalidArgument { .. } => "invalid_argument",
            Self::InvalidMesh { .. } => "invalid_mesh",
            Self::TooLarge { .. } => "too_large",
            Self::NotFound { .. } => "not_found",
            Self::Overloaded { .. } => "overloaded",
            Self::DeadlineExceeded { .. } => "deadline_exceeded",
            Self::Cancelled => "cancelled",
            Self::Unavailable { .. } => "unavailable",
            Self::Unauthenticated { .. } => "unauthenticated",
            Self::Internal { .. } => "internal",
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

impl From<crate::mesh::MeshError> for ServiceError {
    fn from(e: crate::mesh::MeshError) -> Self {
        use crate::mesh::MeshError;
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

impl From<crate::score::SettingsError> for ServiceError {
    fn from(e: crate::score::SettingsError) -> Self {
        let crate::score::SettingsError::Invalid { field, message } = e;
        Self::invalid(format!("settings.{field}"), message)
    }
}

impl From<crate::planner::PlanError> for ServiceError {
    fn from(e: crate::planner::PlanError) -> Self {
        use crate::planner::PlanError;
        match e {
            PlanError::Invalid { field, message } => Self::invalid(field, message),
            PlanError::Gripper(g) => Self::invalid("gripper", g.to_string()),
            PlanError::Settings(crate::score::SettingsError::Invalid { field, message }) => {
                Self::invalid(format!("score.{field}"), message)
            }
        }
    }
}
