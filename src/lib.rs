//! graspd: grasp planning for parallel-jaw grippers.
//!
//! A synchronous library: meshes, contacts and grasp maps, friction cones, the min-norm
//! contact-force problem, grasp quality metrics and the planner. Units are SI throughout
//! (metres, kilograms, seconds, newtons, radians).

pub mod approach;
pub mod contact;
pub mod export;
pub mod forces;
pub mod friction_cone;
pub mod grasp;
pub mod grasp_map;
pub mod gripper;
pub mod grpc;
mod json;
pub mod mesh;
pub mod metrics;
pub mod middleware;
pub mod planner;
pub mod rest;
pub mod schema;
pub mod score;
pub mod server;
pub mod service;
pub mod shapes;
pub mod wrench;
