//! `graspd serve`: one tokio process, two listeners (gRPC and HTTP) over one [`Service`].
//!
//! [`start`] binds both listeners (port 0 picks free ports, for tests), preloads a directory
//! of meshes into the store, marks the service ready and returns a handle with the bound
//! addresses; [`Running::shutdown`] turns readiness off, stops accepting, lets in-flight
//! requests finish and joins both servers.

use crate::service::{LocalStore, MeshStore, Service, ServiceConfig, ServiceError, UploadMeta};
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;

/// How to run the server.
#[derive(Debug, Clone)]
pub struct ServerConfig {
    /// gRPC listen address.
    pub grpc_addr: SocketAddr,
    /// HTTP (REST) listen address.
    pub http_addr: SocketAddr,
    /// Store directory.
    pub store: PathBuf,
    /// Mesh files to upload at start-up (idempotent: already stored meshes are skipped).
    pub preload: Option<PathBuf>,
    /// Service settings.
    pub service: ServiceConfig,
}

impl Default for ServerConfig {
    fn default() -> Self {
        Self {
            grpc_addr: ([127, 0, 0, 1], 50051).into(),
            http_addr: ([127, 0, 0, 1], 8080).into(),
            store: PathBuf::from("data"),
            preload: None,
            service: ServiceConfig::default(),
        }
    }
}

/// A running server.
pub struct Running {
    /// Bound gRPC address.
    pub grpc_addr: SocketAddr,
    /// Bound HTTP address.
    pub http_addr: SocketAddr,
    /// The service (shared with the adapters).
    pub service: Service,
    shutdown: tokio::sync::watch::Sender<bool>,
    tasks: Vec<tokio::task::JoinHandle<Result<(), String>>>,
}

/// Why the server could not start or stopped with an error.
#[derive(Debug, thiserror::Error)]
pub enum ServerError {
    /// A listener could not be bound.
    #[error("cannot listen on {addr}: {source}")]
    Bind {
        /// The address.
        addr: SocketAddr,
        /// Why.
        source: std::io::Error,
    },
    /// The store or the service could not be opened.
    #[error("{0}")]
    Service(#[from] ServiceError),
    /// A preloaded mesh failed.
    #[error("preloading {path}: {error}")]
    Preload {
        /// The file.
        path: PathBuf,
        /// Why.
        error: ServiceError,
    },
    /// A transport failed while serving.
    #[error("server: {0}")]
    Serve(String),
}

/// Uploads every mesh file of `dir` (sorted by name; non-mesh files are skipped).
pub async fn preload(service: &Service, dir: &std::path::Path) -> Result<usize, ServerError> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| ServerError::Serve(format!("cannot read {}: {e}", dir.display())))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.extension().and_then(|e| e.to_str()).is_some_and(|e| {
                matches!(
                    e.to_ascii_lowercase().as_str(),
                    "obj" | "stl" | "ply" | "off"
                )
            })
        })
        .collect();
    paths.sort();
    for path in &paths {
        let bytes = std::fs::read(path)
            .map_err(|e| ServerError::Serve(format!("cannot read {}: {e}", path.display())))?;
        let meta = UploadMeta {
            name: path
                .file_name()
                .and_then(|n| n.to_str())
                .map(str::to_string),
            ..UploadMeta::default()
        };
        let info =
            service
                .upload_bytes(meta, bytes)
                .await
                .map_err(|error| ServerError::Preload {
                    path: path.clone(),
                    error,
                })?;
        tracing::info!(mesh_id = %info.id, name = %info.name, "preloaded");
    }
    Ok(paths.len())
}

/// Starts the server: opens the store, binds both listeners, preloads, then serves.
pub async fn start(config: ServerConfig) -> Result<Running, ServerError> {
    let store: Arc<dyn MeshStore> =
        Arc::new(LocalStore::open(&config.store).map_err(ServiceError::from)?);
    tracing::info!(store = %store.describe(), "store opened");
    let service = Service::new(config.service.clone(), store)?;
    let grpc_listener = tokio::net::TcpListener::bind(config.grpc_addr)
        .await
        .map_err(|source| ServerError::Bind {
            addr: config.grpc_addr,
            source,
        })?;
    let http_listener = tokio::net::TcpListener::bind(config.http_addr)
        .await
        .map_err(|source| ServerError::Bind {
            addr: config.http_addr,
            source,
        })?;
    let grpc_addr = grpc_listener
        .local_addr()
        .map_err(|e| ServerError::Serve(e.to_string()))?;
    let http_addr = http_listener
        .local_addr()
        .map_err(|e| ServerError::Serve(e.to_string()))?;
    if let Some(dir) = &config.preload {
        let n = preload(&service, dir).await?;
        tracing::info!(meshes = n, dir = %dir.display(), "preload done");
    }
    let (shutdown, rx) = tokio::sync::watch::channel(false);
    let signal = |mut rx: tokio::sync::watch::Receiver<bool>| async move {
        let _ = rx.wait_for(|v| *v).await;
    };
    let grpc = {
        let routes = crate::grpc::routes(service.clone());
        // Small streamed messages: no Nagle delay (it costs ~40 ms per response otherwise).
        let incoming = tokio_stream::StreamExt::map(
            tokio_stream::wrappers::TcpListenerStream::new(grpc_listener),
            |conn| {
                conn.inspect(|tcp| {
                    let _ = tcp.set_nodelay(true);
                })
            },
        );
        let stop = signal(rx.clone());
        tokio::spawn(async move {
            tonic::transport::Server::builder()
                .add_routes(routes)
                .serve_with_incoming_shutdown(incoming, stop)
                .await
                .map_err(|e| e.to_string())
        })
    };
    let http = {
        let app = crate::rest::router(service.clone());
        let stop = signal(rx.clone());
        tokio::spawn(async move {
            use axum::serve::ListenerExt;
            let listener = http_listener.tap_io(|tcp| {
                let _ = tcp.set_nodelay(true);
            });
            axum::serve(listener, app)
                .with_graceful_shutdown(stop)
                .await
                .map_err(|e| e.to_string())
        })
    };
    service.set_ready(true);
    tracing::info!(%grpc_addr, %http_addr, "graspd serving");
    Ok(Running {
        grpc_addr,
        http_addr,
        service,
        shutdown,
        tasks: vec![grpc, http],
    })
}

impl Running {
    /// Readiness off, stop accepting, let in-flight requests finish, join both servers.
    pub async fn shutdown(self) -> Result<(), ServerError> {
        self.service.set_ready(false);
        let _ = self.shutdown.send(true);
        self.wait().await
    }

    /// Waits until both servers stop (after [`Running::shutdown`] or a failure).
    pub async fn wait(self) -> Result<(), ServerError> {
        for t in self.tasks {
            t.await
                .map_err(|e| ServerError::Serve(e.to_string()))?
                .map_err(ServerError::Serve)?;
        }
        Ok(())
    }

    /// A sender that triggers shutdown (for signal handlers).
    pub fn shutdown_trigger(&self) -> tokio::sync::watch::Sender<bool> {
        self.shutdown.clone()
    }
}
