//! The gRPC adapter of `graspd serve`: `graspd.v1.GraspPlanner` over the service layer,
//! `grpc.health.v1.Health` following the service's readiness, and server reflection (v1 and
//! v1alpha, so grpcurl works).
//!
//! The protobuf code is generated at build time from `proto/graspd/v1/graspd.proto` (see
//! `build.rs`; protox, no protoc). Clients use
//! [`proto::grasp_planner_client::GraspPlannerClient`].

pub mod codec;
pub mod convert;
mod service;
pub mod status;
pub mod timeout;

pub use service::GraspPlannerService;

use crate::service::Service;
use tonic_health::ServingStatus;

/// The generated protobuf types and the tonic server and client of `graspd.v1`.
#[allow(clippy::all, clippy::pedantic, missing_docs, rustdoc::all)]
pub mod proto {
    tonic::include_proto!("graspd.v1");

    /// The encoded file descriptor set of `graspd/v1/graspd.proto` (served by reflection).
    pub const FILE_DESCRIPTOR_SET: &[u8] =
        include_bytes!(concat!(env!("OUT_DIR"), "/graspd_descriptor.bin"));
}

use proto::grasp_planner_server::{GraspPlannerServer, SERVICE_NAME};

async fn report(reporter: &tonic_health::server::HealthReporter, ready: bool) {
    let status = if ready {
        ServingStatus::Serving
    } else {
        ServingStatus::NotServing
    };
    reporter.set_service_status("", status).await;
    reporter.set_service_status(SERVICE_NAME, status).await;
}

/// The health service, its status following `service`'s readiness: set now, then updated
/// by a task on each change (the task ends when the service is dropped).
fn health(
    service: &Service,
) -> tonic_health::pb::health_server::HealthServer<impl tonic_health::pb::health_server::Health> {
    let (reporter, server) = tonic_health::server::health_reporter();
    let mut ready = service.subscribe_ready();
    // The reporter is new and not served yet: its lock is free, so this completes at once
    // (unconstrained: tokio's cooperative budget cannot make it wait).
    futures::executor::block_on(tokio::task::unconstrained(report(
        &reporter,
        *ready.borrow_and_update(),
    )));
    tokio::spawn(async move {
        while ready.changed().await.is_ok() {
            let now = *ready.borrow_and_update();
            report(&reporter, now).await;
        }
    });
    server
}

/// Every gRPC service of graspd as one set of routes. Must be called inside a tokio
/// runtime (it spawns the health task).
pub fn routes(service: Service) -> tonic::service::Routes {
    let reflection = || {
        tonic_reflection::server::Builder::configure()
            .register_encoded_file_descriptor_set(proto::FILE_DESCRIPTOR_SET)
            .register_encoded_file_descriptor_set(tonic_health::pb::FILE_DESCRIPTOR_SET)
    };
    let mut routes = tonic::service::Routes::new(health(&service)).add_service(
        codec::SizeLimitStatus(GraspPlannerServer::new(GraspPlannerService::new(service))),
    );
    // The descriptor sets are compiled in; failing to read them is a build bug, so serve
    // without reflection rather than not at all.
    match reflection().build_v1() {
        Ok(r) => routes = routes.add_service(r),
        Err(e) => tracing::error!(error = %e, "gRPC reflection v1 unavailable"),
    }
    match reflection().build_v1alpha() {
        Ok(r) => routes = routes.add_service(r),
        Err(e) => tracing::error!(error = %e, "gRPC reflection v1alpha unavailable"),
    }
    routes
}
