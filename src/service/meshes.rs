//! The mesh operations: `GetMesh`, `ListMeshes`, `DeleteMesh`, and the parsed mesh of an id
//! (from the cache, or read from the store and parsed once) that score and plan work on.
//! `UploadMesh` is in [`super::upload`].

use super::types::{
    ListMeshesRequest, MeshId, MeshInfo, MeshPage, DEFAULT_PAGE_SIZE, MAX_PAGE_SIZE,
};
use super::{RequestContext, Service, ServiceError};
use crate::telemetry::Op;
use graspd_core::mesh::{LoadOptions, Mesh};
use std::sync::Arc;
use std::time::Instant;

/// `NotFound` for a mesh id.
fn not_found(id: &MeshId) -> ServiceError {
    ServiceError::NotFound {
        what: "mesh",
        id: id.to_string(),
    }
}

impl Service {
    /// `GetMesh`: the stored mesh's metadata and report.
    pub async fn get_mesh(&self, id: &MeshId) -> Result<MeshInfo, ServiceError> {
        self.inner
            .store
            .info(id)
            .await?
            .ok_or_else(|| not_found(id))
    }

    /// `ListMeshes`: a page of meshes in id order.
    pub async fn list_meshes(&self, req: &ListMeshesRequest) -> Result<MeshPage, ServiceError> {
        let size = req.page_size.unwrap_or(DEFAULT_PAGE_SIZE);
        if size == 0 || size > MAX_PAGE_SIZE {
            return Err(ServiceError::invalid(
                "page_size",
                format!("must be between 1 and {MAX_PAGE_SIZE}, got {size}"),
            ));
        }
        let after = match req.page_token.as_deref().filter(|t| !t.is_empty()) {
            Some(t) => Some(t.parse::<MeshId>().map_err(|_| {
                ServiceError::invalid(
                    "page_token",
                    "not a token returned as next_page_token by a previous page",
                )
            })?),
            None => None,
        };
        let mut meshes = Vec::new();
        let mut cursor = after;
        let mut exhausted = false;
        while meshes.len() < size as usize && !exhausted {
            let batch = self
                .inner
                .store
                .list(cursor.as_ref(), size as usize)
                .await?;
            exhausted = batch.len() < size as usize;
            cursor = batch.last().map(|m| m.id.clone()).or(cursor);
            meshes.extend(
                batch
                    .into_iter()
                    .filter(|m| req.name.as_ref().is_none_or(|n| &m.name == n)),
            );
        }
        meshes.truncate(size as usize);
        let next_page_token = if exhausted && meshes.len() < size as usize {
            String::new()
        } else {
            meshes.last().map(|m| m.id.to_string()).unwrap_or_default()
        };
        Ok(MeshPage {
            meshes,
            next_page_token,
        })
    }

    /// `DeleteMesh`.
    pub async fn delete_mesh(&self, id: &MeshId) -> Result<(), ServiceError> {
        self.inner.cache.remove(id).await;
        if self.inner.store.delete(id).await? {
            // Again: a load that read the store before the delete may have cached it since.
            self.inner.cache.remove(id).await;
            Ok(())
        } else {
            Err(not_found(id))
        }
    }

    /// The parsed mesh for `id`, from the cache or parsed once from the store, by the
    /// request's deadline. (The caller holds the request's admission ticket.)
    pub async fn mesh(&self, id: &MeshId, ctx: &RequestContext) -> Result<Arc<Mesh>, ServiceError> {
        let start = Instant::now();
        let deadline = self.deadline(ctx);
        match tokio::time::timeout_at(deadline, self.load_mesh(id)).await {
            Ok(r) => r,
            Err(_) => Err(self.deadline_exceeded(start)),
        }
    }

    /// The cache is asked first, so a parsed mesh is served without a round trip to the store
    /// (and while the store is unreachable); on a miss the record and the bytes are read.
    async fn load_mesh(&self, id: &MeshId) -> Result<Arc<Mesh>, ServiceError> {
        let this = self.clone();
        let id_owned = id.clone();
        let load = async move {
            let info = this.get_mesh(&id_owned).await?;
            let bytes = this
                .inner
                .store
                .read(&info.id)
                .await?
                .ok_or_else(|| not_found(&info.id))?;
            let opts = LoadOptions {
                format: Some(info.format),
                units: info.units,
                limits: this.inner.config.mesh_limits,
                name: Some(info.name.clone()).filter(|n| !n.is_empty()),
            };
            this.inner.telemetry.service.parses.inc();
            let mesh = this
                .inner
                .pool
                .run(Op::Parse, move || Mesh::load_bytes(&bytes, &opts))
                .await??;
            Ok::<_, ServiceError>(Arc::new(mesh))
        };
        self.inner
            .cache
            .get_or_load(id, load)
            .await
            .map_err(|e| (*e).clone())
    }
}
