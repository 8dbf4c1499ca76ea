//! Length units of mesh files and resource limits applied while loading.

use std::fmt;
use std::str::FromStr;

use super::error::MeshError;

/// Length unit of the coordinates in a mesh file. Meshes are converted to metres at load.
/// Its [`name`](Units::name) is the one spelling every front end uses.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, Default, serde::Serialize, serde::Deserialize,
)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub enum Units {
    /// Metres (factor 1).
    #[default]
    #[serde(rename = "m")]
    M,
    /// Millimetres (factor 0.001).
    #[serde(rename = "mm")]
    Mm,
    /// Centimetres (factor 0.01).
    #[serde(rename = "cm")]
    Cm,
    /// Inches (factor 0.0254).
    #[serde(rename = "in")]
    Inch,
}

impl Units {
    /// Every unit, in the order the names are listed in messages.
    pub const ALL: [Units; 4] = [Units::M, Units::Mm, Units::Cm, Units::Inch];

    /// Metres per file unit: multiply a file coordinate by this to get metres.
    pub fn to_metres_factor(self) -> f64 {
        match self {
            Units::M => 1.0,
            Units::Mm => 1e-3,
            Units::Cm => 1e-2,
            Units::Inch => 0.0254,
        }
    }

    /// The short name accepted by [`FromStr`]: "m", "mm", "cm" or "in".
    pub fn name(self) -> &'static str {
        match self {
            Units::M => "m",
            Units::Mm => "mm",
            Units::Cm => "cm",
            Units::Inch => "in",
        }
    }
}

impl fmt::Display for Units {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Units {
    type Err = MeshError;

    /// Parses m|mm|cm|in|inch (case-insensitive; long names like "metres" or "inches" too).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "m" | "metre" | "metres" | "meter" | "meters" => Ok(Units::M),
            "mm" | "millimetre" | "millimetres" | "millimeter" | "millimeters" => Ok(Units::Mm),
            "cm" | "centimetre" | "centimetres" | "centimeter" | "centimeters" => Ok(Units::Cm),
            "in" | "inch" | "inches" => Ok(Units::Inch),
            _ => Err(MeshError::InvalidUnits {
                name: s.to_string(),
            }),
        }
    }
}

/// Caps on the resources a single load may use; checked before parsing and while parsing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MeshLimits {
    /// Largest accepted input, in bytes (default 512 MiB). Checked before parsing.
    pub max_bytes: usize,
    /// Largest accepted number of triangles after fan triangulation (default 5,000,000).
    pub max_triangles: usize,
    /// Largest accepted number of vertices as stored in the file, before welding
    /// (default 15,000,000: enough for a 5,000,000-triangle soup).
    pub max_vertices: usize,
}

impl Default for MeshLimits {
    fn default() -> Self {
        MeshLimits {
            max_bytes: 512 * 1024 * 1024,
            max_triangles: 5_000_000,
            max_vertices: 15_000_000,
        }
    }
}
