//! The typed error returned by every fallible mesh operation.

use std::path::PathBuf;

use super::format::MeshFormat;

/// Everything that can go wrong while loading or repairing a mesh.
///
/// Every variant says what is wrong and, where known, where (format, 1-based line number,
/// 0-based face or vertex index); its `Display` text is a sentence a user can act on.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MeshError {
    /// The data is empty or contains only whitespace.
    #[error("the mesh data is empty (or only whitespace): there is nothing to load; check that the right file was given")]
    Empty,

    /// The data is larger than [`MeshLimits::max_bytes`](super::MeshLimits::max_bytes).
    #[error("the mesh data is {bytes} bytes, over the limit of {max} bytes: simplify the mesh or raise MeshLimits::max_bytes")]
    TooLarge {
        /// Size of the data, in bytes.
        bytes: u64,
        /// The limit, in bytes.
        max: u64,
    },

    /// The mesh has (or its header claims) more triangles than
    /// [`MeshLimits::max_triangles`](super::MeshLimits::max_triangles).
    #[error("the mesh has more than {max} triangles ({count} counted or claimed): decimate the mesh or raise MeshLimits::max_triangles")]
    TooManyTriangles {
        /// Triangles counted so far (or claimed by the header).
        count: u64,
        /// The limit.
        max: u64,
    },

    /// The mesh has (or its header claims) more vertices than
    /// [`MeshLimits::max_vertices`](super::MeshLimits::max_vertices).
    #[error("the mesh has more than {max} vertices ({count} counted or claimed): decimate the mesh or raise MeshLimits::max_vertices")]
    TooManyVertices {
        /// Vertices counted so far (or claimed by the header).
        count: u64,
        /// The limit.
        max: u64,
    },

    /// The data parsed but defines no face at all (for example a point cloud).
    #[error("{} has {} but no faces: a mesh needs at least one triangle (is this a point cloud?)", fmt_source(*format), count(*vertices, "vertex", "vertices"))]
    NoTriangles {
        /// Format of the data, if it came from a file.
        format: Option<MeshFormat>,
        /// Number of vertices that were read.
        vertices: usize,
    },

    /// Every triangle was degenerate (repeated vertex or zero area), so nothing is left after repair.
    #[error("{} degenerate (repeated vertices or zero area): the mesh has no surface; check the units and the export settings", if *dropped == 1 { "the only triangle is".to_string() } else { format!("all {dropped} triangles are") })]
    AllDegenerate {
        /// Number of triangles dropped.
        dropped: usize,
    },

    /// A vertex coordinate is NaN or infinite (in the file, or after unit conversion).
    #[error("{}vertex {vertex} has a non-finite coordinate (NaN or infinity): fix or remove that vertex", fmt_at(*format, *line, None))]
    NonFinite {
        /// Format of the data, if it came from a file.
        format: Option<MeshFormat>,
        /// 0-based vertex index.
        vertex: usize,
        /// 1-based line number, for text formats.
        line: Option<usize>,
    },

    /// A vertex used by a triangle lies farther than
    /// [`MAX_COORDINATE`](super::MAX_COORDINATE) from the origin along an axis (after unit
    /// conversion).
    #[error("vertex {vertex} has a coordinate of {value:.3e} m, beyond the ±{limit} m (1 km) that any graspable object lies within: check the units the file was read in (the `units` option: m, cm, mm or in) and its export settings")]
    OutOfBounds {
        /// 0-based vertex index.
        vertex: usize,
        /// The coordinate (m).
        value: f64,
        /// The bound (m).
        limit: f64,
    },

    /// The mesh's bounding box is smaller than [`MIN_EXTENT`](super::MIN_EXTENT) along
    /// every axis (after unit conversion).
    #[error("the mesh is only {extent:.3e} m across, below the {limit:.0e} m (0.1 µm) any graspable object spans: check the units the file was read in (the `units` option: m, cm, mm or in) and its export settings")]
    TooSmall {
        /// The largest extent of its bounding box (m).
        extent: f64,
        /// The bound (m).
        limit: f64,
    },

    /// A face refers to a vertex that does not exist.
    #[error("{}face index {index} out of range (file has {vertex_count} vertices)", fmt_at(*format, *line, *face))]
    IndexOutOfRange {
        /// Format of the data, if it came from a file.
        format: Option<MeshFormat>,
        /// The index exactly as written (1-based or negative for OBJ, 0-based otherwise).
        index: i64,
        /// Number of vertices available to that face.
        vertex_count: usize,
        /// 1-based line number, for text formats.
        line: Option<usize>,
        /// 0-based face index, where the line is not known.
        face: Option<usize>,
    },

    /// Binary data ends before the end of the last element.
    #[error("{format} data is truncated: it needs at least {expected} bytes but has only {got}; the file was probably cut off during a copy or download")]
    Truncated {
        /// Format of the data.
        format: MeshFormat,
        /// Bytes the data needs (a lower bound where the exact size is unknown).
        expected: u64,
        /// Bytes actually present.
        got: u64,
    },

    /// The header claims more elements than the data can hold (checked before allocating).
    #[error("{format} header gives {claimed} as the {element} count but the data holds at most {available}: the file is truncated or its header is wrong")]
    HeaderCountMismatch {
        /// Format of the data.
        format: MeshFormat,
        /// What was counted ("vertex", "face", "triangle", or a PLY element name).
        element: String,
        /// Count claimed by the header.
        claimed: u64,
        /// Most elements the data can hold (or the number actually found).
        available: u64,
    },

    /// The data is not a mesh in any supported format.
    #[error("the data is not a recognised mesh ({detail}); supported formats are OBJ, STL (ASCII or binary), PLY (ASCII or binary) and OFF")]
    UnknownFormat {
        /// What the data looked like.
        detail: String,
    },

    /// The data is in a known format but is malformed.
    #[error("{}{message}", fmt_at(Some(*format), *line, None))]
    Parse {
        /// Format being parsed.
        format: MeshFormat,
        /// 1-based line number, when known.
        line: Option<usize>,
        /// What is wrong.
        message: String,
    },

    /// A file could not be read.
    #[error("cannot read mesh file {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },

    /// A format name (e.g. from the command line) is not one of obj, stl, ply, off.
    #[error("unknown mesh format {name:?}: expected one of obj, stl, ply, off")]
    InvalidFormatName {
        /// The name given.
        name: String,
    },

    /// A units name (e.g. from the command line) is not one of m, mm, cm, in.
    #[error("unknown units {name:?}: expected one of m, mm, cm, in (or inch)")]
    InvalidUnits {
        /// The name given.
        name: String,
    },
}

