//! Where uploaded meshes live: a small async trait with two backends, a durable local
//! directory ([`LocalStore`]) and an object store shared by several replicas
//! ([`ObjectMeshStore`]: S3 and S3-compatible servers, Google Cloud Storage, Azure Blob
//! Storage, through the `object_store` crate).
//!
//! An upload is first spooled to a staging file (hashed while it is written); `put` then makes
//! it durable and visible under its content address. A mesh is visible only once its metadata
//! record is committed, so a crash at any moment leaves either the old state or the new one.

mod local;
mod object;
mod spec;

pub use local::LocalStore;
pub use object::{ObjectMeshStore, ObjectStoreOptions};
pub use spec::StoreSpec;

use super::error::ServiceError;
use super::types::{MeshId, MeshInfo};
use async_trait::async_trait;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A failure of the backend itself (disk, network): reported as UNAVAILABLE, or as
/// INSUFFICIENT_STORAGE when its disk is full.
#[derive(Debug, thiserror::Error)]
#[error("mesh store {backend}: {message}")]
pub struct StoreError {
    /// Which backend.
    pub backend: String,
    /// What failed.
    pub message: String,
    /// Whether it failed because its disk is full.
    pub full: bool,
}

impl From<StoreError> for ServiceError {
    fn from(e: StoreError) -> Self {
        if e.full {
            ServiceError::InsufficientStorage {
                message: e.to_string(),
            }
        } else {
            ServiceError::Unavailable {
                message: e.to_string(),
            }
        }
    }
}

/// Whether an I/O error says the disk (or the quota) is full.
pub fn is_disk_full(e: &std::io::Error) -> bool {
    matches!(
        e.kind(),
        std::io::ErrorKind::StorageFull | std::io::ErrorKind::QuotaExceeded
    )
}

/// The free space left for unprivileged writes on the file system holding `path`, as "N bytes
/// free" (or why it is unknown).
pub fn free_space(path: &std::path::Path) -> String {
    match rustix::fs::statvfs(path) {
        Ok(s) => format!("{} bytes free", s.f_bavail.saturating_mul(s.f_frsize)),
        Err(e) => format!("free space unknown: {e}"),
    }
}

/// Persistent storage of mesh bytes and their [`MeshInfo`], keyed by content address.
#[async_trait]
pub trait MeshStore: Send + Sync + 'static {
    /// A one-line description for logs (`local directory ./data`, `s3://bucket/prefix`).
    fn describe(&self) -> String;
    /// A directory for staging files of uploads in progress (on the same file system as the
    /// store when it is local, so that `put` can rename).
    fn staging_dir(&self) -> &Path;
    /// Makes the staged file durable under `info.id` with its metadata, and consumes it (moved
    /// into place or removed). Idempotent.
    async fn put(&self, staged: &Path, info: &MeshInfo) -> Result<(), StoreError>;
    /// The metadata of a mesh, if stored.
    async fn info(&self, id: &MeshId) -> Result<Option<MeshInfo>, StoreError>;
    /// Up to `limit` meshes with ids after `after`, in id order.
    async fn list(&self, after: Option<&MeshId>, limit: usize)
        -> Result<Vec<MeshInfo>, StoreError>;
    /// The stored bytes of a mesh, if stored.
    async fn read(&self, id: &MeshId) -> Result<Option<Vec<u8>>, StoreError>;
    /// Deletes a mesh; whether it existed.
    async fn delete(&self, id: &MeshId) -> Result<bool, StoreError>;
    /// Number of meshes and their total bytes.
    async fn usage(&self) -> Result<(u64, u64), StoreError>;
}

/// Opens the store that `spec` names. A local directory is created and scanned; an object
/// store is built from the URL and the provider's usual environment variables, then probed
/// with one listing so that a wrong bucket, endpoint or credential fails at start-up with the
/// provider's message. `staging` is where an object store's uploads in progress are spooled
/// (default: the system temporary directory); a local store always stages in `DIR/staging`,
/// on its own file system, so that a commit is a rename.
pub async fn open(
    spec: &StoreSpec,
    staging: Option<PathBuf>,
    options: &ObjectStoreOptions,
) -> Result<Arc<dyn MeshStore>, StoreError> {
    match spec {
        StoreSpec::Local(dir) => {
            let dir = dir.clone();
            let store = tokio::task::spawn_blocking(move || LocalStore::open(dir))
                .await
                .map_err(|e| StoreError {
                    full: false,
                    backend: spec.to_string(),
                    message: e.to_string(),
                })??;
            Ok(Arc::new(store))
        }
        StoreSpec::Object(url) => {
            let store = ObjectMeshStore::open(url, staging, options)?;
            store.probe().await?;
            Ok(Arc::new(store))
        }
    }
}
