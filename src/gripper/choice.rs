//! Grippers as requests name them: a preset name (`"sawyer"`), a preset with overrides
//! (`{"name": "sawyer", "max_grip_force": 30}`), or a full custom gripper (every dimension
//! given, any name). Used by the `gripper` fields of plan and score requests.

use super::spec::Gripper;
use serde::{Deserialize, Deserializer};

/// Builds a gripper from a JSON value: a preset name, a preset name with some fields
/// overridden, or a complete custom gripper. Not validated here (requests validate).
///
/// # Errors
/// A sentence naming the unknown preset, a missing field or an unknown field.
pub fn gripper_from_value(v: serde_json::Value) -> Result<Gripper, String> {
    match v {
        serde_json::Value::String(name) => Gripper::preset(&name).map_err(|e| e.to_string()),
        serde_json::Value::Object(fields) => {
            let name = fields.get("name").and_then(|n| n.as_str()).unwrap_or("");
            match Gripper::preset(name) {
                Ok(preset) => {
                    let mut base = serde_json::to_value(preset).map_err(|e| e.to_string())?;
                    let obj = base.as_object_mut().expect("a gripper is a JSON object");
                    for (k, val) in fields {
                        obj.insert(k, val);
                    }
                    serde_json::from_value(base).map_err(|e| e.to_string())
                }
                Err(_) => serde_json::from_value(serde_json::Value::Object(fields)).map_err(|e| {
                    format!(
                        "{e} (a custom gripper gives every dimension; or name a preset: {})",
                        Gripper::PRESETS.join(", ")
                    )
                }),
            }
        }
        other => Err(format!(
            "expected a preset name or a gripper object, got {other}"
        )),
    }
}

/// `deserialize_with` for a [`Gripper`] field (see [`gripper_from_value`]).
pub fn deserialize_gripper<'de, D: Deserializer<'de>>(d: D) -> Result<Gripper, D::Error> {
    gripper_from_value(serde_json::Value::deserialize(d)?).map_err(serde::de::Error::custom)
}

/// `deserialize_with` for an optional [`Gripper`] field (`null` = none).
pub fn deserialize_opt_gripper<'de, D: Deserializer<'de>>(
    d: D,
) -> Result<Option<Gripper>, D::Error> {
    match serde_json::Value::deserialize(d)? {
        serde_json::Value::Null => Ok(None),
        v => gripper_from_value(v)
            .map(Some)
            .map_err(serde::de::Error::custom),
    }
}
