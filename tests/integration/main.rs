//! The server's integration tests, in one binary (one link of the server instead of one per
//! file): the CLI, both transports of the real server (in-process, or `graspd serve` as a
//! child), the service layer, operations and limits, durability under kill -9, the object
//! store against s3s-fs, the container entrypoint, the deployment manifests, the load
//! generator and the README's curl examples. Helpers are in `common`. `tests/cache_weight.rs`
//! stays a binary of its own: it counts every allocation of its process.
//!
//! `cargo test --release -p graspd --test integration [FILTER]`, e.g. `rest::` for one module.

mod common;

mod cli;
mod container;
mod crash;
mod deploy;
mod fuzz_corpus;
mod grpc;
mod limits;
mod loadgen;
mod object_store;
mod ops;
mod readme;
mod rest;
mod service;