/// "1 vertex", "2 vertices".
fn count(n: usize, one: &str, many: &str) -> String {
    if n == 1 {
        format!("1 {one}")
    } else {
        format!("{n} {many}")
    }
}

/// "OBJ file", "mesh" and so on.
fn fmt_source(format: Option<MeshFormat>) -> String {
    match format {
        Some(f) => format!("the {f} file"),
        None => "the mesh".to_string(),
    }
}

/// "OBJ line 17: ", "PLY face 3: ", "face 3: ", "OBJ: " or "".
fn fmt_at(format: Option<MeshFormat>, line: Option<usize>, face: Option<usize>) -> String {
    let what = match format {
        Some(f) => f.to_string(),
        None => "mesh".to_string(),
    };
    match (line, face) {
        (Some(l), _) => format!("{what} line {l}: "),
        (None, Some(f)) => format!("{what} face {f}: "),
        (None, None) if format.is_some() => format!("{what}: "),
        (None, None) => String::new(),
    }
}

impl MeshError {
    /// A [`MeshError::Parse`] for `format` at an optional 1-based line.
    pub(crate) fn parse(
        format: MeshFormat,
        line: Option<usize>,
        message: impl Into<String>,
    ) -> Self {
        MeshError::Parse {
            format,
            line,
            message: message.into(),
        }
    }
}
