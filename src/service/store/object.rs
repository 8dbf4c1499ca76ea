//! The object-store backend of the mesh store: S3 and S3-compatible servers, Google Cloud
//! Storage and Azure Blob Storage through the `object_store` crate, so that several replicas
//! share one bucket.
//!
//! Layout under the URL's prefix: `<id>.mesh` holds the bytes, `<id>.json` the metadata, the
//! commit record. `put` writes the bytes first, then the record; S3, GCS and Azure all give
//! read-after-write consistency for new objects, so a replica that sees a record can read its
//! bytes. A crash between the two writes leaves unreferenced bytes, which a later upload of
//! the same mesh overwrites with the same content. Nothing is cached here: the service's
//! parsed-mesh cache sits above the store.

use super::{MeshStore, StoreError};
use crate::service::types::MeshId;
use crate::service::types::MeshInfo;
use async_trait::async_trait;
use futures::{StreamExt, TryStreamExt};
use object_store::path::Path as ObjectPath;
use object_store::{ObjectStore, ObjectStoreExt, PutPayload};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Network settings of an object store: how long one request may take and how failures are
/// retried. Short by default so that an outage turns into UNAVAILABLE within seconds instead
/// of the crate's default of minutes. Provider environment variables (`AWS_TIMEOUT`, ...)
/// take precedence.
#[derive(Debug, Clone)]
pub struct ObjectStoreOptions {
    /// Timeout of one HTTP request (s).
    pub timeout: Duration,
    /// Timeout of establishing a connection (s).
    pub connect_timeout: Duration,
    /// Retries of a failed request (with exponential back-off from 100 ms).
    pub max_retries: usize,
    /// No retry starts later than this after the first attempt (s).
    pub retry_timeout: Duration,
}

impl Default for ObjectStoreOptions {
    fn default() -> Self {
        Self {
            timeout: Duration::from_secs(10),
            connect_timeout: Duration::from_secs(2),
            max_retries: 2,
            retry_timeout: Duration::from_secs(5),
        }
    }
}

/// How long a computed [`MeshStore::usage`] is reused: it lists the whole prefix.
const USAGE_TTL: Duration = Duration::from_secs(15);

/// Records fetched at once when listing.
const LIST_FETCHES: usize = 8;

/// A mesh store in a bucket (see the module documentation for the layout).
pub struct ObjectMeshStore {
    store: Arc<dyn ObjectStore>,
    url: String,
    prefix: ObjectPath,
    staging: PathBuf,
    usage: Mutex<Option<(Instant, (u64, u64))>>,
    /// Whether the last request to the store got an answer (a cached usage is reused only
    /// then, so `graspd_store_up` follows an outage at once).
    healthy: AtomicBool,
}

impl ObjectMeshStore {
    /// Builds the client for `url` (`s3://bucket/prefix`, `gs://...`, `az://container/prefix`,
    /// `memory://`) with the provider's environment variables: for S3 `AWS_ACCESS_KEY_ID`,
    /// `AWS_SECRET_ACCESS_KEY`, `AWS_REGION`, `AWS_ENDPOINT` (an S3-compatible server) and
    /// `AWS_ALLOW_HTTP=true` (a plain-HTTP endpoint); for GCS `GOOGLE_SERVICE_ACCOUNT` or
    /// `GOOGLE_APPLICATION_CREDENTIALS`; for Azure `AZURE_STORAGE_ACCOUNT_NAME` and
    /// `AZURE_STORAGE_ACCOUNT_KEY`. Nothing is sent yet (see [`Self::probe`]).
    pub fn open(
        url: &url::Url,
        staging: Option<PathBuf>,
        options: &ObjectStoreOptions,
    ) -> Result<Self, StoreError> {
        let describe = url.to_string();
        let err = |m: String| StoreError {
            full: false,
            backend: describe.clone(),
            message: m,
        };
        let store = build(url, options).map_err(|e| err(e.to_string()))?;
        let prefix = ObjectPath::parse(url.path().trim_matches('/'))
            .map_err(|e| err(format!("bad prefix {:?}: {e}", url.path())))?;
        let staging = staging.unwrap_or_else(|| std::env::temp_dir().join("graspd-staging"));
        std::fs::create_dir_all(&staging)
            .map_err(|e| err(format!("cannot create {}: {e}", staging.display())))?;
        remove_stale_uploads(&staging);
        Ok(Self {
            store,
            url: describe,
            prefix,
            staging,
            usage: Mutex::new(None),
            healthy: AtomicBool::new(true),
        })
    }

