//! OpenAPI schemas of values whose serde form the derive cannot see: a gripper given as a
//! preset name or an object, and numbers written as `"inf"` when infinite. The core types
//! name them in `#[schema(schema_with = ...)]`; the REST adapter's document uses them.

use crate::gripper::Gripper;
use utoipa::openapi::schema::{ObjectBuilder, OneOfBuilder, Ref, Schema, Type};
use utoipa::openapi::{KnownFormat, RefOr, SchemaFormat};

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
