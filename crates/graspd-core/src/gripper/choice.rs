//! Grippers as requests name them: a preset name (`"sawyer"`), a preset with overrides
//! (`{"name": "sawyer", "max_grip_force": 30}`), or a full custom gripper (every dimension
//! given, any other name). [`GripperChoice`] is that choice as a type; its one
//! [`GripperChoice::resolve`] gives the [`Gripper`]. The `gripper` fields of plan and score
//! requests deserialise through it, and the gRPC adapter builds one from its message.

use super::error::GripperError;
use super::spec::Gripper;
use serde::{Deserialize, Deserializer};

/// The fields of a [`Gripper`], each optional: the overrides of a preset, or the dimensions
/// of a custom gripper before every one is known to be given (m; N for `max_grip_force`).
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GripperPatch {
    /// A preset's name (then the other fields override it), or a custom gripper's name.
    pub name: Option<String>,
    /// See [`Gripper::min_opening`] (m).
    pub min_opening: Option<f64>,
    /// See [`Gripper::max_opening`] (m).
    pub max_opening: Option<f64>,
    /// See [`Gripper::finger_length`] (m).
    pub finger_length: Option<f64>,
    /// See [`Gripper::finger_width`] (m).
    pub finger_width: Option<f64>,
    /// See [`Gripper::finger_thickness`] (m).
    pub finger_thickness: Option<f64>,
    /// See [`Gripper::palm_width`] (m).
    pub palm_width: Option<f64>,
    /// See [`Gripper::palm_thickness`] (m).
    pub palm_thickness: Option<f64>,
    /// See [`Gripper::palm_depth`] (m).
    pub palm_depth: Option<f64>,
    /// See [`Gripper::contact_depth`] (m).
    pub contact_depth: Option<f64>,
    /// See [`Gripper::pregrasp_clearance`] (m; default 0.005 for a custom gripper).
    pub pregrasp_clearance: Option<f64>,
    /// See [`Gripper::max_grip_force`] (N).
    pub max_grip_force: Option<f64>,
}

impl GripperPatch {
    /// Whether no field but `name` is given.
    pub fn is_name_only(&self) -> bool {
        *self
            == Self {
                name: self.name.clone(),
                ..Self::default()
            }
    }

    /// `base` with every given field replaced (the name too, when given).
    pub fn apply(&self, mut base: Gripper) -> Gripper {
        if let Some(n) = &self.name {
            base.name.clone_from(n);
        }
        let fields: [(&mut f64, Option<f64>); 10] = [
            (&mut base.min_opening, self.min_opening),
            (&mut base.max_opening, self.max_opening),
            (&mut base.finger_length, self.finger_length),
            (&mut base.finger_width, self.finger_width),
            (&mut base.finger_thickness, self.finger_thickness),
            (&mut base.palm_width, self.palm_width),
            (&mut base.palm_thickness, self.palm_thickness),
            (&mut base.palm_depth, self.palm_depth),
            (&mut base.contact_depth, self.contact_depth),
            (&mut base.pregrasp_clearance, self.pregrasp_clearance),
        ];
        for (slot, v) in fields {
            if let Some(v) = v {
                *slot = v;
            }
        }
        if self.max_grip_force.is_some() {
            base.max_grip_force = self.max_grip_force;
        }
        base
    }

    /// The custom gripper these fields describe: every dimension must be given
    /// (`pregrasp_clearance` defaults to [`super::DEFAULT_PREGRASP_CLEARANCE`],
    /// `max_grip_force` to unknown).
    ///
    /// # Errors
    /// [`GripperError::Incomplete`] naming the first missing field.
    pub fn into_custom(self) -> Result<Gripper, GripperError> {
        let need = |field: &'static str, v: Option<f64>| {
            v.ok_or_else(|| GripperError::Incomplete {
                name: self.name.clone().unwrap_or_default(),
                field,
                presets: Gripper::PRESETS.join(", "),
            })
        };
        Ok(Gripper {
            min_opening: need("min_opening", self.min_opening)?,
            max_opening: need("max_opening", self.max_opening)?,
            finger_length: need("finger_length", self.finger_length)?,
            finger_width: need("finger_width", self.finger_width)?,
            finger_thickness: need("finger_thickness", self.finger_thickness)?,
            palm_width: need("palm_width", self.palm_width)?,
            palm_thickness: need("palm_thickness", self.palm_thickness)?,
            palm_depth: need("palm_depth", self.palm_depth)?,
            contact_depth: need("contact_depth", self.contact_depth)?,
            pregrasp_clearance: self
                .pregrasp_clearance
                .unwrap_or(super::DEFAULT_PREGRASP_CLEARANCE),
            max_grip_force: self.max_grip_force,
            name: self.name.unwrap_or_default(),
        })
    }
}

