//! The OpenAPI 3.1 document of the REST API (`GET /openapi.json`), generated from the code:
//! the routes' `#[utoipa::path]` attributes and the `ToSchema` derives of the request and
//! response types.
//!
//! Every schema is derived on the type it describes: the core's (`PlanRequest`,
//! `ScoreSettings`, `GraspSpec`, `GraspScore`, `PlannedGrasp`, `MeshReport`, `Gripper`, ...;
//! the shapes serde hides from the derive, and the unions generators could not take as
//! derived, are in [`graspd_core::schema`]) and the service layer's (`ScoreRequest`,
//! `MeshInfo`, `MeshPage`, `ScoreItem`, `ItemError`, `PlanSummary`). This module adds the
//! routes, the REST adapter's own types (query enums, `Problem`, the one-document responses,
//! [`Binary`] bodies) and the tags, and the schema of [`PlanStreamEvent`] (one named schema
//! per event, which code generators can use; the derive would inline them).
//!
//! Every schema is one that `openapi-python-client` generates a model for without a
//! warning (`scripts/openapi-client` generates a client from the served document and uses
//! it): a union is a `oneOf` of named schemas or of inline ones with a `type` and a
//! `title`, never an inline `allOf` or a nested inline object.

use crate::service::{ItemError, MeshInfo, MeshPage, PlanStreamEvent, PlanSummary, ScoreItem};
use graspd_core::gripper::Gripper;
use graspd_core::planner::{PlanPhase, PlannedGrasp};
use graspd_core::schema::{tag, tagged_union};
use std::borrow::Cow;
use utoipa::openapi::schema::{AllOfBuilder, ObjectBuilder, Ref, RefBuilder, Schema, Type};
use utoipa::openapi::{KnownFormat, RefOr, SchemaFormat};
use utoipa::{OpenApi, PartialSchema, ToSchema};

/// Raw bytes (`type: string, format: binary`): the body of a mesh upload, a GLB answer.
/// Inlined where used (`inline(Binary)`).
pub struct Binary;

impl PartialSchema for Binary {
    fn schema() -> RefOr<Schema> {
        ObjectBuilder::new()
            .schema_type(Type::String)
            .format(Some(SchemaFormat::KnownFormat(KnownFormat::Binary)))
            .into()
    }
}

impl ToSchema for Binary {}

/// The events of a plan stream: `(event tag, schema name)`.
const PLAN_EVENTS: [(&str, &str); 3] = [
    ("progress", "PlanProgressEvent"),
    ("grasp", "PlanGraspEvent"),
    ("summary", "PlanSummaryEvent"),
];

/// `{"event": "progress", "phase": ..., "done": ..., "total": ...}`, `{"event": "grasp",
/// ...the PlannedGrasp}` or `{"event": "summary", ...the PlanSummary}`: serde's internal
/// tagging of [`PlanStreamEvent`], each event a named schema.
impl PartialSchema for PlanStreamEvent {
    fn schema() -> RefOr<Schema> {
        tagged_union(
            "event",
            PLAN_EVENTS,
            "One line of a plan stream, tagged by `event`: `progress` (coalesced: a slow reader \
             sees the latest counts), `grasp` (each final grasp, best first), then one `summary`.",
        )
    }
}

/// The `event` tag alone, `value`.
fn event_tag(value: &str) -> ObjectBuilder {
    ObjectBuilder::new()
        .schema_type(Type::Object)
        .property("event", tag(value))
        .required("event")
}

/// The schema `name` with the `event` tag `value`.
fn tagged_as(value: &str, name: &str, title: &str, description: &str) -> RefOr<Schema> {
    AllOfBuilder::new()
        .item(Ref::from_schema_name(name))
        .item(event_tag(value))
        .title(Some(title))
        .description(Some(description))
        .into()
}

impl ToSchema for PlanStreamEvent {
    fn name() -> Cow<'static, str> {
        Cow::Borrowed("PlanStreamEvent")
    }

    fn schemas(schemas: &mut Vec<(String, RefOr<Schema>)>) {
        let [progress, grasp, summary] = PLAN_EVENTS;
        let count = |description: &str| {
            ObjectBuilder::new()
                .schema_type(Type::Integer)
                .minimum(Some(0))
                .description(Some(description))
        };
        let progress_event = event_tag(progress.0)
            .title(Some(progress.1))
            .property(
                "phase",
                RefBuilder::new()
                    .ref_location_from_schema_name(PlanPhase::name())
                    .description(Some(
                        "Phase name (`sampled`, `scored`, `approach_searched`).",
                    )),
            )
            .property("done", count("Items done."))
            .property("total", count("Items planned for the phase."))
            .required("phase")
            .required("done")
            .required("total")
            .description(Some("Progress of a phase."));
        schemas.extend([
            (progress.1.to_string(), progress_event.into()),
            (
                grasp.1.to_string(),
                tagged_as(grasp.0, &PlannedGrasp::name(), grasp.1, "A final grasp."),
            ),
            (
                summary.1.to_string(),
                tagged_as(
                    summary.0,
                    &PlanSummary::name(),
                    summary.1,
                    "The last event.",
                ),
            ),
            (PlanPhase::name().into(), PlanPhase::schema()),
            (PlannedGrasp::name().into(), PlannedGrasp::schema()),
            (PlanSummary::name().into(), PlanSummary::schema()),
        ]);
        <PlanPhase as ToSchema>::schemas(schemas);
        <PlannedGrasp as ToSchema>::schemas(schemas);
        <PlanSummary as ToSchema>::schemas(schemas);
    }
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
        super::meshes::get_mesh_geometry,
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
        graspd_core::mesh::MeshFormat,
        graspd_core::mesh::Units,
        super::problem::Problem,
        MeshInfo,
        MeshPage,
        ScoreItem,
        ItemError,
        PlanSummary,
        PlanStreamEvent,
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
