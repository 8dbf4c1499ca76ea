//! Optional bearer-token auth (`--api-key`): with keys configured, every request must carry
//! `Authorization: Bearer KEY` (gRPC: the metadata `authorization: Bearer KEY`) for one of
//! them, except the probes: `/healthz`, `/readyz`, `/metrics` and the gRPC health service
//! (`/grpc.health.v1.Health/`), and the web viewer's static files (`/`, `/ui/…`). Server reflection and `/openapi.json` need a key like the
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

/// An API key that is empty or only whitespace: accepting it would leave the server open to
/// anyone who sends an empty bearer token, and ignoring it would silently start a server
/// without authentication that its operator meant to protect.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "API key {position} of {count} is empty or blank (from --api-key or GRASPD_API_KEY, a \
     comma-separated list): give every key at least one visible character, or no key at all \
     for a server without authentication"
)]
pub struct BlankApiKey {
    /// The key's position in the list, from 1.
    pub position: usize,
    /// How many keys the list has.
    pub count: usize,
}

impl ApiKeys {
    /// The keys, with surrounding whitespace removed; none at all turns auth off.
    ///
    /// # Errors
    /// [`BlankApiKey`] for a key that is empty or whitespace.
    pub fn new<S: AsRef<str>>(keys: impl IntoIterator<Item = S>) -> Result<Self, BlankApiKey> {
        let keys: Vec<String> = keys
            .into_iter()
            .map(|k| k.as_ref().trim().to_string())
            .collect();
        if let Some(i) = keys.iter().position(|k| k.is_empty()) {
            return Err(BlankApiKey {
                position: i + 1,
                count: keys.len(),
            });
        }
        Ok(Self(Arc::new(
            keys.iter()
                .map(|k| *blake3::hash(k.as_bytes()).as_bytes())
                .collect(),
        )))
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

/// Paths that need no key: probes of orchestrators and scrapers, and the web viewer's static
/// files (they carry no data; the page sends the key its user types with every API call).
pub fn exempt(path: &str) -> bool {
    matches!(path, "/healthz" | "/readyz" | "/metrics")
        || path.starts_with("/grpc.health.v1.Health/")
        || crate::rest::ui::is_viewer_path(path)
}

#[cfg(test)]
mod tests {
    use super::*;
    use axum::http::HeaderValue;

    #[test]
    fn bearer_tokens() {
        let off = ApiKeys::new(Vec::<String>::new()).unwrap();
        assert!(!off.enabled());
        assert!(off.check(&HeaderMap::new()).is_ok());
        let keys = ApiKeys::new(["alpha", " beta "]).unwrap();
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
        assert!(exempt("/") && exempt("/ui/viewer.js") && !exempt("/uix"));
    }

    #[test]
    fn a_blank_key_is_refused_not_ignored() {
        for (keys, position) in [
            (vec![""], 1),
            (vec!["", "", ""], 1),
            (vec![" "], 1),
            (vec!["alpha", "\t"], 2),
        ] {
            let e = ApiKeys::new(&keys).unwrap_err();
            assert_eq!(
                e,
                BlankApiKey {
                    position,
                    count: keys.len()
                },
                "{keys:?}"
            );
            assert!(e.to_string().contains("empty or blank"), "{e}");
        }
    }
}
