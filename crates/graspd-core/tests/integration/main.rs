//! The core's integration tests, in one binary (one link instead of one per file): each
//! module checks one part of the public API against independent truth (closed forms,
//! test-side geometry, other crates), with the shared fixtures in `common`.
//!
//! `cargo test --release -p graspd-core --test integration [FILTER]`, e.g. `planner::` for one
//! module.

mod common;

mod dependencies;
mod export_glb;
mod gripper;
mod invariance;
mod mechanics;
mod mesh_formats;
mod mesh_fuzz;
mod mesh_reference;
mod planner;
mod robot;
mod shapes;
