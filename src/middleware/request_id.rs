//! Request ids: the client's `x-request-id` when it is usable (1 to 128 visible ASCII
//! characters), else 128 random bits as 32 hex digits. The id is put in the request's
//! headers and extensions (handlers can read [`RequestId`]), in the request's tracing span,
//! and echoed in the response headers (gRPC: the response metadata).

use axum::http::{HeaderMap, HeaderValue};

/// The header.
pub const HEADER: &str = "x-request-id";

/// Longest accepted client id.
pub const MAX_LEN: usize = 128;

/// A request's id.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RequestId(pub String);

impl RequestId {
    /// 128 random bits, hex.
    pub fn generate() -> Self {
        Self(format!("{:032x}", rand::random::<u128>()))
    }

    /// As a header value.
    pub fn header_value(&self) -> HeaderValue {
        // Only visible ASCII gets here (checked or generated).
        HeaderValue::from_str(&self.0).unwrap_or_else(|_| HeaderValue::from_static("invalid"))
    }
}

/// The client's id if usable, else a new one.
pub fn of(headers: &HeaderMap) -> RequestId {
    headers
        .get(HEADER)
        .and_then(|v| v.to_str().ok())
        .filter(|s| (1..=MAX_LEN).contains(&s.len()) && s.bytes().all(|b| b.is_ascii_graphic()))
        .map_or_else(RequestId::generate, |s| RequestId(s.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn given_or_generated() {
        let mut h = HeaderMap::new();
        let a = of(&h);
        assert_eq!(a.0.len(), 32);
        assert_ne!(a, of(&h));
        h.insert(HEADER, HeaderValue::from_static("abc-123"));
        assert_eq!(of(&h).0, "abc-123");
        h.insert(HEADER, HeaderValue::from_static("has space"));
        assert_eq!(of(&h).0.len(), 32);
        h.insert(HEADER, HeaderValue::from_str(&"x".repeat(129)).unwrap());
        assert_eq!(of(&h).0.len(), 32);
    }
}
