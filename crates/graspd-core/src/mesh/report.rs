//! A serialisable description of a processed mesh.

use serde::{Deserialize, Serialize};

/// Axis-aligned bounding box, metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct BoundingBox {
    /// Smallest x, y, z (m).
    pub min: [f64; 3],
    /// Largest x, y, z (m).
    pub max: [f64; 3],
}

impl BoundingBox {
    /// Size along x, y, z (m).
    pub fn extents(&self) -> [f64; 3] {
        [
            self.max[0] - self.min[0],
            self.max[1] - self.min[1],
            self.max[2] - self.min[2],
        ]
    }

    /// Length of the diagonal (m).
    pub fn diagonal(&self) -> f64 {
        let [x, y, z] = self.extents();
        (x * x + y * y + z * z).sqrt()
    }
}

/// Summary of a processed [`Mesh`](super::Mesh): size, topology, mass properties and what
/// repair changed. All lengths in metres.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct MeshReport {
    /// Number of triangles after repair.
    pub triangles: usize,
    /// Number of vertices after welding.
    pub vertices: usize,
    /// Edge-connected components.
    pub components: usize,
    /// Every edge is shared by exactly two triangles traversing it in opposite directions.
    pub watertight: bool,
    /// Axis-aligned bounding box (m).
    pub bounding_box: BoundingBox,
    /// Surface area (m²).
    pub area: f64,
    /// Enclosed volume (m³); approximate if the mesh is not watertight.
    pub volume: f64,
    /// Centre of mass of the solid for uniform density (m); the surface centroid if the mesh
    /// encloses no volume (see `warnings`).
    pub center_of_mass: [f64; 3],
    /// Inertia tensor about the centre of mass per kilogram of mass (m²; multiply by the mass
    /// in kg for kg·m²), i.e. the unit-density inertia divided by the volume. Row-major.
    /// For a thin-shell fallback, per kilogram of a uniform shell.
    pub inertia: [[f64; 3]; 3],
    /// What repair changed and anything suspicious, as sentences.
    pub warnings: Vec<String>,
}

/// `30720` → `"30,720"`.
pub(crate) fn thousands(n: usize) -> String {
    let digits = n.to_string();
    let mut out = String::with_capacity(digits.len() + digits.len() / 3);
    for (i, ch) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i) % 3 == 0 {
            out.push(',');
        }
        out.push(ch);
    }
    out
}

/// "1 triangle" / "2 triangles" (`many` is the plural form).
pub(crate) fn plural(n: usize, one: &str, many: &str) -> String {
    if n == 1 {
        format!("1 {one}")
    } else {
        format!("{} {many}", thousands(n))
    }
}

/// A warning if the largest extent suggests the file's units were not metres.
pub(crate) fn units_warning(largest_extent: f64) -> Option<String> {
    if largest_extent > 5.0 {
        let guess = [("mm", 1e-3), ("cm", 1e-2), ("in", 0.0254)]
            .into_iter()
            .find(|(_, f)| (0.005..=5.0).contains(&(largest_extent * f)))
            .map(|(u, _)| u)
            .unwrap_or("mm");
        Some(format!(
            "bounding box is {} m across: were the units {guess}? (give the file's units: `--units {guess}` on the command line, `?units={guess}` over REST, `units` in gRPC)",
            human(largest_extent)
        ))
    } else if largest_extent < 1e-3 {
        Some(format!(
            "bounding box is only {} mm across: is the object really this small? (if the file is in metres, give no units or units m)",
            human(largest_extent * 1e3)
        ))
    } else {
        None
    }
}

/// A short human-readable number: 40, 2.5, 0.012.
fn human(x: f64) -> String {
    if x >= 100.0 {
        format!("{x:.0}")
    } else if x >= 1.0 {
        let s = format!("{x:.1}");
        s.strip_suffix(".0").map(str::to_string).unwrap_or(s)
    } else if x >= 0.01 {
        format!("{x:.2}")
    } else {
        format!("{x:.1e}")
    }
}
