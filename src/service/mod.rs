//! The service layer: one implementation of every operation of `graspd serve`, shared by the
//! gRPC adapter ([`crate::grpc`]) and the REST adapter ([`crate::rest`]).
//!
//! Every operation is a method of [`Service`], one file per operation family:
//!
//! | operation | method | file |
//! | --- | --- | --- |
//! | `UploadMesh`, `POST /v1/meshes` | [`Service::upload_mesh`] | `upload.rs` |
//! | `GetMesh`, `GET /v1/meshes/{id}` | [`Service::get_mesh`] | `meshes.rs` |
//! | `ListMeshes`, `GET /v1/meshes` | [`Service::list_meshes`] | `meshes.rs` |
//! | `DeleteMesh`, `DELETE /v1/meshes/{id}` | [`Service::delete_mesh`] | `meshes.rs` |
//! | `ScoreGrasps`, `POST /v1/meshes/{id}/score` | [`Service::score`] | `score.rs` |
//! | `PlanGrasps`, `POST /v1/meshes/{id}/plan` | [`Service::plan`] | `plan.rs` |
//! | `GET /v1/meshes/{id}/geometry` (GLB) | [`Service::mesh_glb`] | `scene.rs` |
//! | `POST /v1/meshes/{id}/plan` with `Accept: model/gltf-binary` | [`Service::plan_glb`] | `scene.rs` |
//!
//! The score and plan streams carry their own guarantee (complete, or ending with one error;
//! a plan ends with its summary), so the adapters only convert; [`collect_scores`] and
//! [`collect_plan`] gather them for a one-document answer.
//!
//! It owns the mesh store ([`MeshStore`]), the parsed-mesh cache ([`MeshCache`]), the
//! compute pool ([`ComputePool`]) and its [`Telemetry`], whose families the pool, the cache
//! and the service count in as things happen. Compute runs only on the pool; results come
//! back through bounded channels or the coalescing [`EventQueue`], so a slow client slows
//! only its own stream, and a dropped stream stops its computation.

mod cache;
mod compute;
mod error;
mod events;
mod limits;
mod meshes;
mod plan;
mod scene;
mod score;
pub mod store;
mod types;
mod upload;

pub use cache::{mesh_weight, MeshCache};
pub use compute::{ComputePool, Ticket};
pub use error::{ErrorKind, KindCodes, ServiceError, CLIENT_CLOSED_REQUEST};
pub use events::EventQueue;
pub use limits::{RequestContext, RequestLimits};
pub use plan::collect_plan;
pub use scene::GLB_MEDIA_TYPE;
pub use score::collect_scores;
pub use store::{
    LocalStore, MeshStore, ObjectMeshStore, ObjectStoreOptions, StoreError, StoreSpec,
};
pub use types::{
    InvalidMeshId, ItemError, ListMeshesRequest, MeshId, MeshInfo, MeshPage, PlanCall,
    PlanStreamEvent, PlanSummary, ScoreItem, ScoreRequest, UploadMeta, DEFAULT_PAGE_SIZE,
    MAX_PAGE_SIZE,
};

use crate::telemetry::Telemetry;
use graspd_core::mesh::MeshLimits;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Settings of the service layer.
#[derive(Debug, Clone)]
pub struct ServiceConfig {
    /// Compute threads (0: one per core).
    pub compute_threads: usize,
    /// Budget of the parsed-mesh cache (bytes, estimated).
    pub cache_bytes: u64,
    /// Caps on uploaded meshes (bytes, triangles, vertices).
    pub mesh_limits: MeshLimits,
    /// Caps on requests (samples, candidates, d_theta, grasps per batch, JSON size/depth).
    pub limits: RequestLimits,
    /// Score jobs of one request in flight at once (its share of the pool).
    pub score_in_flight: usize,
    /// Compute requests admitted beyond one per compute thread; past `compute threads +
    /// max_queue` requests at once, more are refused with `Overloaded` (429 /
    /// RESOURCE_EXHAUSTED).
    pub max_queue: usize,
    /// Deadline of a request that gives none (the earlier of the two applies).
    pub default_timeout: Duration,
}

impl Default for ServiceConfig {
    fn default() -> Self {
        Self {
            compute_threads: 0,
            cache_bytes: 1 << 30,
            mesh_limits: MeshLimits::default(),
            limits: RequestLimits::default(),
            score_in_flight: 8,
            max_queue: 64,
            default_timeout: Duration::from_secs(60),
        }
    }
}

