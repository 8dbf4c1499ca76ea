//! The local-directory backend of the mesh store.

use super::{MeshStore, StoreError};
use crate::service::types::{MeshId, MeshInfo};
use async_trait::async_trait;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::RwLock;

/// The local-directory backend: `DIR/meshes/<id>.mesh` holds the bytes and
/// `DIR/meshes/<id>.json` the metadata (the commit record); `DIR/staging/` holds uploads in
/// progress and is emptied at start-up. Every write goes to a temporary file, is fsynced,
/// renamed into place, and the directory is fsynced.
pub struct LocalStore {
    root: PathBuf,
    meshes: PathBuf,
    staging: PathBuf,
    index: RwLock<std::collections::BTreeMap<MeshId, MeshInfo>>,
}

impl LocalStore {
    /// Opens (creating if needed) a store under `root` and scans it: metadata records are
    /// read, meshes are not parsed. Orphan byte files (an upload killed before its commit)
    /// and stale staging files are removed.
    pub fn open(root: impl AsRef<Path>) -> Result<Self, StoreError> {
        let root = root.as_ref().to_path_buf();
        let err = |m: String| StoreError {
            full: false,
            backend: format!("local directory {}", root.display()),
            message: m,
        };
        let meshes = root.join("meshes");
        let staging = root.join("staging");
        for d in [&meshes, &staging] {
            std::fs::create_dir_all(d)
                .map_err(|e| err(format!("cannot create {}: {e}", d.display())))?;
        }
        for entry in std::fs::read_dir(&staging).map_err(|e| err(e.to_string()))? {
            let _ = std::fs::remove_file(entry.map_err(|e| err(e.to_string()))?.path());
        }
        let mut index = std::collections::BTreeMap::new();
        let mut bins = Vec::new();
        for entry in std::fs::read_dir(&meshes).map_err(|e| err(e.to_string()))? {
            let path = entry.map_err(|e| err(e.to_string()))?.path();
            let (Some(stem), Some(ext)) = (
                path.file_stem().and_then(|s| s.to_str()),
                path.extension().and_then(|s| s.to_str()),
            ) else {
                continue;
            };
            match ext {
                "json" if MeshId::is_valid(stem) => {
                    let text = std::fs::read(&path)
                        .map_err(|e| err(format!("{}: {e}", path.display())))?;
                    match serde_json::from_slice::<MeshInfo>(&text) {
                        Ok(info)
                            if info.id == stem && meshes.join(format!("{stem}.mesh")).exists() =>
                        {
                            index.insert(info.id.clone(), info);
                        }
                        Ok(_) | Err(_) => {
                            tracing::warn!(path = %path.display(), "ignoring an unreadable or mismatched mesh record");
                        }
                    }
                }
                "mesh" => bins.push((stem.parse::<MeshId>().ok(), path.clone())),
                "tmp" => {
                    let _ = std::fs::remove_file(&path);
                }
                _ => {}
            }
        }
        for (id, path) in bins {
            if !id.is_some_and(|id| index.contains_key(&id)) {
                tracing::warn!(path = %path.display(), "removing mesh bytes without a committed record");
                let _ = std::fs::remove_file(path);
            }
        }
        Ok(Self {
            root,
            meshes,
            staging,
            index: RwLock::new(index),
        })
    }

    fn error(&self, message: impl Into<String>) -> StoreError {
        StoreError {
            full: false,
            backend: self.describe(),
            message: message.into(),
        }
    }
}

/// Writes `bytes` to `dest` durably: temporary file, fsync, rename, fsync of the directory.
fn write_durable(dest: &Path, bytes: &[u8]) -> std::io::Result<()> {
    static N: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = N.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = dest.with_extension(format!("json.{}-{n}.tmp", std::process::id()));
    let written = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, dest)
    })();
    if let Err(e) = written {
        // Nothing half-written stays behind (a full disk fails the write or the fsync).
        let _ = std::fs::remove_file(&tmp);
        return Err(e);
    }
    sync_dir(dest)
}

