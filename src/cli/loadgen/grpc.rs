//! The gRPC side: `graspd.v1.GraspPlanner` through the generated client, one HTTP/2
//! channel for every request.

use super::workload::{MeshFile, Operation, ScoreMetric, TargetMesh, Workload};
use super::CallError;
use graspd::grpc::proto::grasp_planner_client::GraspPlannerClient;
use graspd::grpc::proto::{
    self, plan_grasps_event::Event, score_grasps_response::Result as Item,
    upload_mesh_request::Payload,
};
use std::time::Duration;
use tonic::metadata::{AsciiMetadataValue, MetadataMap};
use tonic::transport::{Channel, Endpoint};
use tonic::{Code, Status};

/// Bytes per upload chunk message.
const CHUNK: usize = 64 * 1024;

/// A connected gRPC client with the run's metadata.
#[derive(Clone)]
pub struct GrpcTarget {
    client: GraspPlannerClient<Channel>,
    authorization: Option<AsciiMetadataValue>,
    timeout: Duration,
}

/// The canonical name of a gRPC status code (`RESOURCE_EXHAUSTED`).
pub fn code_name(code: Code) -> &'static str {
    match code {
        Code::Ok => "OK",
        Code::Cancelled => "CANCELLED",
        Code::Unknown => "UNKNOWN",
        Code::InvalidArgument => "INVALID_ARGUMENT",
        Code::DeadlineExceeded => "DEADLINE_EXCEEDED",
        Code::NotFound => "NOT_FOUND",
        Code::AlreadyExists => "ALREADY_EXISTS",
        Code::PermissionDenied => "PERMISSION_DENIED",
        Code::ResourceExhausted => "RESOURCE_EXHAUSTED",
        Code::FailedPrecondition => "FAILED_PRECONDITION",
        Code::Aborted => "ABORTED",
        Code::OutOfRange => "OUT_OF_RANGE",
        Code::Unimplemented => "UNIMPLEMENTED",
        Code::Internal => "INTERNAL",
        Code::Unavailable => "UNAVAILABLE",
        Code::DataLoss => "DATA_LOSS",
        Code::Unauthenticated => "UNAUTHENTICATED",
    }
}

/// A status as an error: its code name, or `transport` when it did not come from the
/// server (the connection failed: tonic attaches the transport error as its source).
fn status_error(s: Status) -> CallError {
    let from_transport = std::error::Error::source(&s).is_some()
        && matches!(s.code(), Code::Unavailable | Code::Unknown | Code::Internal);
    let code = if from_transport {
        "transport"
    } else {
        code_name(s.code())
    };
    CallError::new(code, format!("{}: {}", code_name(s.code()), s.message()))
}

fn mesh_of(m: proto::Mesh) -> TargetMesh {
    let bb = m.report.and_then(|r| r.bounding_box).unwrap_or_default();
    let corner = |v: &[f64]| [0, 1, 2].map(|i| v.get(i).copied().unwrap_or(0.0));
    TargetMesh {
        id: m.id,
        min: corner(&bb.min),
        max: corner(&bb.max),
    }
}

impl GrpcTarget {
    /// Connects to `addr` (`HOST:PORT` or `http://HOST:PORT`).
    pub async fn connect(
        addr: &str,
        api_key: Option<&str>,
        timeout: Duration,
    ) -> Result<GrpcTarget, String> {
        if addr.starts_with("https://") {
            return Err("gRPC over TLS is not supported by loadgen: use http://".into());
        }
        let url = if addr.starts_with("http://") {
            addr.to_string()
        } else {
            format!("http://{addr}")
        };
        let channel = Endpoint::from_shared(url.clone())
            .map_err(|e| format!("--grpc-addr {addr}: {e}"))?
            .connect_timeout(Duration::from_secs(5))
            .tcp_nodelay(true)
            .connect()
            .await
            .map_err(|e| format!("cannot connect to the gRPC server at {url}: {e}"))?;
        let authorization = api_key
            .map(|k| format!("Bearer {k}").parse::<AsciiMetadataValue>())
            .transpose()
            .map_err(|_| "--api-key: not a valid metadata value".to_string())?;
        Ok(GrpcTarget {
            client: GraspPlannerClient::new(channel)
                .max_decoding_message_size(64 << 20)
                .max_encoding_message_size(64 << 20),
            authorization,
            timeout,
        })
    }

