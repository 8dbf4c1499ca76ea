//! [`ServiceError`] as a gRPC status: the code is the [`ErrorKind`] table's
//! ([`crate::service::ErrorKind::grpc_code`]).
//!
//! Every status carries the metadata `graspd-error-kind` ([`ServiceError::kind`]) and, for a
//! bad field, `graspd-error-field` (a JSON path such as `settings.mu`); an overloaded server
//! adds `retry-after` (whole seconds, at least 1).

use crate::service::ServiceError;
use tonic::metadata::MetadataValue;
use tonic::{Code, Status};

impl From<ServiceError> for Status {
    fn from(e: ServiceError) -> Self {
        let kind = e.kind();
        let mut status = Status::new(kind.grpc_code(), e.to_string());
        let md = status.metadata_mut();
        md.insert("graspd-error-kind", MetadataValue::from_static(kind.name()));
        if let Some(field) = e.field() {
            // A field path is ASCII unless a client sent a non-ASCII map key; skip it then
            // (the message still names the field).
            if let Ok(v) = MetadataValue::try_from(field) {
                md.insert("graspd-error-field", v);
            }
        }
        if let Some(after) = e.retry_after() {
            md.insert("retry-after", MetadataValue::from(after.as_secs().max(1)));
        }
        status
    }
}

/// The gRPC answer to a request that failed with `e`: a trailers-only response (the
/// [`crate::middleware::ErrorRenderers::grpc`] of the tower layer).
pub fn render(e: ServiceError) -> axum::http::Response<bytes::Bytes> {
    Status::from(e)
        .into_http::<()>()
        .map(|()| bytes::Bytes::new())
}

/// A transport error while reading a client stream (an upload's chunks), as a service error:
/// the client cancelled, or the stream broke.
pub fn from_client_stream(s: Status) -> ServiceError {
    // A chunk over the message size limit (tonic's OUT_OF_RANGE).
    if let Some((found, limit)) = super::codec::size_limit_of(&s) {
        return ServiceError::MessageTooLarge { found, limit };
    }
    match s.code() {
        Code::Cancelled => ServiceError::Cancelled,
        Code::DeadlineExceeded => ServiceError::DeadlineExceeded {
            elapsed: std::time::Duration::ZERO,
        },
        Code::InvalidArgument | Code::OutOfRange | Code::ResourceExhausted => {
            ServiceError::invalid("chunk", s.message().to_string())
        }
        _ => ServiceError::Unavailable {
            message: format!("the upload stream failed: {}", s.message()),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn codes_and_metadata() {
        let s = Status::from(ServiceError::invalid("settings.mu", "must be >= 0"));
        assert_eq!(s.code(), Code::InvalidArgument);
        assert_eq!(s.message(), "settings.mu: must be >= 0");
        assert_eq!(
            s.metadata().get("graspd-error-kind").unwrap(),
            "invalid_argument"
        );
        assert_eq!(
            s.metadata().get("graspd-error-field").unwrap(),
            "settings.mu"
        );

        let s = Status::from(ServiceError::Overloaded {
            message: "queue full".into(),
            retry_after: Duration::from_millis(2500),
        });
        assert_eq!(s.code(), Code::ResourceExhausted);
        assert_eq!(s.metadata().get("retry-after").unwrap(), "2");
        assert!(s.metadata().get("graspd-error-field").is_none());

        let cases = [
            (
                ServiceError::InvalidMesh {
                    message: "x".into(),
                },
                Code::InvalidArgument,
            ),
            (
                ServiceError::TooLarge {
                    limit: "max_mesh_bytes".into(),
                    value: 2,
                    max: 1,
                },
                Code::InvalidArgument,
            ),
            (
                ServiceError::NotFound {
                    what: "mesh",
                    id: "0".into(),
                },
                Code::NotFound,
            ),
            (
                ServiceError::DeadlineExceeded {
                    elapsed: Duration::ZERO,
                },
                Code::DeadlineExceeded,
            ),
            (ServiceError::Cancelled, Code::Cancelled),
            (
                ServiceError::Unavailable {
                    message: "x".into(),
                },
                Code::Unavailable,
            ),
            (
                ServiceError::Unauthenticated {
                    message: "x".into(),
                },
                Code::Unauthenticated,
            ),
            (ServiceError::internal("x"), Code::Internal),
        ];
        for (e, c) in cases {
            let kind = e.kind();
            let s = Status::from(e);
            assert_eq!(s.code(), c);
            assert_eq!(s.metadata().get("graspd-error-kind").unwrap(), kind.name());
        }
    }
}
