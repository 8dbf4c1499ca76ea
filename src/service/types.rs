//! Request and response types of the service layer, defined once: the gRPC adapter converts
//! protobuf messages into and out of them, the REST adapter (de)serialises them as JSON with
//! the proto's field names.

use crate::grasp::GraspSpec;
use crate::gripper::Gripper;
use crate::mesh::{MeshFormat, MeshReport, Units};
use crate::planner::{EmptyReason, PlanStats, PlannedGrasp};
use crate::score::{GraspScore, ScoreSettings};
use serde::{Deserialize, Serialize};

/// A content address: the first 128 bits of BLAKE3 over the load options and the bytes, as
/// 32 lowercase hex digits. The same bytes uploaded with the same options get the same id on
/// every replica.
pub type MeshId = String;

/// What an upload says about its bytes (the first message of `UploadMesh`, or the query of
/// `POST /v1/meshes`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct UploadMeta {
    /// A display name, e.g. the file name; its extension breaks format-detection ties.
    pub name: Option<String>,
    /// `obj`, `stl`, `ply` or `off`; detected from the content when absent or `auto`.
    pub format: Option<String>,
    /// Unit of the file's coordinates: `m` (default), `mm`, `cm` or `in`.
    pub units: Option<String>,
}

/// A stored mesh: its id, how it was read, and the core's [`MeshReport`] (SI units).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MeshInfo {
    /// Content address.
    pub id: MeshId,
    /// Display name given at upload ("" when none).
    pub name: String,
    /// Format the bytes were read as.
    pub format: String,
    /// Unit the coordinates were converted from.
    pub units: String,
    /// Size of the uploaded bytes.
    pub size_bytes: u64,
    /// Upload time, milliseconds since the Unix epoch.
    pub created_unix_ms: u64,
    /// The mesh report (triangles, watertight, bounding box, volume, centre of mass, ...).
    pub report: MeshReport,
}

impl MeshInfo {
    /// The format as the core's enum.
    pub fn mesh_format(&self) -> Option<MeshFormat> {
        parse_format(&self.format).ok().flatten()
    }

    /// The units as the core's enum.
    pub fn mesh_units(&self) -> Units {
        self.units.parse().unwrap_or_default()
    }
}

/// Parses a format name: `None` for auto-detection.
pub(crate) fn parse_format(s: &str) -> Result<Option<MeshFormat>, String> {
    match s.trim().to_ascii_lowercase().as_str() {
        "" | "auto" => Ok(None),
        "obj" => Ok(Some(MeshFormat::Obj)),
        "stl" => Ok(Some(MeshFormat::Stl)),
        "ply" => Ok(Some(MeshFormat::Ply)),
        "off" => Ok(Some(MeshFormat::Off)),
        other => Err(format!(
            "unknown format {other:?}: expected obj, stl, ply, off or auto"
        )),
    }
}

/// A page of [`MeshInfo`], ordered by id.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MeshPage {
    /// The meshes of this page.
    pub meshes: Vec<MeshInfo>,
    /// Token of the next page; empty on the last page.
    pub next_page_token: String,
}

/// Paging of `ListMeshes`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ListMeshesRequest {
    /// Meshes per page (default 100, at most 1000).
    pub page_size: Option<u32>,
    /// `next_page_token` of the previous page.
    pub page_token: Option<String>,
    /// Only meshes with this display name.
    pub name: Option<String>,
}

/// Default and largest page sizes of `ListMeshes`.
pub const DEFAULT_PAGE_SIZE: u32 = 100;
/// Largest page size of `ListMeshes`.
pub const MAX_PAGE_SIZE: u32 = 1000;

/// A batch of grasps to score on a stored mesh.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ScoreRequest {
    /// The mesh (the REST route takes it from the path).
    pub mesh_id: MeshId,
    /// Grasps: contacts, contacts + normals, or tip pose + opening.
    pub grasps: Vec<GraspSpec>,
    /// Metrics and their parameters.
    pub settings: ScoreSettings,
}

/// One streamed score result, tagged with the grasp's index in the request.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScoreItem {
    /// Index of the grasp in the request.
    pub index: usize,
    /// The scores, when the grasp could be resolved on the mesh.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub score: Option<GraspScore>,
    /// Why this grasp could not be scored (the other grasps still are).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<ItemError>,
}

/// A per-item failure inside a stream that otherwise goes on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ItemError {
    /// Error kind (see [`ServiceError::kind`](super::ServiceError::kind)).
    pub kind: String,
    /// The offending field, as a JSON path.
    pub field: String,
    /// What is wrong.
    pub message: String,
}

/// A plan request on a stored mesh: the planner's own [`crate::planner::PlanRequest`].
#[derive(Debug, Clone, PartialEq)]
pub struct PlanCall {
    /// The mesh.
    pub mesh_id: MeshId,
    /// The plan parameters.
    pub request: crate::planner::PlanRequest,
}

/// What a plan stream carries: progress, each grasp as soon as it is final, then a summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "event", rename_all = "snake_case")]
pub enum PlanStreamEvent {
    /// Progress of a phase (coalesced: a slow reader sees the latest counts).
    Progress {
        /// Phase name (`sampled`, `scored`, `approach_searched`).
        phase: crate::planner::PlanPhase,
        /// Items done.
        done: usize,
        /// Items planned for the phase.
        total: usize,
    },
    /// A final grasp.
    Grasp(Box<PlannedGrasp>),
    /// The last event.
    Summary(Box<PlanSummary>),
}

/// The closing event of a plan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlanSummary {
    /// Grasps returned (each was streamed before the summary).
    pub grasps: usize,
    /// Why there are none, when there are none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<EmptyReason>,
    /// The reason as a sentence.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub message: Option<String>,
    /// Counts and timings.
    pub stats: PlanStats,
    /// The gripper used.
    pub gripper: Gripper,
    /// Whether the plan stopped before it finished.
    pub cancelled: bool,
}
