//! `graspd serve`: one tokio process, two listeners (gRPC and HTTP) over one [`Service`].
//!
//! [`start`] binds both listeners (port 0 picks free ports, for tests), preloads a directory
//! of meshes into the store, marks the service ready and returns a handle with the bound
//! addresses; [`Running::shutdown`] turns readiness off, stops accepting, lets in-flight
//! requests finish within the shutdown grace, then aborts what is left and joins both servers.
//!
//! Both servers go through the same [`crate::middleware`]: one [`OpsLayer`] (request ids,
//! tracing, request counts and latencies in the service's [`crate::telemetry`], API keys,
//! shutdown) and one accept loop per listener (plain TCP or TLS).

use crate::middleware::listener::{Incoming, Refusal, KEEPALIVE_INTERVAL, KEEPALIVE_TIMEOUT};
use crate::middleware::tls::{TlsAcceptors, TlsFiles};
use crate::middleware::{auth::ApiKeys, Ops, OpsLayer, Transport};
use crate::service::{
    MeshStore, ObjectStoreOptions, Service, ServiceConfig, ServiceError, StoreSpec, UploadMeta,
};
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

/// How to run the server.
#[derive(Debug, Clone)]
pub struct ServerConfig {
    /// gRPC listen address.
    pub grpc_addr: SocketAddr,
    /// HTTP (REST) listen address.
    pub http_addr: SocketAddr,
    /// The mesh store: a directory or an object-store URL.
    pub store: StoreSpec,
    /// Where uploads in progress are spooled with an object store (default: the system
    /// temporary directory; a local store always uses `DIR/staging`).
    pub staging_dir: Option<PathBuf>,
    /// Timeouts and retries of an object store.
    pub object_store: ObjectStoreOptions,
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
            store: StoreSpec::Local(PathBuf::from("data")),
            staging_dir: None,
            object_store: ObjectStoreOptions::default(),
            preload: None,
            service: ServiceConfig::default(),
        }
    }
}

/// Operations settings of the server (transport side), beside [`ServerConfig`].
#[derive(Debug, Clone)]
pub struct OpsConfig {
    /// Accepted bearer tokens (empty: no auth).
    pub api_keys: Vec<String>,
    /// TLS on both listeners.
    pub tls: Option<TlsFiles>,
    /// How long in-flight requests get to finish at shutdown before they are aborted.
    pub shutdown_grace: Duration,
    /// What each listener lets its clients hold (connections, header timeout).
    pub connections: crate::middleware::listener::ConnLimits,
}

