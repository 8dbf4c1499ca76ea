//! graspd-core: grasp planning for parallel-jaw grippers, as a plain synchronous library.
//!
//! The report's method (the Berkeley EECS 106B grasp-planning report) and what graspd adds
//! to it, grouped by concept:
//!
//! | module | what |
//! | --- | --- |
//! | [`mesh`] | OBJ/STL/PLY/OFF readers and writers, repair, the mesh report, mass properties, geometric queries |
//! | [`mechanics`] | wrenches, contacts, friction cones, the grasp map (eq. 1), `contact_forces_exist` (eq. 2) |
//! | [`metrics`] | force closure, gravity resistance, Ferrari-Canny (sampled and exact), robust force closure |
//! | [`grasp`] | grasps as users give them (contacts, or a tip pose + opening), closing the fingers on a mesh |
//! | [`gripper`] | parallel-jaw grippers, their presets, box geometry, collision checking, the approach search |
//! | [`score`] | the one scoring request and function: the requested metrics of a grasp on a mesh |
//! | [`planner`] | candidate sampling, scoring, approach search, ranked 4x4 gripper poses |
//! | [`shapes`] | generators of the sample solids |
//! | [`export`] | a glTF 2.0 binary writer, and a plan as a scene |
//!
//! It runs no async runtime, opens no sockets and keeps no store: the server (`graspd`) and
//! every other front end call it. Units are SI throughout (metres, kilograms, seconds,
//! newtons, radians); conversions happen only where a mesh is read (`--units`).
//!
//! # Example
//!
//! Score a grasp on a box: two contacts on opposite faces, half-way up.
//!
//! ```
//! use graspd_core::grasp::GraspSpec;
//! use graspd_core::mesh::{Mesh, RepairOptions};
//! use graspd_core::score::{score_spec, Metric, ScoreSettings};
//! use nalgebra::Vector3;
//!
//! // A 5 x 4 x 6 cm box standing on z = 0 (metres).
//! let raw = graspd_core::shapes::box_mesh(Vector3::new(0.05, 0.04, 0.06));
//! let mesh = Mesh::from_raw(raw, &RepairOptions::default()).unwrap();
//! let grasp = GraspSpec {
//!     contacts: Some(vec![[-0.025, 0.0, 0.03], [0.025, 0.0, 0.03]]),
//!     ..GraspSpec::default()
//! };
//! let settings = ScoreSettings {
//!     metrics: vec![Metric::ForceClosure, Metric::GravityResistance],
//!     ..ScoreSettings::default()
//! };
//! let score = score_spec(&mesh, &grasp, 0, &settings).unwrap();
//! assert_eq!(score.force_closure, Some(true));
//! // The least contact force (N) that holds the 0.25 kg box against gravity.
//! assert!(score.gravity_resistance.unwrap() < 10.0);
//! ```
//!
//! [`planner::plan`] plans grasps; `examples/score.rs` and `examples/plan.rs` are whole
//! programs.

mod json;
#[cfg(feature = "openapi")]
pub mod schema;

pub mod export;
pub mod grasp;
pub mod gripper;
pub mod mechanics;
pub mod mesh;
pub mod metrics;
pub mod number;
pub mod planner;
pub mod score;
pub mod shapes;