fn sync_dir(path: &Path) -> std::io::Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::File::open(dir)?.sync_all()?;
    }
    Ok(())
}

#[async_trait]
impl MeshStore for LocalStore {
    fn describe(&self) -> String {
        format!("local directory {}", self.root.display())
    }

    fn staging_dir(&self) -> &Path {
        &self.staging
    }

    async fn put(&self, staged: &Path, info: &MeshInfo) -> Result<(), StoreError> {
        if self
            .index
            .read()
            .expect("index lock")
            .contains_key(&info.id)
        {
            let _ = tokio::fs::remove_file(staged).await;
            return Ok(());
        }
        let bin = self.meshes.join(format!("{}.mesh", info.id));
        let rec = self.meshes.join(format!("{}.json", info.id));
        let staged = staged.to_path_buf();
        let record = serde_json::to_vec_pretty(info).map_err(|e| self.error(e.to_string()))?;
        let meshes = self.meshes.clone();
        tokio::task::spawn_blocking(move || -> std::io::Result<()> {
            std::fs::File::open(&staged)?.sync_all()?;
            std::fs::rename(&staged, &bin)?;
            let committed = sync_dir(&bin).and_then(|()| write_durable(&rec, &record));
            if committed.is_err() {
                // Without its record the bytes are an orphan: remove them now rather than at
                // the next start-up.
                let _ = std::fs::remove_file(&bin);
                let _ = sync_dir(&bin);
            }
            committed
        })
        .await
        .map_err(|e| self.error(e.to_string()))?
        .map_err(|e| {
            let full = super::is_disk_full(&e);
            let mut err = self.error(if full {
                format!(
                    "cannot store mesh {}: the disk is full ({}): {e}",
                    info.id,
                    super::free_space(&meshes)
                )
            } else {
                format!("cannot store mesh {}: {e}", info.id)
            });
            err.full = full;
            err
        })?;
        self.index
            .write()
            .expect("index lock")
            .insert(info.id.clone(), info.clone());
        Ok(())
    }

    async fn info(&self, id: &MeshId) -> Result<Option<MeshInfo>, StoreError> {
        Ok(self.index.read().expect("index lock").get(id).cloned())
    }

    async fn list(
        &self,
        after: Option<&MeshId>,
        limit: usize,
    ) -> Result<Vec<MeshInfo>, StoreError> {
        use std::ops::Bound;
        let index = self.index.read().expect("index lock");
        let lower = match after {
            Some(a) => Bound::Excluded(a.clone()),
            None => Bound::Unbounded,
        };
        Ok(index
            .range((lower, Bound::Unbounded))
            .take(limit)
            .map(|(_, v)| v.clone())
            .collect())
    }

    async fn read(&self, id: &MeshId) -> Result<Option<Vec<u8>>, StoreError> {
        if !self.index.read().expect("index lock").contains_key(id) {
            return Ok(None);
        }
        let path = self.meshes.join(format!("{id}.mesh"));
        match tokio::fs::read(&path).await {
            Ok(b) => Ok(Some(b)),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(self.error(format!("cannot read {}: {e}", path.display()))),
        }
    }

    async fn delete(&self, id: &MeshId) -> Result<bool, StoreError> {
        if self.index.write().expect("index lock").remove(id).is_none() {
            return Ok(false);
        }
        let rec = self.meshes.join(format!("{id}.json"));
        let bin = self.meshes.join(format!("{id}.mesh"));
        tokio::task::spawn_blocking(move || -> std::io::Result<()> {
            std::fs::remove_file(&rec)?;
            sync_dir(&rec)?;
            match std::fs::remove_file(&bin) {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(e),
                _ => sync_dir(&bin),
            }
        })
        .await
        .map_err(|e| self.error(e.to_string()))?
        .map_err(|e| self.error(format!("cannot delete mesh {id}: {e}")))?;
        Ok(true)
    }

    async fn usage(&self) -> Result<(u64, u64), StoreError> {
        let index = self.index.read().expect("index lock");
        Ok((
            index.len() as u64,
            index.values().map(|i| i.size_bytes).sum(),
        ))
    }
}