    /// One listing request: fails with the provider's message when the bucket, the endpoint or
    /// the credentials are wrong.
    pub async fn probe(&self) -> Result<(), StoreError> {
        self.store
            .list_with_delimiter(Some(&self.prefix))
            .await
            .map(|_| ())
            .map_err(|e| self.error("cannot list the bucket", e))
    }

    fn key(&self, id: &MeshId, ext: &str) -> ObjectPath {
        self.prefix.clone().join(format!("{id}.{ext}"))
    }

    fn error(&self, what: &str, e: object_store::Error) -> StoreError {
        self.healthy.store(false, Ordering::Relaxed);
        StoreError {
            full: false,
            backend: self.url.clone(),
            message: format!("{what}: {e}"),
        }
    }

    /// The object's bytes, `None` when it does not exist.
    async fn get(&self, key: &ObjectPath, what: &str) -> Result<Option<bytes::Bytes>, StoreError> {
        let got = match self.store.get(key).await {
            Ok(g) => g.bytes().await,
            Err(e) => Err(e),
        };
        match got {
            Ok(b) => {
                self.healthy.store(true, Ordering::Relaxed);
                Ok(Some(b))
            }
            Err(object_store::Error::NotFound { .. }) => {
                self.healthy.store(true, Ordering::Relaxed);
                Ok(None)
            }
            Err(e) => Err(self.error(what, e)),
        }
    }

    fn parse_record(&self, id: &MeshId, bytes: &[u8]) -> Option<MeshInfo> {
        match serde_json::from_slice::<MeshInfo>(bytes) {
            Ok(info) if info.id == *id => Some(info),
            _ => {
                tracing::warn!(store = %self.url, mesh_id = %id, "ignoring an unreadable or mismatched mesh record");
                None
            }
        }
    }

    /// The stem of `location` if it is `<prefix>/<id>.<ext>` with a valid id (directly under
    /// the prefix: a deeper prefix is another store's namespace).
    fn id_of(&self, location: &ObjectPath, ext: &str) -> Option<MeshId> {
        if location.parts().count() != self.prefix.parts().count() + 1 {
            return None;
        }
        let name = location.filename()?;
        let stem = name.strip_suffix(ext)?.strip_suffix('.')?;
        stem.parse().ok()
    }
}

/// Staged uploads untouched for this long belong to a process that died (an upload in progress
/// writes its file as the bytes arrive and ends by its deadline, 60 s by default).
const STALE_UPLOAD: Duration = Duration::from_secs(3600);

