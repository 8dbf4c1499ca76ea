//! Generators of the project's own sample objects (closed-form solids).
//!
//! Every generator returns a closed, watertight, welded (shared vertices), consistently
//! outward-wound triangle mesh in metres, with z as the axis of symmetry and the lowest
//! point on `z = 0`:
//!
//! - [`box_mesh`], [`box_mesh_subdivided`], [`cylinder`], [`cylinder_subdivided`],
//!   [`uv_sphere`], [`icosphere`], [`torus`]: primitives;
//! - [`solid_of_revolution`] (open profile, axis to axis) and [`revolve_closed_profile`]
//!   (closed profile off the axis, genus 1): revolve a validated `(r, z)` profile;
//! - [`pawn`], [`nozzle`] and [`sample_objects`]: the sample set.
//!
//! The samples are meant to be written by `graspd gen-meshes --out meshes/` as
//! `box.stl` (binary), `box.obj`, `cylinder.ply` (binary), `sphere.off`, `pawn.obj` and
//! `nozzle.stl` (ASCII), using the `crate::mesh` writers.

mod primitives;
mod profile;
mod revolve;
mod samples;
mod thin;

pub use primitives::{
    box_mesh, box_mesh_subdivided, cylinder, cylinder_subdivided, icosphere, torus, uv_sphere,
};
pub use profile::ShapeError;
pub use revolve::{revolve_closed_profile, solid_of_revolution};
pub use samples::{
    nozzle, nozzle_profile, pawn, pawn_profile, sample_objects, SampleObject, PAWN_SCALE,
};
pub use thin::{bottle, cup, mug, thin_objects, tray, tube};
