//! Request and response types of the service layer, defined once: the gRPC adapter converts
//! protobuf messages into and out of them, the REST adapter (de)serialises them as JSON with
//! the proto's field names. Their `ToSchema` derives are the schemas of the REST adapter's
//! OpenAPI document (utoipa describes types; it carries no transport).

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

/// A stored mesh: its id, how it was read, and its report (SI units).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct MeshInfo {
    /// Content address: 32 lowercase hex digits.
    #[schema(
        value_type = String,
        example = "3f2a9c0e5b7d41a8b6c2d9e0f1a2b3c4",
        pattern = "^[0-9a-f]{32}$"
    )]
    pub id: MeshId,
    /// Display name given at upload ("" when none).
    pub name: String,
    /// Format the bytes were read as (`obj`, `stl`, `ply`, `off`).
    #[schema(example = "obj")]
    pub format: String,
    /// Unit the coordinates were converted from (`m`, `mm`, `cm`, `in`).
    #[schema(example = "m")]
    pub units: String,
    /// Size of the uploaded bytes.
    pub size_bytes: u64,
    /// Upload time, milliseconds since the Unix epoch.
    pub created_unix_ms: u64,
    /// Triangles, watertightness, bounding box, volume, centre of mass, ... (m).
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

/// A page of meshes, ordered by id.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct MeshPage {
    /// The meshes of this page.
    pub meshes: Vec<MeshInfo>,
    /// Token of the next page (pass it as `page_token`); empty on the last page.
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
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(default, deny_unknown_fields)]
pub struct ScoreRequest {
    /// The mesh: required over gRPC; over REST the path names it, so omit it (or give "") or
    /// give the path's id.
    #[schema(value_type = String)]
    pub mesh_id: MeshId,
    /// Grasps: two contacts (normals given or read from the mesh), or a tip pose (+ opening).
    pub grasps: Vec<GraspSpec>,
    /// Metrics and their parameters (every field optional).
    pub settings: ScoreSettings,
}

/// One grasp's result, tagged with its index in the request: `score` or `error`.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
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

/// A per-item failure inside a batch that otherwise goes on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct ItemError {
    /// Error kind (`invalid_argument`, `internal`, ...).
    // The kinds are those of `ServiceError::kind`.
    pub kind: String,
    /// The offending field, as a JSON path (`grasps[3]`).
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

/// One line of a plan stream, tagged by `event`: `progress` (coalesced: a slow reader sees
/// the latest counts), `grasp` (each final grasp, best first), then one `summary`.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
#[serde(tag = "event", rename_all = "snake_case")]
pub enum PlanStreamEvent {
    /// Progress of a phase.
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
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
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
    /// Whether the plan stopped before it finished (the client went away).
    pub cancelled: bool,
}
