//! Uploads: stream the bytes to a staging file while hashing them (the size cap is enforced
//! chunk by chunk, before anything is buffered whole), derive the content address from the
//! load options and the hash, parse once on the compute pool to validate the mesh and compute
//! its report, then commit to the store and warm the cache.

use super::types::{MeshId, MeshInfo, UploadMeta};
use super::{RequestContext, Service, ServiceError};
use crate::telemetry::Op;
use bytes::Bytes;
use futures::{Stream, StreamExt};
use graspd_core::mesh::{LoadOptions, Mesh, MeshFormat, Units};
use std::sync::Arc;
use tokio::io::AsyncWriteExt;

/// The content address of bytes read with `format` and `units`: the first 128 bits of
/// BLAKE3 over a versioned header of the options and the BLAKE3 hash of the bytes.
pub fn mesh_id(content_hash: &blake3::Hash, format: MeshFormat, units: Units) -> MeshId {
    let mut h = blake3::Hasher::new();
    h.update(b"graspd.mesh.v1\n");
    h.update(format.extension().as_bytes());
    h.update(b"\n");
    h.update(units.name().as_bytes());
    h.update(b"\n");
    h.update(content_hash.as_bytes());
    MeshId::from_digest(&h.finalize())
}

/// Removes a staging file when dropped unless it was committed.
struct Staged(Option<std::path::PathBuf>);

impl Drop for Staged {
    fn drop(&mut self) {
        if let Some(p) = self.0.take() {
            let _ = std::fs::remove_file(p);
        }
    }
}

fn now_ms() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_millis() as u64)
        .unwrap_or(0)
}

