//! OpenAPI schemas of values whose serde form the derive cannot see: a gripper given as a
//! preset name or an object, and numbers written as `"inf"` when infinite (the core types
//! name them in `#[schema(schema_with = ...)]`); and the `ToSchema` of the types whose
//! derived schema code generators cannot use: [`FailureOut`] (a tagged union flattened with
//! a message: one named schema per kind) and [`SupportPlaneSpec`] (a name or a custom plane,
//! the plane a named schema). The REST adapter's document uses them.

use crate::gripper::{Gripper, SupportPlaneSpec};
use crate::metrics::ClosureFailure;
use crate::score::FailureOut;
use utoipa::openapi::schema::{
    ArrayBuilder, Discriminator, Object, ObjectBuilder, OneOfBuilder, Ref, Schema, Type,
};
use utoipa::openapi::{KnownFormat, RefOr, SchemaFormat};
use utoipa::{PartialSchema, ToSchema};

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

/// A gripper field: a preset name or a gripper object (see [`crate::gripper::GripperChoice`]).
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

fn double() -> ObjectBuilder {
    ObjectBuilder::new()
        .schema_type(Type::Number)
        .format(Some(SchemaFormat::KnownFormat(KnownFormat::Double)))
}

fn non_finite() -> ObjectBuilder {
    ObjectBuilder::new()
        .schema_type(Type::String)
        .enum_values(Some(["inf", "-inf", "nan"]))
        .description(Some("A non-finite value (JSON has no infinity)"))
}

/// A number that is written as the string `"inf"` (`"-inf"`, `"nan"`) when not finite.
pub fn number_or_inf() -> RefOr<Schema> {
    OneOfBuilder::new().item(double()).item(non_finite()).into()
}

/// An optional [`number_or_inf`].
pub fn optional_number_or_inf() -> RefOr<Schema> {
    OneOfBuilder::new()
        .item(double())
        .item(non_finite())
        .item(ObjectBuilder::new().schema_type(Type::Null))
        .into()
}

/// A string schema of the one value `value`: the tag of a member of a tagged union.
pub fn tag(value: &str) -> ObjectBuilder {
    ObjectBuilder::new()
        .schema_type(Type::String)
        .enum_values(Some([value]))
}

/// A union tagged by `property`: one of the named schemas `members` (`(tag value, schema
/// name)`), each an object whose `property` is its tag, with the discriminator that maps the
/// tags to them. Every member is a component of its own (code generators name a class after
/// each and cannot merge an inline `allOf` inside a `oneOf`).
pub fn tagged_union<'a>(
    property: &str,
    members: impl IntoIterator<Item = (&'a str, &'a str)>,
    description: &str,
) -> RefOr<Schema> {
    let members: Vec<(&str, &str)> = members.into_iter().collect();
    let mut one_of = OneOfBuilder::new();
    for (_, name) in &members {
        one_of = one_of.item(Ref::from_schema_name(*name));
    }
    let mapping = members
        .iter()
        .map(|(value, name)| (*value, format!("#/components/schemas/{name}")));
    one_of
        .discriminator(Some(Discriminator::with_mapping(property, mapping)))
        .description(Some(description))
        .into()
}

/// The name of the [`FailureOut`] member of closure failure `kind`: `outside_cone` is
/// `OutsideConeFailure`.
fn failure_name(kind: &str) -> String {
    let mut name: String = kind
        .split('_')
        .map(|w| {
            let mut c = w.chars();
            c.next()
                .map(|f| f.to_ascii_uppercase().to_string() + c.as_str())
                .unwrap_or_default()
        })
        .collect();
    name.push_str("Failure");
    name
}

/// The members of [`FailureOut`]: each variant of [`ClosureFailure`] (its derived schema,
/// tagged by `kind`) with the `message` that `FailureOut` flattens it with, as `(kind,
/// name, schema)`.
fn failure_members() -> Vec<(String, String, Object)> {
    let RefOr::T(Schema::OneOf(variants)) = ClosureFailure::schema() else {
        unreachable!("ClosureFailure is a oneOf of its variants")
    };
    variants
        .items
        .into_iter()
        .map(|item| {
            let RefOr::T(Schema::Object(mut o)) = item else {
                unreachable!("each ClosureFailure variant is an object")
            };
            let kind = match &o.properties.get("kind") {
                Some(RefOr::T(Schema::Object(k))) => k
                    .enum_values
                    .as_ref()
                    .and_then(|v| v.first())
                    .and_then(|v| v.as_str())
                    .map(str::to_string),
                _ => None,
            }
            .expect("each ClosureFailure variant is tagged by `kind`");
            let name = failure_name(&kind);
            if !o.properties.contains_key("message") {
                o.properties.insert(
                    "message".into(),
                    ObjectBuilder::new()
                        .schema_type(Type::String)
                        .description(Some("A sentence for people."))
                        .into(),
                );
                o.required.push("message".into());
            }
            o.title = Some(name.clone());
            (kind, name, o)
        })
        .collect()
}

/// A closure failure with its message: `{"kind": "outside_cone", "contact": 0, ...,
/// "message": "..."}` (the [`ClosureFailure`] flattened with the message), one schema per
/// kind.
impl PartialSchema for FailureOut {
    fn schema() -> RefOr<Schema> {
        let members = failure_members();
        tagged_union(
            "kind",
            members.iter().map(|(k, n, _)| (k.as_str(), n.as_str())),
            "Why a grasp is not in force closure, tagged by `kind`, with a sentence for people (`message`).",
        )
    }
}

impl ToSchema for FailureOut {
    fn schemas(schemas: &mut Vec<(String, RefOr<Schema>)>) {
        schemas.extend(
            failure_members()
                .into_iter()
                .map(|(_, name, o)| (name, Schema::Object(o).into())),
        );
    }
}

fn point3(description: &str) -> ArrayBuilder {
    ArrayBuilder::new()
        .items(double())
        .min_items(Some(3))
        .max_items(Some(3))
        .description(Some(description))
}

/// `"auto"`, `"none"`, or `{"custom": {"point": [x, y, z], "normal": [x, y, z]}}` (serde's
/// external tagging of [`SupportPlaneSpec`]); the custom plane is the component `Plane`.
impl PartialSchema for SupportPlaneSpec {
    fn schema() -> RefOr<Schema> {
        let named = ObjectBuilder::new()
            .schema_type(Type::String)
            .title(Some("SupportPlaneKind"))
            .enum_values(Some(["auto", "none"]))
            .description(Some(
                "`auto`: the plane under the mesh's lowest point, normal = up (anti-gravity); \
                 `none`: no support plane.",
            ));
        let custom = ObjectBuilder::new()
            .schema_type(Type::Object)
            .title(Some("CustomSupportPlane"))
            .property("custom", Ref::from_schema_name("Plane"))
            .required("custom")
            .description(Some(
                "A given plane: a point on it (m) and its upward normal.",
            ));
        OneOfBuilder::new()
            .item(named)
            .item(custom)
            .description(Some("Where the support plane (table) is."))
            .into()
    }
}

impl ToSchema for SupportPlaneSpec {
    fn schemas(schemas: &mut Vec<(String, RefOr<Schema>)>) {
        let plane = ObjectBuilder::new()
            .schema_type(Type::Object)
            .property("point", point3("A point of the plane (m)."))
            .property("normal", point3("Its upward normal (need not be unit)."))
            .required("point")
            .required("normal")
            .description(Some("A plane: a point on it (m) and its upward normal."));
        schemas.push(("Plane".into(), plane.into()));
    }
}
