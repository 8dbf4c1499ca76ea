//! Optional bearer-token auth (`--api-key`): with keys configured, every request must carry
//! `Authorization: Bearer KEY` (gRPC: the metadata `authorization: Bearer KEY`) for one of
//! them, except the probes: `/healthz`, `/readyz`, `/metrics` and the gRPC health service
//! (`/grpc.health.v1.Health/`). Server reflection and `/openapi.json` need a key like the
//! API (they describe it; grpcurl and curl can send the header).
//!
//! The token is compared in constant time: both sides are hashed (BLAKE3, so lengths do not
//! leak either) and the digest is compared with every key with `subtle`, without early exit.
//! A missing or wrong key is HTTP 401 (a problem document, `WWW-Authenticate: Bearer`) or
//! gRPC UNAUTHENTICATED, by the request's content type.

use crate::service::ServiceError;
use axum::http::{header, HeaderMap};
use std::sync::Arc;
use subtle::ConstantTimeEq;

/// The accepted keys, as digests (empty: auth off).
#[derive(Clone, Default)]
pub struct ApiKeys(Arc<Vec<[u8; 32]>>);

impl std::fmt::Debug for ApiKeys {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "ApiKeys({} keys)", self.0.len())
    }
}

impl ApiKeys {
    /// The keys (empty strings are ignored).
    pub fn new<S: AsRef<str>>(keys: impl IntoIterator<Item = S>) -> Self {
        Self(Arc::new(
            keys.into_iter()
                .map(|k| k.as_ref().trim().to_string())
                .filter(|k| !k.is_empty())
                .map(|k| *blake3::hash(k.as_bytes()).as_bytes())
                .collect(),
        ))
    }

    /// Whether auth is on.
    pub fn enabled(&self) -> bool {
        !self.0.is_empty()
    }

    /// Whether `token` is one of the keys (constant time in the token and the keys).
    pub fn accepts(&self, token: &str) -> bool {
        let digest = blake3::hash(token.as_bytes());
        let mut ok = subtle::Choice::from(0);
        for k in self.0.iter() {
            ok |= digest.as_bytes().ct_eq(k);
        }
        ok.into()
    }

    /// Checks the request's bearer token; the error says what is wrong.
    pub fn check(&self, headers: &HeaderMap) -> Result<(), ServiceError> {
        if !self.enabled() {
            return Ok(());
        }
        let fail = |message: &str| {
            Err(ServiceError::Unauthenticated {
                message: message.to_string(),
            })
        };
        let Some(value) = headers.get(header::AUTHORIZATION) else {
            return fail(
                "this server needs an API key: send the header Authorization: Bearer <key>",
            );
        };
        let value = value.to_str().unwrap_or_default().trim();
        let token = match value.split_once(' ') {
            Some((scheme, token)) if scheme.eq_ignore_ascii_case("bearer") => token.trim(),
            _ => return fail("the Authorization header must be Bearer <key>"),
        };
        if self.accepts(token) {
            Ok(())
        } else {
            fail("the API key is not valid")
        }
    }
}

/// Paths that need no key (probes of orchestrators and scrapers).
pub fn exempt(path: &str) -> bool {
    matches!(path, "/healthz" | "/readyz" | "/metrics")
        || path.starts_with("/grpc.health.v1.Health/")
}

#[cfg(test)]
mod tests {
    use super::*;
    use axum::http::HeaderValue;

    #[test]
    fn bearer_tokens() {
        let off = ApiKeys::new(Vec::<String>::new());
        assert!(off.check(&HeaderMap::new()).is_ok());
        let keys = ApiKeys::new(["alpha", "beta", ""]);
        assert!(keys.enabled());
        let with = |v: &'static str| {
            let mut h = HeaderMap::new();
            h.insert(header::AUTHORIZATION, HeaderValue::from_static(v));
            keys.check(&h)
        };
        assert!(with("Bearer alpha").is_ok());
        assert!(with("bearer beta").is_ok());
        assert!(with("Bearer gamma").is_err());
        assert!(with("Bearer ").is_err());
        assert!(with("Basic alpha").is_err());
        assert!(keys.check(&HeaderMap::new()).is_err());
        assert!(exempt("/healthz") && exempt("/grpc.health.v1.Health/Check"));
        assert!(!exempt("/v1/meshes") && !exempt("/openapi.json"));
    }
}
