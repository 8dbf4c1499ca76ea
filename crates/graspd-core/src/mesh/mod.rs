//! Triangle meshes: loading (OBJ, STL, PLY, OFF), repair, description, and geometric queries.
//!
//! * [`load_bytes`] / [`load_path`] read a file into a [`RawMesh`] in metres, with typed
//!   [`MeshError`]s and resource caps ([`MeshLimits`]).
//! * [`Mesh::from_raw`] welds, drops degenerate (repeated-vertex) and duplicate triangles and orients faces
//!   outward ([`RepairOptions`]), then builds a BVH, normals, areas, mass properties and a
//!   [`MeshReport`].
//! * [`Mesh`] answers closest-point, ray, segment and inside queries and samples its surface.
//! * [`write`](mod@write) writes any [`RawMesh`] in every supported format.
//!
//! Units are SI throughout: metres, m², m³; inertia is given per kilogram (m²).

mod closest;
mod dedup;
mod error;
mod format;
mod hash;
mod load;
mod mass;
#[allow(clippy::module_inception)]
mod mesh;
mod orient;
mod query;
mod raw;
mod repair;
mod report;
mod sample;
pub(crate) mod surface_tree;
mod topology;
mod units;
mod weld;
pub mod write;

pub use error::MeshError;
pub use format::MeshFormat;
pub use load::{load_bytes, load_path, LoadOptions};
pub use mass::{mass_properties, MassProperties};
pub use mesh::Mesh;
pub use query::{RayHit, SurfacePoint};
pub use raw::RawMesh;
pub use repair::{RepairOptions, MAX_COORDINATE, MIN_EXTENT};
pub(crate) use report::units_warning;
pub use report::{BoundingBox, MeshReport};
pub use units::{MeshLimits, Units};
pub use write::{
    write_mesh, write_obj, write_off, write_ply_ascii, write_ply_binary, write_stl_ascii,
    write_stl_binary,
};

#[cfg(test)]
mod tests {
    use super::Mesh;

    #[test]
    fn mesh_is_send_and_sync() {
        fn check<T: Send + Sync>() {}
        check::<Mesh>();
    }
}
