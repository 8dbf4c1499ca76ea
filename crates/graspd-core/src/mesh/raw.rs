//! An unprocessed triangle list, as read from a file or produced by a generator.

use nalgebra::Point3;

/// Vertices and triangles exactly as a file or generator gives them (units unspecified,
/// no welding, no orientation fix). Indices are 0-based into `vertices`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RawMesh {
    /// Vertex positions.
    pub vertices: Vec<Point3<f64>>,
    /// Triangles as vertex index triples.
    pub triangles: Vec<[u32; 3]>,
}
