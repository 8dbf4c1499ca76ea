//! graspd: the grasp-planning service over [`graspd_core`].
//!
//! `graspd serve` is one tokio process with two listeners, gRPC ([`grpc`]) and REST
//! ([`rest`]), over one service layer ([`service`]): the durable mesh store, the parsed-mesh
//! cache, the compute pool, request limits and deadlines. [`middleware`] is the tower layer
//! both transports share; [`telemetry`] owns every Prometheus family of `GET /metrics`;
//! [`server`] assembles them. The mechanics, grasp-quality metrics and planner are in
//! [`graspd_core`], which depends on none of this.

#[doc(hidden)]
pub mod fuzzing;
pub mod grpc;
pub mod middleware;
pub mod rest;
pub mod server;
pub mod service;
pub mod telemetry;
