//! [`GripperError`]: why a gripper description is unusable.

use std::path::PathBuf;

/// Why a gripper preset, file or description was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GripperError {
    /// No preset of that name (see [`Gripper::PRESETS`](super::Gripper::PRESETS)).
    #[error("unknown gripper preset `{name}` (known presets: {known})")]
    UnknownPreset {
        /// The name asked for.
        name: String,
        /// The known preset names, comma-separated.
        known: String,
    },
    /// The gripper has an empty name.
    #[error("gripper `name` must not be empty")]
    EmptyName,
    /// A numeric field is out of range.
    #[error("gripper `{gripper}`: field `{field}` = {value} is invalid: {expected}")]
    Invalid {
        /// Name of the gripper.
        gripper: String,
        /// The offending field, as spelt in JSON.
        field: &'static str,
        /// Its value (m, or N for `max_grip_force`).
        value: f64,
        /// What the field must be.
        expected: String,
    },
    /// A custom gripper (its name is not a preset's) misses a dimension.
    #[error("gripper `{name}`: missing field `{field}` (a custom gripper gives every dimension; or name a preset to override some of its fields: {presets})")]
    Incomplete {
        /// The custom gripper's name.
        name: String,
        /// The first missing field.
        field: &'static str,
        /// The preset names, comma-separated.
        presets: String,
    },
    /// The gripper file could not be read.
    #[error("cannot read gripper file {}: {message}", .path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error message.
        message: String,
    },
    /// The JSON is malformed, misses a field or has an unknown one.
    #[error("invalid gripper JSON: {0}")]
    Json(String),
}

impl GripperError {
    /// The offending field of the gripper, when one field it gives is to blame (as spelt in
    /// JSON).
    pub fn field(&self) -> Option<&'static str> {
        match self {
            Self::Invalid { field, .. } => Some(field),
            Self::EmptyName => Some("name"),
            // A missing dimension is not a field of the request: the gripper is to blame.
            Self::Incomplete { .. }
            | Self::UnknownPreset { .. }
            | Self::Io { .. }
            | Self::Json(_) => None,
        }
    }
}
