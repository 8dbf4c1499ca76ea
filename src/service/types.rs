//! Request and response types of the service layer, defined once: the gRPC adapter converts
//! protobuf messages into and out of them, the REST adapter (de)serialises them as JSON with
//! the proto's field names. Their `ToSchema` derives are the schemas of the REST adapter's
//! OpenAPI document (utoipa describes types; it carries no transport).

use graspd_core::grasp::GraspSpec;
use graspd_core::gripper::Gripper;
use graspd_core::mesh::{MeshFormat, MeshReport, Units};
use graspd_core::planner::{EmptyReason, PlanStats, PlannedGrasp};
use graspd_core::score::{GraspScore, ScoreSettings};
use serde::{Deserialize, Serialize};

/// A content address: the first 128 bits of BLAKE3 over the load options and the bytes, as
/// 32 lowercase hex digits. The same bytes uploaded with the same options get the same id on
/// every replica. Parsed once where a request names it ([`FromStr`]); every id the service
/// and the stores handle is well formed.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct MeshId(String);

impl MeshId {
    /// The id as 32 lowercase hex digits.
    pub fn as_str(&self) -> &str {
        &self.0
    }

    /// The id of `digest` (its first 128 bits).
    pub(crate) fn from_digest(digest: &blake3::Hash) -> Self {
        Self(digest.to_hex()[..32].to_string())
    }

    /// Whether `s` is a well-formed id (32 lowercase hex digits).
    pub fn is_valid(s: &str) -> bool {
        s.len() == 32
            && s.bytes()
                .all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b))
    }
}

/// A string that is not a [`MeshId`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0:?} is not a mesh id: ids are 32 lowercase hex digits, as returned by UploadMesh / POST /v1/meshes")]
pub struct InvalidMeshId(pub String);

impl From<InvalidMeshId> for super::ServiceError {
    fn from(e: InvalidMeshId) -> Self {
        Self::invalid("mesh_id", e.to_string())
    }
}

impl std::str::FromStr for MeshId {
    type Err = InvalidMeshId;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if Self::is_valid(s) {
            Ok(Self(s.to_string()))
        } else {
            Err(InvalidMeshId(s.to_string()))
        }
    }
}

impl TryFrom<String> for MeshId {
    type Error = InvalidMeshId;

    fn try_from(s: String) -> Result<Self, Self::Error> {
        if Self::is_valid(&s) {
            Ok(Self(s))
        } else {
            Err(InvalidMeshId(s))
        }
    }
}

impl From<MeshId> for String {
    fn from(id: MeshId) -> Self {
        id.0
    }
}

impl std::fmt::Display for MeshId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl AsRef<str> for MeshId {
    fn as_ref(&self) -> &str {
        &self.0
    }
}

impl PartialEq<str> for MeshId {
    fn eq(&self, other: &str) -> bool {
        self.0 == other
    }
}

impl PartialEq<&str> for MeshId {
    fn eq(&self, other: &&str) -> bool {
        self.0 == *other
    }
}

/// What an upload says about its bytes (the first message of `UploadMesh`, or the query of
/// `POST /v1/meshes`), parsed by the adapter ([`UploadMeta::parse`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct UploadMeta {
    /// A display name, e.g. the file name; its extension breaks format-detection ties.
    pub name: Option<String>,
    /// The format; detected from the content when `None` (`auto`).
    pub format: Option<MeshFormat>,
    /// Unit of the file's coordinates (default metres).
    pub units: Units,
}