/// A gripper as a request gives it.
#[derive(Debug, Clone, PartialEq)]
pub enum GripperChoice {
    /// A built-in gripper by name ([`Gripper::preset`]: case-insensitive, `_` for `-`).
    Preset(String),
    /// A preset (`name`) with the other given fields overriding its dimensions.
    Patch(GripperPatch),
    /// A gripper with every dimension given.
    Custom(Gripper),
}

impl GripperChoice {
    /// The choice a set of fields makes: a patch when `name` is a preset, else a custom
    /// gripper (which needs every dimension).
    ///
    /// # Errors
    /// [`GripperError::UnknownPreset`] for a name alone that is no preset;
    /// [`GripperError::Incomplete`] for a custom gripper with a dimension missing.
    pub fn from_fields(fields: GripperPatch) -> Result<Self, GripperError> {
        let preset = fields.name.as_deref().map(Gripper::preset);
        match preset {
            Some(Ok(_)) => Ok(Self::Patch(fields)),
            Some(Err(unknown)) if fields.is_name_only() => Err(unknown),
            _ => fields.into_custom().map(Self::Custom),
        }
    }

    /// The gripper chosen. Not validated here (requests validate it with the rest of their
    /// fields, [`Gripper::validate`]).
    ///
    /// # Errors
    /// [`GripperError::UnknownPreset`] for a preset name that is not one.
    pub fn resolve(self) -> Result<Gripper, GripperError> {
        match self {
            Self::Preset(name) => Gripper::preset(&name),
            Self::Patch(patch) => {
                let preset = Gripper::preset(patch.name.as_deref().unwrap_or_default())?;
                // The preset's own name, whatever the request's spelling.
                let name = preset.name.clone();
                Ok(Gripper {
                    name,
                    ..patch.apply(preset)
                })
            }
            Self::Custom(g) => Ok(g),
        }
    }
}

impl<'de> Deserialize<'de> for GripperChoice {
    /// A string is a preset name; an object is a patch of the preset it names, or a custom
    /// gripper (its field errors, e.g. an unknown field, are reported as they are).
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Choice;
        impl<'de> serde::de::Visitor<'de> for Choice {
            type Value = GripperChoice;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a gripper preset name or a gripper object")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Self::Value, E> {
                Ok(GripperChoice::Preset(v.to_string()))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                map: A,
            ) -> Result<Self::Value, A::Error> {
                let fields =
                    GripperPatch::deserialize(serde::de::value::MapAccessDeserializer::new(map))?;
                GripperChoice::from_fields(fields).map_err(serde::de::Error::custom)
            }
        }
        d.deserialize_any(Choice)
    }
}

/// `deserialize_with` for a [`Gripper`] field given as a [`GripperChoice`].
pub fn deserialize_gripper<'de, D: Deserializer<'de>>(d: D) -> Result<Gripper, D::Error> {
    GripperChoice::deserialize(d)?
        .resolve()
        .map_err(serde::de::Error::custom)
}

/// `deserialize_with` for an optional [`Gripper`] field (`null` = none).
pub fn deserialize_opt_gripper<'de, D: Deserializer<'de>>(
    d: D,
) -> Result<Option<Gripper>, D::Error> {
    Option::<GripperChoice>::deserialize(d)?
        .map(GripperChoice::resolve)
        .transpose()
        .map_err(serde::de::Error::custom)
}
