//! [`Gripper`]: the dimensions of a parallel-jaw gripper, loading and validation.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::error::GripperError;

/// The largest gripper length accepted (m): 1 m. Every dimension of a parallel-jaw gripper is
/// well below it; a larger value is a dimension given in millimetres.
pub const MAX_GRIPPER_LENGTH: f64 = 1.0;

/// Default [`Gripper::pregrasp_clearance`]: 5 mm on each side.
pub const DEFAULT_PREGRASP_CLEARANCE: f64 = 0.005;

fn default_pregrasp_clearance() -> f64 {
    DEFAULT_PREGRASP_CLEARANCE
}

/// A parallel-jaw gripper modelled as three boxes (two fingers and a palm) in the tip frame.
///
/// Tip frame: origin at the grasp centre, y along the closing axis (finger 0 at -y, finger 1 at
/// +y), z the approach direction (from the gripper into the object), x = y × z. All lengths
/// are in metres, forces in newtons. The fingertips are at `z = +contact_depth`, the finger
/// bases (and the palm's front face) at `z = contact_depth - finger_length`.
///
/// Build one with [`Gripper::preset`], [`Gripper::from_json_str`] or [`Gripper::from_path`]
/// (all validated), or by hand and then call [`Gripper::validate`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct Gripper {
    /// Name of the gripper (non-empty).
    pub name: String,
    /// Smallest separation of the fingers' inner faces (m, >= 0).
    pub min_opening: f64,
    /// Largest separation of the fingers' inner faces (m, > 0, >= `min_opening`).
    pub max_opening: f64,
    /// Finger length along z, from the fingertip to the palm (m).
    pub finger_length: f64,
    /// Finger width along x (m).
    pub finger_width: f64,
    /// Finger thickness along y, behind its inner face (m).
    pub finger_thickness: f64,
    /// Palm width along y (m).
    pub palm_width: f64,
    /// Palm thickness along x (m).
    pub palm_thickness: f64,
    /// Palm depth along z, behind the fingers (m).
    pub palm_depth: f64,
    /// How far the contact point sits behind the fingertip along -z (m, in
    /// `[0, finger_length)`): the fingertip is at `z = +contact_depth` in the tip frame.
    pub contact_depth: f64,
    /// Extra opening on each side of the object before closing (m, >= 0; default 0.005).
    #[serde(default = "default_pregrasp_clearance")]
    pub pregrasp_clearance: f64,
    /// Largest grip force the gripper can hold (N, > 0), if known.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_grip_force: Option<f64>,
}

impl Gripper {
    /// Parses a gripper from JSON (the fields of [`Gripper`]; unknown fields are rejected;
    /// `pregrasp_clearance` and `max_grip_force` may be omitted) and validates it.
    ///
    /// # Errors
    /// [`GripperError::Json`] for malformed JSON, missing or unknown fields; the errors of
    /// [`Gripper::validate`].
    pub fn from_json_str(json: &str) -> Result<Gripper, GripperError> {
        let g: Gripper =
            serde_json::from_str(json).map_err(|e| GripperError::Json(e.to_string()))?;
        g.validate()?;
        Ok(g)
    }

    /// Reads a JSON gripper file (see [`Gripper::from_json_str`]).
    ///
    /// # Errors
    /// [`GripperError::Io`] if the file cannot be read, otherwise as
    /// [`Gripper::from_json_str`].
    pub fn from_path(path: impl AsRef<Path>) -> Result<Gripper, GripperError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| GripperError::Io {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        Gripper::from_json_str(&text)
    }

    /// The gripper as pretty-printed JSON (readable by [`Gripper::from_json_str`]).
    pub fn to_json_string(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Checks every field: a non-empty name; finite sizes, all positive except
    /// `min_opening` and `pregrasp_clearance` (>= 0), none over [`MAX_GRIPPER_LENGTH`] (a
    /// dimension given in millimetres); `min_opening <= max_opening`;
    /// `0 <= contact_depth < finger_length`; a positive finite `max_grip_force` if given.
    ///
    /// # Errors
    /// [`GripperError::EmptyName`], or [`GripperError::Invalid`] naming the first bad field
    /// and its value.
    pub fn validate(&self) -> Result<(), GripperError> {
        if self.name.trim().is_empty() {
            return Err(GripperError::EmptyName);
        }
        let bad = |field: &'static str, value: f64, expected: String| GripperError::Invalid {
            gripper: self.name.clone(),
            field,
            value,
            expected,
        };
        let non_negative = [
            ("min_opening", self.min_opening),
            ("pregrasp_clearance", self.pregrasp_clearance),
        ];
        for (field, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return Err(bad(field, v, "a finite length >= 0 m".into()));
            }
        }
        let positive = [
            ("max_opening", self.max_opening),
            ("finger_length", self.finger_length),
            ("finger_width", self.finger_width),
            ("finger_thickness", self.finger_thickness),
            ("palm_width", self.palm_width),
            ("palm_thickness", self.palm_thickness),
            ("palm_depth", self.palm_depth),
        ];
        for (field, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(field, v, "a finite length > 0 m".into()));
            }
        }
        // Lengths are metres: a parallel-jaw gripper is well under a metre in every dimension,
        // so a larger value is almost surely millimetres.
        let depth = [("contact_depth", self.contact_depth)];
        for &(field, v) in non_negative.iter().chain(&positive).chain(&depth) {
            if v > MAX_GRIPPER_LENGTH {
                return Err(bad(
                    field,
                    v,
                    format!(
                        "a length in metres, at most {MAX_GRIPPER_LENGTH} m (in millimetres, {} would be {} m)",
                        crate::number::Short(v),
                        crate::number::Short(v / 1000.0)
                    ),
                ));
            }
        }
        if self.min_opening > self.max_opening {
            return Err(bad(
                "min_opening",
                self.min_opening,
                format!("at most max_opening ({} m)", self.max_opening),
            ));
        }
        if !(self.contact_depth.is_finite()
            && self.contact_depth >= 0.0
            && self.contact_depth < self.finger_length)
        {
            return Err(bad(
                "contact_depth",
                self.contact_depth,
                format!(
                    "in [0, finger_length) = [0, {}) m (the contact sits behind the fingertip)",
                    self.finger_length
                ),
            ));
        }
        if let Some(f) = self.max_grip_force {
            if !(f.is_finite() && f > 0.0) {
                return Err(bad("max_grip_force", f, "a finite force > 0 N".into()));
            }
        }
        Ok(())
    }

    /// Whether an object `width` metres across (between the two contacts) fits between the
    /// fingers: `min_opening <= width <= max_opening`.
    pub fn fits(&self, width: f64) -> bool {
        width.is_finite() && width >= self.min_opening && width <= self.max_opening
    }

    /// The opening (m) to approach with for contacts `width` metres apart: `width` plus
    /// `pregrasp_clearance` on each side, capped at `max_opening`. `None` if the width does
    /// not [fit](Gripper::fits).
    pub fn pregrasp_opening(&self, width: f64) -> Option<f64> {
        self.fits(width)
            .then(|| (width + 2.0 * self.pregrasp_clearance).min(self.max_opening))
    }
}