impl UploadMeta {
    /// The meta of an upload from the names a request gives: `format` a
    /// [`MeshFormat`] name or `auto` (`None` or empty: auto), `units` a [`Units`] name
    /// (`None` or empty: metres).
    ///
    /// # Errors
    /// `InvalidArgument` on the field `format` or `units`, listing the accepted names.
    pub fn parse(
        name: Option<String>,
        format: Option<&str>,
        units: Option<&str>,
    ) -> Result<Self, super::ServiceError> {
        let format = match format {
            Some(f) => MeshFormat::parse_or_auto(f)
                .map_err(|e| super::ServiceError::invalid("format", format!("{e}, or auto")))?,
            None => None,
        };
        let units = match units.map(str::trim).filter(|u| !u.is_empty()) {
            Some(u) => u.parse().map_err(|e: graspd_core::mesh::MeshError| {
                super::ServiceError::invalid("units", e.to_string())
            })?,
            None => Units::M,
        };
        Ok(Self {
            name,
            format,
            units,
        })
    }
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
    /// Format the bytes were read as.
    pub format: MeshFormat,
    /// Unit the coordinates were converted from.
    pub units: Units,
    /// Size of the uploaded bytes.
    pub size_bytes: u64,
    /// Upload time, milliseconds since the Unix epoch.
    pub created_unix_ms: u64,
    /// Triangles, watertightness, bounding box, volume, centre of mass, ... (m).
    pub report: MeshReport,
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
    #[serde(deserialize_with = "empty_as_none")]
    pub mesh_id: Option<MeshId>,
    /// Grasps: two contacts (normals given or read from the mesh), or a tip pose (+ opening).
    pub grasps: Vec<GraspSpec>,
    /// Metrics and their parameters (every field optional).
    pub settings: ScoreSettings,
}

/// `deserialize_with` for an optional id that may also be given as `""` (none).
fn empty_as_none<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<MeshId>, D::Error> {
    match Option::<String>::deserialize(d)? {
        Some(s) if !s.is_empty() => s.parse().map(Some).map_err(serde::de::Error::custom),
        _ => Ok(None),
    }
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
    pub kind: super::ErrorKind,
    /// The offending field, as a JSON path (`grasps[3]`).
    pub field: String,
    /// What is wrong.
    pub message: String,
}

impl ItemError {
    /// The failure of grasp `index` of a batch (its field is `grasps[index]`).
    pub fn grasp(index: usize, kind: super::ErrorKind, message: impl Into<String>) -> Self {
        Self {
            kind,
            field: format!("grasps[{index}]"),
            message: message.into(),
        }
    }
}

/// A plan request on a stored mesh: the planner's own [`graspd_core::planner::PlanRequest`].
#[derive(Debug, Clone, PartialEq)]
pub struct PlanCall {
    /// The mesh.
    pub mesh_id: MeshId,
    /// The plan parameters.
    pub request: graspd_core::planner::PlanRequest,
}

/// One line of a plan stream, tagged by `event`: `progress` (coalesced: a slow reader sees
/// the latest counts), `grasp` (each final grasp, best first), then one `summary`. (Its
/// OpenAPI schema, one named schema per event, is in `crate::rest::openapi`.)
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "event", rename_all = "snake_case")]
pub enum PlanStreamEvent {
    /// Progress of a phase.
    Progress {
        /// Phase name (`sampled`, `scored`, `approach_searched`).
        phase: graspd_core::planner::PlanPhase,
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
    /// The mesh planned on (its id).
    #[schema(value_type = String)]
    pub mesh_id: MeshId,
    /// The metric that ranked the grasps.
    pub metric: graspd_core::score::Metric,
    /// The frame of every pose and direction in the grasps (the request's
    /// `robot.frame_id`, default the mesh id).
    pub frame_id: String,
    /// Grasps returned (each was streamed before the summary).
    pub grasps: usize,
    /// Why there are none, when there are none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<EmptyReason>,
    /// The reason as a sentence (with the object's size when it is far outside the
    /// gripper's opening range).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub message: Option<String>,
    /// What to know about the plan: the mesh's units warning, when its size suggests the
    /// file was read in the wrong units.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
    /// Counts and timings.
    pub stats: PlanStats,
    /// The gripper used.
    pub gripper: Gripper,
    /// The support plane the gripper was checked against, resolved for the mesh: `none`, or
    /// `custom` with its point (m) and upward normal.
    pub support_plane: graspd_core::gripper::SupportPlaneSpec,
    /// Whether the plan stopped before it finished (the client went away).
    pub cancelled: bool,
}
