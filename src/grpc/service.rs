//! `graspd.v1.GraspPlanner` over the service layer: convert, call, convert back.
//!
//! Response streams wrap the service's streams, so when tonic drops a response stream (the
//! client cancelled or went away) the service stream is dropped with it, which stops the
//! computation behind it.

use super::convert::{input, output, plan};
use super::proto::grasp_planner_server::GraspPlanner;
use super::proto::{self, upload_mesh_request::Payload};
use super::status::from_client_stream;
use super::timeout::parse_grpc_timeout;
use crate::service::{RequestContext, Service, ServiceError};
use futures::stream::{BoxStream, StreamExt};
use tonic::{Request, Response, Status, Streaming};
use tracing::Instrument;

/// The gRPC service: a thin adapter over [`Service`].
#[derive(Clone)]
pub struct GraspPlannerService {
    service: Service,
}

impl GraspPlannerService {
    /// The adapter over `service`.
    pub fn new(service: Service) -> Self {
        Self { service }
    }
}

/// The request's context: its deadline from the `grpc-timeout` header (tonic passes the
/// header through; the response stream's own deadline is enforced by the service) and its
/// id from `x-request-id`.
fn context<T>(request: &Request<T>) -> RequestContext {
    let md = request.metadata();
    let deadline = md
        .get("grpc-timeout")
        .and_then(|v| v.to_str().ok())
        .and_then(parse_grpc_timeout)
        .and_then(|t| std::time::Instant::now().checked_add(t));
    let request_id = md
        .get("x-request-id")
        .and_then(|v| v.to_str().ok())
        .unwrap_or_default()
        .to_string();
    RequestContext {
        deadline,
        request_id,
    }
}

fn span(method: &'static str, mesh_id: &str) -> tracing::Span {
    tracing::info_span!("grpc", method, mesh_id = %mesh_id)
}

/// Reads the header that must open an upload.
async fn upload_header(
    body: &mut Streaming<proto::UploadMeshRequest>,
) -> Result<proto::UploadMeshHeader, ServiceError> {
    match body.message().await.map_err(from_client_stream)? {
        Some(proto::UploadMeshRequest {
            payload: Some(Payload::Header(h)),
        }) => Ok(h),
        Some(_) => Err(ServiceError::invalid(
            "header",
            "the first message of an upload must be the header (name, format, units); the byte chunks follow it",
        )),
        None => Err(ServiceError::invalid(
            "header",
            "the upload is empty: send the header, then the mesh file's bytes",
        )),
    }
}

/// The chunks after the header, as the service reads them (one at a time, never buffered
/// whole here).
fn upload_chunks(
    body: Streaming<proto::UploadMeshRequest>,
) -> impl futures::Stream<Item = Result<bytes::Bytes, ServiceError>> + Send {
    body.map(|m| match m.map_err(from_client_stream)?.payload {
        Some(Payload::Chunk(b)) => Ok(b),
        Some(Payload::Header(_)) => Err(ServiceError::invalid(
            "header",
            "a second header: send the header once, as the first message",
        )),
        None => Err(ServiceError::invalid(
            "payload",
            "an upload message without a header or a chunk",
        )),
    })
}

#[tonic::async_trait]
impl GraspPlanner for GraspPlannerService {
    async fn upload_mesh(
        &self,
        request: Request<Streaming<proto::UploadMeshRequest>>,
    ) -> Result<Response<proto::Mesh>, Status> {
        let span = tracing::info_span!(
            "grpc",
            method = "UploadMesh",
            mesh_id = tracing::field::Empty
        );
        let ctx = context(&request);
        async move {
            let mut body = request.into_inner();
            let meta = input::upload_meta(upload_header(&mut body).await?)?;
            let info = self
                .service
                .upload_mesh(meta, upload_chunks(body), &ctx)
                .await?;
            tracing::Span::current().record("mesh_id", info.id.as_str());
            Ok(Response::new(output::mesh(info)))
        }
        .instrument(span)
        .await
    }

    async fn get_mesh(
        &self,
        request: Request<proto::GetMeshRequest>,
    ) -> Result<Response<proto::Mesh>, Status> {
        let id = request.into_inner().mesh_id;
        let span = span("GetMesh", &id);
        let info = self
            .service
            .get_mesh(&input::mesh_id(&id)?)
            .instrument(span)
            .await?;
        Ok(Response::new(output::mesh(info)))
    }

    async fn list_meshes(
        &self,
        request: Request<proto::ListMeshesRequest>,
    ) -> Result<Response<proto::ListMeshesResponse>, Status> {
        let req = input::list_request(request.into_inner());
        let page = self
            .service
            .list_meshes(&req)
            .instrument(tracing::info_span!("grpc", method = "ListMeshes"))
            .await?;
        Ok(Response::new(output::mesh_page(page)))
    }

    async fn delete_mesh(
        &self,
        request: Request<proto::DeleteMeshRequest>,
    ) -> Result<Response<proto::DeleteMeshResponse>, Status> {
        let id = request.into_inner().mesh_id;
        let span = span("DeleteMesh", &id);
        self.service
            .delete_mesh(&input::mesh_id(&id)?)
            .instrument(span)
            .await?;
        Ok(Response::new(proto::DeleteMeshResponse {}))
    }

    type ScoreGraspsStream = BoxStream<'static, Result<proto::ScoreGraspsResponse, Status>>;

    async fn score_grasps(
        &self,
        request: Request<proto::ScoreGraspsRequest>,
    ) -> Result<Response<Self::ScoreGraspsStream>, Status> {
        let ctx = context(&request);
        let r = request.into_inner();
        let span = span("ScoreGrasps", &r.mesh_id);
        async move {
            let req = input::score_request(r)?;
            tracing::debug!(grasps = req.grasps.len(), "scoring");
            let items = self.service.score(req, &ctx).await?;
            Ok(Response::new(
                items
                    .map(|i| i.map(output::score_item).map_err(Status::from))
                    .boxed(),
            ))
        }
        .instrument(span)
        .await
    }

    type PlanGraspsStream = BoxStream<'static, Result<proto::PlanGraspsEvent, Status>>;

    async fn plan_grasps(
        &self,
        request: Request<proto::PlanGraspsRequest>,
    ) -> Result<Response<Self::PlanGraspsStream>, Status> {
        let ctx = context(&request);
        let r = request.into_inner();
        let span = span("PlanGrasps", &r.mesh_id);
        async move {
            let call = plan::plan_call(r)?;
            tracing::debug!(candidates = call.request.candidates, "planning");
            let events = self.service.plan(call, &ctx).await?;
            Ok(Response::new(
                events
                    .map(|e| e.map(output::plan_event).map_err(Status::from))
                    .boxed(),
            ))
        }
        .instrument(span)
        .await
    }
}