impl Default for OpsConfig {
    fn default() -> Self {
        Self {
            api_keys: Vec::new(),
            tls: None,
            shutdown_grace: Duration::from_secs(10),
            connections: Default::default(),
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
    drain: crate::middleware::shutdown::Drain,
    grace: Duration,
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
    /// The TLS files are unusable.
    #[error("{0}")]
    Tls(String),
    /// An API key is blank.
    #[error("{0}")]
    ApiKey(#[from] crate::middleware::auth::BlankApiKey),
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
            p.extension()
                .and_then(|e| e.to_str())
                .is_some_and(|e| e.parse::<graspd_core::mesh::MeshFormat>().is_ok())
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
        let info = service
            .upload_bytes(meta, bytes, &Default::default())
            .await
            .map_err(|error| ServerError::Preload {
                path: path.clone(),
                error,
            })?;
        tracing::info!(mesh_id = %info.id, name = %info.name, "preloaded");
    }
    Ok(paths.len())
}

/// Starts the server with the default [`OpsConfig`] (no auth, no TLS, 10 s grace).
pub async fn start(config: ServerConfig) -> Result<Running, ServerError> {
    start_with(config, OpsConfig::default()).await
}

/// Starts the server: checks the API keys, opens the store, binds both listeners, preloads,
/// then serves.
///
/// # Errors
/// [`ServerError`]: a blank API key, unusable TLS files, a store that cannot be opened, an
/// address that cannot be bound, a preloaded mesh that fails.
pub async fn start_with(
    config: ServerConfig,
    ops_config: OpsConfig,
) -> Result<Running, ServerError> {
    // A blank key is refused before anything is opened or bound.
    let keys = ApiKeys::new(&ops_config.api_keys)?;
    let tls: Option<TlsAcceptors> = match &ops_config.tls {
        Some(files) => Some(crate::middleware::tls::acceptors(files).map_err(ServerError::Tls)?),
        None => None,
    };
    let store: Arc<dyn MeshStore> = crate::service::store::open(
        &config.store,
        config.staging_dir.clone(),
        &config.object_store,
    )
    .await
    .map_err(ServiceError::from)?;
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
    let ops = Ops {
        requests: service.telemetry().requests.clone(),
        keys,
        drain: Default::default(),
        errors: crate::middleware::ErrorRenderers {
            http: crate::rest::problem::render,
            grpc: crate::grpc::status::render,
        },
    };
    if ops.keys.enabled() {
        tracing::info!(
            keys = ops_config.api_keys.len(),
            "authentication on: API keys required"
        );
    } else {
        tracing::info!("authentication off: no API key configured");
    }
    let (shutdown, rx) = tokio::sync::watch::channel(false);
    let signal = |mut rx: tokio::sync::watch::Receiver<bool>| async move {
        let _ = rx.wait_for(|v| *v).await;
    };
    let serve_err = |e: std::io::Error| ServerError::Serve(e.to_string());
    let grpc = {
        let routes = crate::grpc::routes(service.clone());
        let incoming = Incoming::start(
            grpc_listener,
            tls.as_ref().map(|t| t.grpc.clone()),
            ops.drain.clone(),
            signal(rx.clone()),
            ops_config.connections,
            Refusal::Close,
        )
        .map_err(serve_err)?;
        let layer = OpsLayer::new(ops.clone(), Transport::Grpc);
        let stop = signal(rx.clone());
        tokio::spawn(async move {
            tonic::transport::Server::builder()
                .http2_keepalive_interval(Some(KEEPALIVE_INTERVAL))
                .http2_keepalive_timeout(Some(KEEPALIVE_TIMEOUT))
                .layer(layer)
                .add_routes(routes)
                .serve_with_incoming_shutdown(incoming.into_stream(), stop)
                .await
                .map_err(|e| e.to_string())
        })
    };
    let http = {
        let app =
            crate::rest::router(service.clone()).layer(OpsLayer::new(ops.clone(), Transport::Http));
        let incoming = Incoming::start(
            http_listener,
            tls.as_ref().map(|t| t.http.clone()),
            ops.drain.clone(),
            signal(rx.clone()),
            ops_config.connections,
            Refusal::Http,
        )
        .map_err(serve_err)?;
        let stop = signal(rx.clone());
        let limits = ops_config.connections;
        tokio::spawn(async move {
            crate::middleware::listener::serve_http(incoming, app, limits, stop).await;
            Ok::<(), String>(())
        })
    };
    service.set_ready(true);
    tracing::info!(%grpc_addr, %http_addr, tls = tls.is_some(), "graspd serving");
    Ok(Running {
        grpc_addr,
        http_addr,
        service,
        shutdown,
        tasks: vec![grpc, http],
        drain: ops.drain,
        grace: ops_config.shutdown_grace,
    })
}

/// How long each late step of a shutdown waits (after aborting requests, after closing
/// connections).
const STEP: Duration = Duration::from_secs(1);

impl Running {
    /// [`Running::shutdown_with_grace`] with the configured grace.
    pub async fn shutdown(self) -> Result<(), ServerError> {
        let grace = self.grace;
        self.shutdown_with_grace(grace).await
    }

    /// Shuts down: readiness off (`/readyz` 503, gRPC health NOT_SERVING), both listeners
    /// stop accepting, in-flight requests and streams get `grace` to finish; then they are
    /// aborted (503 / UNAVAILABLE; dropped streams cancel their computations), then every
    /// connection is closed, and both servers are joined.
    pub async fn shutdown_with_grace(self, grace: Duration) -> Result<(), ServerError> {
        self.service.set_ready(false);
        let _ = self.shutdown.send(true);
        tracing::info!(
            grace_s = grace.as_secs_f64(),
            "shutting down: not ready, not accepting, draining"
        );
        let aborts: Vec<_> = self.tasks.iter().map(|t| t.abort_handle()).collect();
        let mut joined = Box::pin(join(self.tasks));
        if let Ok(r) = tokio::time::timeout(grace, &mut joined).await {
            tracing::info!("drained");
            return r;
        }
        tracing::warn!("shutdown grace over: aborting the requests still in flight");
        self.drain.abort_requests();
        if let Ok(r) = tokio::time::timeout(STEP, &mut joined).await {
            return r;
        }
        self.drain.close_connections();
        if let Ok(r) = tokio::time::timeout(STEP, &mut joined).await {
            return r;
        }
        tracing::warn!("the servers did not stop: aborting them");
        for a in aborts {
            a.abort();
        }
        Ok(())
    }

    /// Serves until `signal` resolves, then shuts down ([`Running::shutdown`]); returns early
    /// with an error if a server stops by itself.
    pub async fn serve_until(
        mut self,
        signal: impl std::future::Future<Output = ()>,
    ) -> Result<(), ServerError> {
        let failed = tokio::select! {
            () = signal => None,
            (r, _, _) = futures::future::select_all(self.tasks.iter_mut()) => Some(r),
        };
        match failed {
            None => self.shutdown().await,
            Some(r) => {
                self.service.set_ready(false);
                let e = match r {
                    Ok(Ok(())) => "a server stopped by itself".to_string(),
                    Ok(Err(e)) => e,
                    Err(e) => e.to_string(),
                };
                Err(ServerError::Serve(e))
            }
        }
    }

    /// Waits until both servers stop (after [`Running::shutdown`] or a failure).
    pub async fn wait(self) -> Result<(), ServerError> {
        join(self.tasks).await
    }

    /// A sender that triggers shutdown (for signal handlers); the servers then stop as
    /// [`Running::shutdown`] would, but without its grace (they wait for every request).
    pub fn shutdown_trigger(&self) -> tokio::sync::watch::Sender<bool> {
        self.shutdown.clone()
    }
}

async fn join(tasks: Vec<tokio::task::JoinHandle<Result<(), String>>>) -> Result<(), ServerError> {
    for t in tasks {
        t.await
            .map_err(|e| ServerError::Serve(e.to_string()))?
            .map_err(ServerError::Serve)?;
    }
    Ok(())
}