    /// `message` with the deadline, the API key and `x-mesh-id`.
    fn request<T>(&self, message: T, mesh_id: Option<&str>) -> tonic::Request<T> {
        let mut r = tonic::Request::new(message);
        r.set_timeout(self.timeout);
        let md: &mut MetadataMap = r.metadata_mut();
        if let Some(a) = &self.authorization {
            md.insert("authorization", a.clone());
        }
        if let Some(id) = mesh_id.and_then(|id| id.parse::<AsciiMetadataValue>().ok()) {
            md.insert("x-mesh-id", id);
        }
        r
    }

    /// Uploads `file`: the header, then the bytes in chunks.
    pub async fn upload(&self, file: &MeshFile) -> Result<TargetMesh, CallError> {
        let mut messages = vec![proto::UploadMeshRequest {
            payload: Some(Payload::Header(proto::UploadMeshHeader {
                name: file.name.clone(),
                format: "obj".into(),
                units: "m".into(),
            })),
        }];
        messages.extend(file.bytes.chunks(CHUNK).map(|c| proto::UploadMeshRequest {
            payload: Some(Payload::Chunk(bytes::Bytes::copy_from_slice(c))),
        }));
        let r = self.request(futures::stream::iter(messages), None);
        let m = self
            .client
            .clone()
            .upload_mesh(r)
            .await
            .map_err(status_error)?;
        Ok(mesh_of(m.into_inner()))
    }

    /// The stored mesh `id`.
    pub async fn get_mesh(&self, id: &str) -> Result<TargetMesh, CallError> {
        let r = self.request(
            proto::GetMeshRequest {
                mesh_id: id.to_string(),
            },
            Some(id),
        );
        let m = self
            .client
            .clone()
            .get_mesh(r)
            .await
            .map_err(status_error)?;
        Ok(mesh_of(m.into_inner()))
    }

    async fn score(&self, w: &Workload) -> Result<(), CallError> {
        let mesh = &w.score_mesh;
        let metric = match w.score.metric {
            ScoreMetric::Gravity => proto::Metric::GravityResistance,
            ScoreMetric::Rfc => proto::Metric::RobustForceClosure,
        };
        let req = proto::ScoreGraspsRequest {
            mesh_id: mesh.id.clone(),
            grasps: mesh
                .grasps(w.score.grasps)
                .into_iter()
                .map(|[a, b]| proto::Grasp {
                    contacts: a.into_iter().chain(b).collect(),
                    ..Default::default()
                })
                .collect(),
            settings: Some(proto::ScoreSettings {
                metrics: vec![metric as i32],
                samples: (w.score.metric == ScoreMetric::Rfc).then_some(w.score.samples),
                seed: Some(w.score.seed),
                ..Default::default()
            }),
        };
        let r = self.request(req, Some(&mesh.id));
        let mut items = self
            .client
            .clone()
            .score_grasps(r)
            .await
            .map_err(status_error)?
            .into_inner();
        let mut failed = None;
        while let Some(item) = items.message().await.map_err(status_error)? {
            if let Some(Item::Error(e)) = item.result {
                failed = Some(e);
            }
        }
        match failed {
            Some(e) => Err(CallError::new(
                "item_error",
                format!(
                    "a grasp was not scored: {} {}: {}",
                    e.kind, e.field, e.message
                ),
            )),
            None => Ok(()),
        }
    }

    async fn plan(&self, w: &Workload) -> Result<(), CallError> {
        let mesh = &w.plan_mesh;
        let req = proto::PlanGraspsRequest {
            mesh_id: mesh.id.clone(),
            candidates: Some(w.plan.candidates),
            top: Some(w.plan.top),
            seed: Some(w.plan.seed),
            // The planner's default metrics (graspd_core::planner::PLAN_METRICS) with the samples.
            score: Some(proto::ScoreSettings {
                samples: Some(w.plan.samples),
                ..Default::default()
            }),
            ..Default::default()
        };
        let r = self.request(req, Some(&mesh.id));
        let mut events = self
            .client
            .clone()
            .plan_grasps(r)
            .await
            .map_err(status_error)?
            .into_inner();
        while let Some(e) = events.message().await.map_err(status_error)? {
            if let Some(Event::Summary(_)) = e.event {
                return Ok(());
            }
        }
        Err(CallError::new(
            "no_summary",
            "the plan stream ended without a summary",
        ))
    }

    /// Sends one request of `op`.
    pub async fn call(&self, op: Operation, w: &Workload) -> Result<(), CallError> {
        match op {
            Operation::Score => self.score(w).await,
            Operation::Plan => self.plan(w).await,
            Operation::Upload => self.upload(&w.uploads.next_file()).await.map(drop),
        }
    }
}
