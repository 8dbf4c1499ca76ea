//! The OpenAPI 3.1 document of the REST API (`GET /openapi.json`), generated from the code:
//! the routes' `#[utoipa::path]` attributes and the `ToSchema` derives of the request and
//! response types.
//!
//! The core types (`PlanRequest`, `ScoreSettings`, `GraspSpec`, `GraspScore`,
//! `PlannedGrasp`, `MeshReport`, `Gripper`, ...) derive their schemas themselves. The
//! service layer's response types (`MeshInfo`, `MeshPage`, `ScoreItem`, `ItemError`,
//! `PlanSummary`, `PlanStreamEvent`) do not, so their schemas are declared here, field for
//! field, under the same names (`tests/rest.rs` checks them against real responses).
//! This module also holds the schemas serde attributes hide from the derive: a gripper given
//! as a preset name or an object, and numbers written as `"inf"` when infinite.

use crate::gripper::Gripper;
use crate::mesh::MeshReport;
use crate::planner::{EmptyReason, PlanPhase, PlanStats, PlannedGrasp};
use crate::score::GraspScore;
use utoipa::openapi::schema::{ObjectBuilder, OneOfBuilder, Ref, Schema, Type};
use utoipa::openapi::RefOr;
use utoipa::OpenApi;

fn preset_name() -> ObjectBuilder {
    ObjectBuilder::new()
        .schema_type(Type::String)
        .enum_values(Some(Gripper::PRESETS.iter().copied()))
        .description(Some(
            "A built-in gripper by name (case-insensitive; `_` may stand for `-`)",
        ))
}

const GRIPPER_CHOICE: &str = "A gripper: a preset name (`\"sawyer\"`), a preset with overrides \
    (`{\"name\": \"sawyer\", \"max_grip_force\": 30}`: name a preset and give only the fields to \
    change), or a full custom gripper (every dimension given, any other name).";

/// A gripper field: a preset name or a gripper object (see `crate::gripper::gripper_from_value`).
pub fn gripper_choice() -> RefOr<Schema> {
    OneOfBuilder::new()
        .item(preset_name())
        .item(Ref::from_schema_name("Gripper"))
        .description(Some(GRIPPER_CHOICE))
        .into()
}

/// An optional gripper field (`null`: none).
pub fn optional_gripper_choice() -> RefOr<Schema> {
    OneOfBuilder::new()
        .item(ObjectBuilder::new().schema_type(Type::Null))
        .item(preset_name())
        .item(Ref::from_schema_name("Gripper"))
        .description(Some(GRIPPER_CHOICE))
        .into()
}

fn non_finite() -> ObjectBuilder {
    ObjectBuilder::new()
        .schema_type(Type::String)
        .enum_values(Some(["inf", "-inf", "nan"]))
        .description(Some("A non-finite value (JSON has no infinity)"))
}

/// A number that is written as the string `"inf"` (`"-inf"`, `"nan"`) when not finite.
pub fn number_or_inf() -> RefOr<Schema> {
    OneOfBuilder::new()
        .item(ObjectBuilder::new().schema_type(Type::Number).format(Some(
            utoipa::openapi::SchemaFormat::KnownFormat(utoipa::openapi::KnownFormat::Double),
        )))
        .item(non_finite())
        .into()
}

/// An optional [`number_or_inf`].
pub fn optional_number_or_inf() -> RefOr<Schema> {
    OneOfBuilder::new()
        .item(ObjectBuilder::new().schema_type(Type::Number).format(Some(
            utoipa::openapi::SchemaFormat::KnownFormat(utoipa::openapi::KnownFormat::Double),
        )))
        .item(non_finite())
        .item(ObjectBuilder::new().schema_type(Type::Null))
        .into()
}

/// A stored mesh: its id, how it was read, and its report (SI units).
#[derive(utoipa::ToSchema)]
#[schema(as = MeshInfo)]
#[allow(dead_code)]
pub struct MeshInfoSchema {
    /// Content address: 32 lowercase hex digits.
    #[schema(
        example = "3f2a9c0e5b7d41a8b6c2d9e0f1a2b3c4",
        pattern = "^[0-9a-f]{32}$"
    )]
    id: String,
    /// Display name given at upload ("" when none).
    name: String,
    /// Format the bytes were read as (`obj`, `stl`, `ply`, `off`).
    #[schema(example = "obj")]
    format: String,
    /// Unit the coordinates were converted from (`m`, `mm`, `cm`, `in`).
    #[schema(example = "m")]
    units: String,
    /// Size of the uploaded bytes.
    size_bytes: u64,
    /// Upload time, milliseconds since the Unix epoch.
    created_unix_ms: u64,
    /// Triangles, watertightness, bounding box, volume, centre of mass, ... (m).
    report: MeshReport,
}