/// Removes the `upload-*.tmp` files of `dir` older than [`STALE_UPLOAD`], left by a process
/// killed mid-upload. Only old files: other live processes may share the directory.
fn remove_stale_uploads(dir: &Path) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name();
        let name = name.to_string_lossy();
        let old = entry
            .metadata()
            .and_then(|m| m.modified())
            .ok()
            .and_then(|t| t.elapsed().ok())
            .is_some_and(|age| age > STALE_UPLOAD);
        if name.starts_with("upload-") && name.ends_with(".tmp") && old {
            tracing::warn!(path = %entry.path().display(), "removing a stale staged upload");
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

/// The `object_store` client for `url`, with `options` unless the environment sets them.
fn build(
    url: &url::Url,
    options: &ObjectStoreOptions,
) -> object_store::Result<Arc<dyn ObjectStore>> {
    use object_store::{BackoffConfig, ClientConfigKey, RetryConfig};
    let retry = RetryConfig {
        backoff: BackoffConfig::default(),
        max_retries: options.max_retries,
        retry_timeout: options.retry_timeout,
    };
    let timeouts = [
        (ClientConfigKey::Timeout, options.timeout),
        (ClientConfigKey::ConnectTimeout, options.connect_timeout),
    ];
    // Client settings from the environment (AWS_TIMEOUT, ...) win over ours.
    let unset = |env_prefix: &str, key: &ClientConfigKey| {
        std::env::var_os(format!("{env_prefix}{}", key.as_ref().to_ascii_uppercase())).is_none()
    };
    let secs = |d: Duration| format!("{}ms", d.as_millis());
    Ok(match url.scheme() {
        "s3" | "s3a" => {
            let mut b = object_store::aws::AmazonS3Builder::from_env()
                .with_url(url.as_str())
                .with_retry(retry);
            for (k, d) in timeouts {
                if unset("AWS_", &k) {
                    b = b.with_config(object_store::aws::AmazonS3ConfigKey::Client(k), secs(d));
                }
            }
            Arc::new(b.build()?)
        }
        "gs" => {
            let mut b = object_store::gcp::GoogleCloudStorageBuilder::from_env()
                .with_url(url.as_str())
                .with_retry(retry);
            for (k, d) in timeouts {
                if unset("GOOGLE_", &k) {
                    b = b.with_config(object_store::gcp::GoogleConfigKey::Client(k), secs(d));
                }
            }
            Arc::new(b.build()?)
        }
        "az" | "azure" | "abfs" | "abfss" => {
            let mut b = object_store::azure::MicrosoftAzureBuilder::from_env()
                .with_url(url.as_str())
                .with_retry(retry);
            for (k, d) in timeouts {
                if unset("AZURE_", &k) {
                    b = b.with_config(object_store::azure::AzureConfigKey::Client(k), secs(d));
                }
            }
            Arc::new(b.build()?)
        }
        "memory" => Arc::new(object_store::memory::InMemory::new()),
        other => {
            return Err(object_store::Error::Generic {
                store: "graspd",
                source: format!("unsupported object store scheme {other:?}").into(),
            })
        }
    })
}

#[async_trait]
impl MeshStore for ObjectMeshStore {
    fn describe(&self) -> String {
        self.url.clone()
    }

    fn staging_dir(&self) -> &Path {
        &self.staging
    }

    async fn put(&self, staged: &Path, info: &MeshInfo) -> Result<(), StoreError> {
        let bytes = tokio::fs::read(staged).await.map_err(|e| StoreError {
            full: false,
            backend: self.url.clone(),
            message: format!("cannot read the staged upload {}: {e}", staged.display()),
        })?;
        let record = serde_json::to_vec_pretty(info).map_err(|e| StoreError {
            full: false,
            backend: self.url.clone(),
            message: e.to_string(),
        })?;
        let what = format!("cannot store mesh {}", info.id);
        self.store
            .put(&self.key(&info.id, "mesh"), PutPayload::from(bytes))
            .await
            .map_err(|e| self.error(&what, e))?;
        self.store
            .put(&self.key(&info.id, "json"), PutPayload::from(record))
            .await
            .map_err(|e| self.error(&what, e))?;
        self.healthy.store(true, Ordering::Relaxed);
        *self.usage.lock().expect("usage lock") = None;
        // Committed: the staged copy is no longer needed (a local store renames it instead).
        if let Err(e) = tokio::fs::remove_file(staged).await {
            tracing::warn!(path = %staged.display(), error = %e, "cannot remove a staged upload");
        }
        Ok(())
    }

    async fn info(&self, id: &MeshId) -> Result<Option<MeshInfo>, StoreError> {
        let what = format!("cannot read the record of mesh {id}");
        Ok(self
            .get(&self.key(id, "json"), &what)
            .await?
            .and_then(|b| self.parse_record(id, &b)))
    }

    async fn list(
        &self,
        after: Option<&MeshId>,
        limit: usize,
    ) -> Result<Vec<MeshInfo>, StoreError> {
        // `<id>.json` sorts before `<id>.mesh`, and every key of a later id after both.
        let offset = after.map(|a| self.key(a, "mesh"));
        let listing = match &offset {
            Some(o) => self.store.list_with_offset(Some(&self.prefix), o),
            None => self.store.list(Some(&self.prefix)),
        };
        let mut listing = std::pin::pin!(listing);
        let mut out = Vec::new();
        let mut exhausted = false;
        // A record can vanish between the listing and its read (deleted by another replica):
        // list on until the page is full or the listing ends, so a short page means the end.
        while out.len() < limit && !exhausted {
            let mut ids = Vec::new();
            while ids.len() < limit - out.len() {
                let Some(meta) = listing
                    .try_next()
                    .await
                    .map_err(|e| self.error("cannot list the meshes", e))?
                else {
                    exhausted = true;
                    break;
                };
                if offset.as_ref().is_some_and(|o| meta.location <= *o) {
                    continue;
                }
                if let Some(id) = self.id_of(&meta.location, "json") {
                    ids.push(id);
                }
            }
            let infos: Vec<Option<MeshInfo>> = futures::stream::iter(ids)
                .map(|id| async move { self.info(&id).await })
                .buffered(LIST_FETCHES)
                .try_collect()
                .await?;
            out.extend(infos.into_iter().flatten());
        }
        Ok(out)
    }

    async fn read(&self, id: &MeshId) -> Result<Option<Vec<u8>>, StoreError> {
        let what = format!("cannot read mesh {id}");
        Ok(self
            .get(&self.key(id, "mesh"), &what)
            .await?
            .map(|b| b.to_vec()))
    }

    async fn delete(&self, id: &MeshId) -> Result<bool, StoreError> {
        let what = format!("cannot delete mesh {id}");
        let record = self.key(id, "json");
        match self.store.head(&record).await {
            Ok(_) => {}
            Err(object_store::Error::NotFound { .. }) => return Ok(false),
            Err(e) => return Err(self.error(&what, e)),
        }
        // The record first: once it is gone the mesh is no longer visible.
        for key in [record, self.key(id, "mesh")] {
            match self.store.delete(&key).await {
                Ok(()) | Err(object_store::Error::NotFound { .. }) => {}
                Err(e) => return Err(self.error(&what, e)),
            }
        }
        *self.usage.lock().expect("usage lock") = None;
        Ok(true)
    }

    async fn usage(&self) -> Result<(u64, u64), StoreError> {
        if let Some((at, usage)) = *self.usage.lock().expect("usage lock") {
            if at.elapsed() < USAGE_TTL && self.healthy.load(Ordering::Relaxed) {
                return Ok(usage);
            }
        }
        let mut records = std::collections::HashSet::new();
        let mut sizes = Vec::new();
        let mut listing = std::pin::pin!(self.store.list(Some(&self.prefix)));
        while let Some(meta) = listing
            .try_next()
            .await
            .map_err(|e| self.error("cannot list the meshes", e))?
        {
            if let Some(id) = self.id_of(&meta.location, "json") {
                records.insert(id.to_string());
            } else if let Some(id) = self.id_of(&meta.location, "mesh") {
                sizes.push((id.to_string(), meta.size));
            }
        }
        let bytes = sizes
            .iter()
            .filter(|(id, _)| records.contains(id))
            .map(|(_, s)| *s)
            .sum();
        let usage = (records.len() as u64, bytes);
        self.healthy.store(true, Ordering::Relaxed);
        *self.usage.lock().expect("usage lock") = Some((Instant::now(), usage));
        Ok(usage)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn info(id: &str, report: &graspd_core::mesh::MeshReport) -> MeshInfo {
        MeshInfo {
            id: id.parse().unwrap(),
            name: "t.stl".into(),
            format: graspd_core::mesh::MeshFormat::Stl,
            units: graspd_core::mesh::Units::M,
            size_bytes: 3,
            created_unix_ms: 0,
            report: report.clone(),
        }
    }

    #[tokio::test]
    async fn put_list_read_delete_in_memory() {
        let tmp = tempfile::tempdir().unwrap();
        let url = url::Url::parse("memory://").unwrap();
        let s = ObjectMeshStore::open(
            &url,
            Some(tmp.path().to_path_buf()),
            &ObjectStoreOptions::default(),
        )
        .unwrap();
        s.probe().await.unwrap();
        let mesh = graspd_core::mesh::Mesh::from_raw(
            graspd_core::shapes::box_mesh(nalgebra::Vector3::new(0.1, 0.1, 0.1)),
            &Default::default(),
        )
        .unwrap();
        let ids: Vec<MeshId> = (0..5)
            .map(|i| format!("{i:032x}").parse().unwrap())
            .collect();
        for id in ids.iter().rev() {
            let staged = tmp.path().join(format!("{id}.tmp"));
            std::fs::write(&staged, b"abc").unwrap();
            s.put(&staged, &info(id.as_str(), mesh.report()))
                .await
                .unwrap();
            assert!(!staged.exists(), "put consumes the staged file");
        }
        let all: Vec<MeshId> = s
            .list(None, 10)
            .await
            .unwrap()
            .into_iter()
            .map(|i| i.id)
            .collect();
        assert_eq!(all, ids);
        let page: Vec<MeshId> = s
            .list(Some(&ids[1]), 2)
            .await
            .unwrap()
            .into_iter()
            .map(|i| i.id)
            .collect();
        assert_eq!(page, ids[2..4]);
        assert_eq!(s.read(&ids[0]).await.unwrap().unwrap(), b"abc");
        assert_eq!(s.usage().await.unwrap(), (5, 15));
        assert!(s.delete(&ids[0]).await.unwrap());
        assert!(!s.delete(&ids[0]).await.unwrap());
        assert!(s.info(&ids[0]).await.unwrap().is_none());
        assert!(s.read(&ids[0]).await.unwrap().is_none());
        assert_eq!(s.usage().await.unwrap(), (4, 12));
    }
}
