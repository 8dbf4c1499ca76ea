//! The parsed-mesh cache: meshes with their BVH, bounded by an estimate of their memory
//! (`--cache-bytes`). Concurrent requests for one uncached mesh parse it once (moka's
//! single-flight `try_get_with`).

use super::types::MeshId;
use crate::telemetry::CacheFamilies;
use graspd_core::mesh::Mesh;
use std::sync::Arc;

/// Heap bytes of a parsed mesh, linear in its vertices and triangles: 92 B per vertex and
/// 360 B per triangle, as counted by a global allocator over boxes, spheres and cylinders of
/// 768 to 12,288 triangles (`tests/cache_weight.rs`, which keeps this within -20 %/+25 % of
/// the truth): the vertices, triangles, normals, areas, adjacency and surface tree (the
/// contact patches' node sums, ~90 B per triangle) of [`Mesh`], and parry's copy of them with
/// its BVH and topology.
pub fn mesh_weight(mesh: &Mesh) -> u64 {
    let v = mesh.vertices().len() as u64;
    let t = mesh.triangles().len() as u64;
    1024 + v * 92 + t * 360
}

/// A bounded cache of parsed meshes by id, counting its hits and misses.
#[derive(Clone)]
pub struct MeshCache {
    cache: moka::future::Cache<MeshId, Arc<Mesh>>,
    families: CacheFamilies,
}

impl MeshCache {
    /// A cache holding at most about `max_bytes` of parsed meshes, counting its lookups in
    /// `families`.
    pub fn new(max_bytes: u64, families: CacheFamilies) -> Self {
        let cache = moka::future::Cache::builder()
            .max_capacity(max_bytes)
            .weigher(|_k: &MeshId, m: &Arc<Mesh>| mesh_weight(m).min(u32::MAX as u64) as u32)
            .build();
        Self { cache, families }
    }

    /// Entries and their weighted size (bytes), after pending maintenance.
    pub async fn usage(&self) -> (u64, u64) {
        self.cache.run_pending_tasks().await;
        (self.cache.entry_count(), self.cache.weighted_size())
    }

    /// The cached mesh, or the result of `load` (run once however many callers wait).
    pub async fn get_or_load<E, F>(&self, id: &MeshId, load: F) -> Result<Arc<Mesh>, Arc<E>>
    where
        E: Send + Sync + 'static,
        F: std::future::Future<Output = Result<Arc<Mesh>, E>>,
    {
        if let Some(m) = self.cache.get(id).await {
            self.families.hits.inc();
            return Ok(m);
        }
        self.families.misses.inc();
        self.cache.try_get_with(id.clone(), load).await
    }

    /// Puts a mesh parsed elsewhere (by an upload).
    pub async fn insert(&self, id: &MeshId, mesh: Arc<Mesh>) {
        self.cache.insert(id.clone(), mesh).await;
    }

    /// Drops a mesh.
    pub async fn remove(&self, id: &MeshId) {
        self.cache.invalidate(id).await;
    }
}
