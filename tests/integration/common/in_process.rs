//! `graspd::server` started inside the test process, on ephemeral loopback ports, over a fresh
//! store directory.

use graspd::server::{OpsConfig, Running, ServerConfig};
use graspd::service::ServiceConfig;
use std::path::PathBuf;

/// The project's sample meshes (`meshes/`).
pub fn meshes_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("meshes")
}

/// The default service on two compute threads.
pub fn two_threads() -> ServiceConfig {
    ServiceConfig {
        compute_threads: 2,
        ..ServiceConfig::default()
    }
}

/// Starts a server with `service` and `ops`, the sample meshes preloaded when `preload`; the
/// store directory lives as long as the returned guard.
pub async fn start(
    service: ServiceConfig,
    preload: bool,
    ops: OpsConfig,
) -> (Running, tempfile::TempDir) {
    let store = tempfile::tempdir().unwrap();
    let running = graspd::server::start_with(
        ServerConfig {
            grpc_addr: "127.0.0.1:0".parse().unwrap(),
            http_addr: "127.0.0.1:0".parse().unwrap(),
            store: store.path().into(),
            preload: preload.then(meshes_dir),
            service,
            ..ServerConfig::default()
        },
        ops,
    )
    .await
    .unwrap();
    (running, store)
}
