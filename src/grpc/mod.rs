//! The gRPC adapter (placeholder until the adapter lands).

use crate::service::Service;

/// Every gRPC service of graspd as one set of routes.
pub fn routes(_service: Service) -> tonic::service::Routes {
    tonic::service::Routes::default()
}
