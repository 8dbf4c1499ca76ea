//! The REST adapter (placeholder until the adapter lands).

use crate::service::Service;

/// The HTTP router.
pub fn router(_service: Service) -> axum::Router {
    axum::Router::new()
}
