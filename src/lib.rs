//! graspd: the grasp-planning service over [`graspd_core`].
//!
//! `graspd serve` is one tokio process with two listeners, gRPC ([`grpc`]) and REST
//! ([`rest`]), over one service layer ([`service`]): the durable mesh store, the parsed-mesh
//! cache, the compute pool, request limits and deadlines. [`middleware`] is the tower layer
//! both transports share; [`server`] assembles them. The mechanics, metrics and planner are
//! in [`graspd_core`], which depends on none of this.

pub mod grpc;
pub mod middleware;
pub mod rest;
pub mod server;
pub mod service;