/// The service: cheap to clone (everything is shared).
#[derive(Clone)]
pub struct Service {
    inner: Arc<Inner>,
}

struct Inner {
    config: ServiceConfig,
    limits: RequestLimits,
    store: Arc<dyn MeshStore>,
    cache: MeshCache,
    pool: ComputePool,
    ready: tokio::sync::watch::Sender<bool>,
    telemetry: Telemetry,
    /// Striped locks serialising the commits of one content address (concurrent uploads of
    /// the same mesh parse and store it once).
    commit_locks: Vec<tokio::sync::Mutex<()>>,
}

impl Service {
    /// A service over `store`, with its own [`Telemetry`] (every family registered, nothing
    /// exposed until an adapter renders it: [`Service::telemetry`]).
    pub fn new(config: ServiceConfig, store: Arc<dyn MeshStore>) -> Result<Self, ServiceError> {
        let telemetry = Telemetry::new();
        let pool = ComputePool::new(config.compute_threads, telemetry.compute.clone())?;
        let cache = MeshCache::new(config.cache_bytes, telemetry.cache.clone());
        Ok(Self {
            inner: Arc::new(Inner {
                limits: config.limits,
                config,
                store,
                cache,
                pool,
                ready: tokio::sync::watch::Sender::new(false),
                telemetry,
                commit_locks: (0..64).map(|_| tokio::sync::Mutex::new(())).collect(),
            }),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &ServiceConfig {
        &self.inner.config
    }

    /// The request limits in force.
    pub fn limits(&self) -> &RequestLimits {
        &self.inner.limits
    }

    /// An admission ticket for a compute request, or `Overloaded` at once.
    pub fn admit(&self) -> Result<Ticket, ServiceError> {
        self.inner.pool.admit(self.inner.config.max_queue)
    }

    /// The deadline of a request: the earlier of its own and `default_timeout` from now.
    pub fn deadline(&self, ctx: &RequestContext) -> tokio::time::Instant {
        let default = tokio::time::Instant::now() + self.inner.config.default_timeout;
        match ctx.deadline {
            Some(d) => tokio::time::Instant::from_std(d).min(default),
            None => default,
        }
    }

    /// A `DeadlineExceeded` for a request started at `start`, counted.
    pub(crate) fn deadline_exceeded(&self, start: Instant) -> ServiceError {
        self.inner.telemetry.service.deadline_exceeded.inc();
        ServiceError::DeadlineExceeded {
            elapsed: start.elapsed(),
        }
    }

    /// The store.
    pub fn store(&self) -> &Arc<dyn MeshStore> {
        &self.inner.store
    }

    /// The cache.
    pub fn cache(&self) -> &MeshCache {
        &self.inner.cache
    }

    /// The compute pool.
    pub fn pool(&self) -> &ComputePool {
        &self.inner.pool
    }

    /// Its families: the compute pool's, the cache's, its own (parses, deadlines exceeded,
    /// readiness) and those the transports' middleware counts requests in; `GET /metrics`
    /// renders them ([`Telemetry::render`]).
    pub fn telemetry(&self) -> &Telemetry {
        &self.inner.telemetry
    }

    /// Meshes parsed from the store so far (cache misses that really parsed).
    pub fn parses(&self) -> u64 {
        self.inner.telemetry.service.parses.get()
    }

    /// The commit lock of a content address.
    pub(crate) fn commit_lock(&self, id: &MeshId) -> &tokio::sync::Mutex<()> {
        let h = u64::from_str_radix(&id.as_str()[..16], 16).unwrap_or(0);
        &self.inner.commit_locks[(h % self.inner.commit_locks.len() as u64) as usize]
    }

    /// Whether the service takes traffic (readiness; gRPC health follows it).
    pub fn is_ready(&self) -> bool {
        *self.inner.ready.borrow()
    }

    /// Readiness changes, for the gRPC health service.
    pub fn subscribe_ready(&self) -> tokio::sync::watch::Receiver<bool> {
        self.inner.ready.subscribe()
    }

    /// Sets readiness (and `graspd_ready`).
    pub fn set_ready(&self, ready: bool) {
        self.inner.ready.send_replace(ready);
        self.inner.telemetry.service.ready.set(i64::from(ready));
    }
}