/// A page of meshes, ordered by id.
#[derive(utoipa::ToSchema)]
#[schema(as = MeshPage)]
#[allow(dead_code)]
pub struct MeshPageSchema {
    /// The meshes of this page.
    meshes: Vec<MeshInfoSchema>,
    /// Token of the next page (pass it as `page_token`); empty on the last page.
    next_page_token: String,
}

/// A per-item failure inside a batch that otherwise goes on.
#[derive(utoipa::ToSchema)]
#[schema(as = ItemError)]
#[allow(dead_code)]
pub struct ItemErrorSchema {
    /// Error kind (`invalid_argument`, `internal`, ...).
    kind: String,
    /// The offending field, as a JSON path (`grasps[3]`).
    field: String,
    /// What is wrong.
    message: String,
}

/// One grasp's result, tagged with its index in the request: `score` or `error`.
#[derive(utoipa::ToSchema)]
#[schema(as = ScoreItem)]
#[allow(dead_code)]
pub struct ScoreItemSchema {
    /// Index of the grasp in the request.
    index: usize,
    /// The scores, when the grasp could be resolved on the mesh.
    score: Option<GraspScore>,
    /// Why this grasp could not be scored (the other grasps still are).
    error: Option<ItemErrorSchema>,
}

/// The closing event of a plan.
#[derive(utoipa::ToSchema)]
#[schema(as = PlanSummary)]
#[allow(dead_code)]
pub struct PlanSummarySchema {
    /// Grasps returned (each was streamed before the summary).
    grasps: usize,
    /// Why there are none, when there are none.
    reason: Option<EmptyReason>,
    /// The reason as a sentence.
    message: Option<String>,
    /// Counts and timings.
    stats: PlanStats,
    /// The gripper used.
    gripper: Gripper,
    /// Whether the plan stopped before it finished (the client went away).
    cancelled: bool,
}

/// One line of a plan stream, tagged by `event`: `progress` (coalesced: a slow reader sees
/// the latest counts), `grasp` (each final grasp, best first), then one `summary`.
#[derive(utoipa::ToSchema)]
#[schema(as = PlanStreamEvent)]
#[serde(tag = "event", rename_all = "snake_case")]
#[allow(dead_code)]
pub enum PlanStreamEventSchema {
    /// Progress of a phase.
    Progress {
        /// Phase name (`sampled`, `scored`, `approach_searched`).
        phase: PlanPhase,
        /// Items done.
        done: usize,
        /// Items planned for the phase.
        total: usize,
    },
    /// A final grasp.
    Grasp(Box<PlannedGrasp>),
    /// The last event.
    Summary(Box<PlanSummarySchema>),
}

/// The OpenAPI document.
#[derive(OpenApi)]
#[openapi(
    info(
        title = "graspd",
        description = "Grasp planning for parallel-jaw grippers: upload a mesh, score grasps on it, plan grasps for a gripper. \
            JSON field names are the protobuf field names (snake_case); request bodies also accept lowerCamelCase keys. \
            Every error is an RFC 9457 problem document (`application/problem+json`) whose `detail` says what to fix."
    ),
    paths(
        super::meshes::upload_mesh,
        super::meshes::list_meshes,
        super::meshes::get_mesh,
        super::meshes::delete_mesh,
        super::grasps::score_grasps,
        super::grasps::plan_grasps,
        super::ops::healthz,
        super::ops::readyz,
        super::ops::metrics,
        super::ops::openapi,
    ),
    components(schemas(
        Gripper,
        super::meshes::FormatName,
        super::meshes::UnitName,
        super::problem::Problem,
        MeshInfoSchema,
        MeshPageSchema,
        ScoreItemSchema,
        ItemErrorSchema,
        PlanSummarySchema,
        PlanStreamEventSchema,
    )),
    tags(
        (name = "meshes", description = "Stored meshes (content-addressed)"),
        (name = "grasps", description = "Scoring and planning grasps on a stored mesh"),
        (name = "operations", description = "Health, readiness, metrics, this document"),
    )
)]
pub struct ApiDoc;

/// The document as JSON text (built once per router).
pub fn document_json() -> String {
    ApiDoc::openapi()
        .to_json()
        .unwrap_or_else(|e| format!("{{\"error\":\"cannot serialise the OpenAPI document: {e}\"}}"))
}