impl Service {
    /// `UploadMesh`: stores the mesh in `body` and returns its metadata. Idempotent: the same
    /// bytes with the same options return the existing mesh. Nothing is stored unless the
    /// mesh parses; the store is never left with a partial mesh. An overloaded pool refuses
    /// the upload before its body is read (`Overloaded`); the parse takes an admission
    /// ticket and must finish by the request's deadline (`DeadlineExceeded`).
    ///
    /// The body goes to the staging file only, never into memory whole: the file is read
    /// back inside the compute jobs that detect its format and parse it, so the bytes of
    /// uploads in memory at once are at most those of the jobs running (one per compute
    /// thread), however many uploads arrive together.
    pub async fn upload_mesh<S>(
        &self,
        meta: UploadMeta,
        body: S,
        ctx: &RequestContext,
    ) -> Result<MeshInfo, ServiceError>
    where
        S: Stream<Item = Result<Bytes, ServiceError>> + Send,
    {
        let start = std::time::Instant::now();
        let deadline = self.deadline(ctx);
        let (explicit, units) = (meta.format, meta.units);
        if let Some(n) = &meta.name {
            if n.len() > 255 || n.chars().any(char::is_control) {
                return Err(ServiceError::invalid(
                    "name",
                    "must be at most 255 characters, without control characters",
                ));
            }
        }
        // Refused before a byte is read when the pool is already full (the parse takes its own
        // ticket later).
        drop(self.admit()?);
        let limits = self.config().mesh_limits;
        let max = limits.max_bytes as u64;
        let path = self
            .store()
            .staging_dir()
            .join(format!("upload-{}.tmp", uuid_like()));
        let mut staged = Staged(Some(path.clone()));
        let staging_error = |what: &str, e: std::io::Error| {
            if super::store::is_disk_full(&e) {
                ServiceError::InsufficientStorage {
                    message: format!(
                        "cannot {what} the staging file: the disk is full ({}): {e}",
                        super::store::free_space(&path)
                    ),
                }
            } else {
                ServiceError::Unavailable {
                    message: format!("cannot {what} the staging file: {e}"),
                }
            }
        };
        let mut file = tokio::fs::File::create(&path)
            .await
            .map_err(|e| staging_error("create", e))?;
        let mut hasher = blake3::Hasher::new();
        let mut size_bytes = 0u64;
        let mut body = std::pin::pin!(body);
        while let Some(chunk) = body.next().await {
            let chunk = chunk?;
            if size_bytes + chunk.len() as u64 > max {
                return Err(ServiceError::TooLarge {
                    limit: "max_mesh_bytes".into(),
                    value: size_bytes + chunk.len() as u64,
                    max,
                });
            }
            hasher.update(&chunk);
            file.write_all(&chunk)
                .await
                .map_err(|e| staging_error("write", e))?;
            size_bytes += chunk.len() as u64;
        }
        file.flush().await.map_err(|e| staging_error("write", e))?;
        drop(file);
        if size_bytes == 0 {
            return Err(ServiceError::InvalidMesh {
                message: "the upload is empty: send the mesh file's bytes".into(),
            });
        }
        let hint = meta
            .name
            .as_deref()
            .and_then(|n| std::path::Path::new(n).extension())
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        // The staged file, read back on a compute thread.
        let staged_bytes = {
            let path = path.clone();
            move || {
                std::fs::read(&path).map_err(|e| ServiceError::Unavailable {
                    message: format!("cannot read the staging file back: {e}"),
                })
            }
        };
        let format = match explicit {
            Some(f) => f,
            None => {
                let _ticket = self.admit()?;
                let read = staged_bytes.clone();
                let detect = self.pool().run(Op::Parse, move || {
                    Ok::<_, ServiceError>(MeshFormat::detect(&read()?, hint.as_deref())?)
                });
                match tokio::time::timeout_at(deadline, detect).await {
                    Ok(r) => r??,
                    Err(_) => return Err(self.deadline_exceeded(start)),
                }
            }
        };
        let id = mesh_id(&hasher.finalize(), format, units);
        if let Some(existing) = self.store().info(&id).await? {
            return Ok(existing);
        }
        // One commit per address at a time; a concurrent upload of the same mesh waits here
        // and then finds it stored.
        let _commit = self.commit_lock(&id).lock().await;
        if let Some(existing) = self.store().info(&id).await? {
            return Ok(existing);
        }
        let opts = LoadOptions {
            format: Some(format),
            units,
            limits,
            name: meta.name.clone(),
        };
        let _ticket = self.admit()?;
        let parse = self.pool().run(Op::Parse, move || {
            Ok::<_, ServiceError>(Mesh::load_bytes(&staged_bytes()?, &opts)?)
        });
        // Past the deadline the parse future is dropped: a parse still queued is skipped.
        let mesh = match tokio::time::timeout_at(deadline, parse).await {
            Ok(r) => r??,
            Err(_) => return Err(self.deadline_exceeded(start)),
        };
        let info = MeshInfo {
            id: id.clone(),
            name: meta.name.unwrap_or_default(),
            format,
            units,
            size_bytes,
            created_unix_ms: now_ms(),
            report: mesh.report().clone(),
        };
        self.store().put(&path, &info).await?;
        staged.0 = None;
        self.cache().insert(&id, Arc::new(mesh)).await;
        tracing::info!(mesh_id = %id, name = %info.name, triangles = info.report.triangles, "mesh stored");
        Ok(info)
    }

    /// Uploads a whole in-memory file (preloading, tests).
    pub async fn upload_bytes(
        &self,
        meta: UploadMeta,
        bytes: Vec<u8>,
        ctx: &RequestContext,
    ) -> Result<MeshInfo, ServiceError> {
        self.upload_mesh(meta, futures::stream::iter([Ok(Bytes::from(bytes))]), ctx)
            .await
    }
}

/// A unique staging-file suffix (time, process and a counter).
fn uuid_like() -> String {
    use std::sync::atomic::{AtomicU64, Ordering};
    static N: AtomicU64 = AtomicU64::new(0);
    format!(
        "{}-{}-{}",
        std::process::id(),
        now_ms(),
        N.fetch_add(1, Ordering::Relaxed)
    )
}
