//! PLY reader on top of `ply-rs-bw` (ASCII, binary little and big endian).
//!
//! Reads `vertex` x/y/z (any numeric type, any order, other properties ignored), `face`
//! `vertex_indices` / `vertex_index` lists (any integer type; polygons fan-triangulated) and
//! `tristrips` lists (Stanford scans: strips separated by -1, alternating winding).
//! Other elements are skipped. Header counts are checked against the data size before
//! anything is allocated for them.

use nalgebra::Point3;
use ply_rs_bw::parser::{Parser, Reader};
use ply_rs_bw::ply::{
    ElementDef, Encoding, PropertyAccess, PropertyAccessResult, PropertyType, ScalarType,
};

use crate::mesh::error::MeshError;
use crate::mesh::format::MeshFormat;
use crate::mesh::raw::RawMesh;
use crate::mesh::units::MeshLimits;

const F: MeshFormat = MeshFormat::Ply;

/// Parses PLY data (coordinates in file units).
pub(crate) fn parse(bytes: &[u8], limits: &MeshLimits) -> Result<RawMesh, MeshError> {
    let mut reader = Reader::new(bytes);
    let header = Parser::<Skip>::new()
        .read_header(&mut reader)
        .map_err(convert)?;
    let remaining = reader.get_ref().len() as u64;

    // Every element needs at least this many bytes, so the header cannot claim more than fits.
    let mut needed: u64 = 0;
    for (name, def) in &header.elements {
        let min = min_element_bytes(def, &header.encoding);
        let available = remaining.saturating_sub(needed) / min.max(1);
        if def.count as u64 > available {
            return Err(MeshError::HeaderCountMismatch {
                format: F,
                element: format!("`{name}` element"),
                claimed: def.count as u64,
                available,
            });
        }
        needed = needed.saturating_add((def.count as u64).saturating_mul(min));
    }

    let vertex_def = header
        .elements
        .get("vertex")
        .ok_or_else(|| MeshError::parse(F, None, "the header declares no `vertex` element"))?;
    for axis in ["x", "y", "z"] {
        if !vertex_def.properties.contains_key(axis) {
            return Err(MeshError::parse(
                F,
                None,
                format!("the `vertex` element has no `{axis}` property"),
            ));
        }
    }
    if vertex_def.count > limits.max_vertices {
        return Err(MeshError::TooManyVertices {
            count: vertex_def.count as u64,
            max: limits.max_vertices as u64,
        });
    }
    let vertex_count = vertex_def.count;
    let face_def = header.elements.get("face");
    let strips_def = header.elements.get("tristrips");
    if face_def.is_none() && strips_def.is_none() {
        return Err(MeshError::NoTriangles {
            format: Some(F),
            vertices: vertex_count,
        });
    }
    for (name, def) in [("face", face_def), ("tristrips", strips_def)] {
        let Some(def) = def else { continue };
        if !def.properties.contains_key("vertex_indices")
            && !def.properties.contains_key("vertex_index")
        {
            return Err(MeshError::parse(
                F,
                None,
                format!("the `{name}` element has no `vertex_indices` (or `vertex_index`) list"),
            ));
        }
    }
    if let Some(def) = face_def.filter(|d| d.count > limits.max_triangles) {
        return Err(MeshError::TooManyTriangles {
            count: def.count as u64,
            max: limits.max_triangles as u64,
        });
    }

    let mut vertices = Vec::new();
    let mut faces = Vec::new();
    let mut strips = Vec::new();
    for (name, def) in &header.elements {
        match name.as_str() {
            "vertex" => {
                vertices = Parser::<Vertex>::new()
                    .read_payload_for_element(&mut reader, def, &header)
                    .map_err(convert)?;
            }
            "face" => {
                faces = Parser::<Face>::new()
                    .read_payload_for_element(&mut reader, def, &header)
                    .map_err(convert)?;
            }
            "tristrips" => {
                strips = Parser::<Face>::new()
                    .read_payload_for_element(&mut reader, def, &header)
                    .map_err(convert)?;
            }
            _ => {
                Parser::<Skip>::new()
                    .read_payload_for_element(&mut reader, def, &header)
                    .map_err(convert)?;
            }
        }
    }

    let points = vertices
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let p = Point3::new(v.xyz[0], v.xyz[1], v.xyz[2]);
            if p.coords.iter().all(|c| c.is_finite()) {
                Ok(p)
            } else {
                Err(MeshError::NonFinite {
                    format: Some(F),
                    vertex: i,
                    line: None,
                })
            }
        })
        .collect::<Result<Vec<_>, _>>()?;

    let mut triangles = Vec::with_capacity(faces.len());
    for (i, face) in faces.iter().enumerate() {
        let idx = &face.indices;
        if idx.len() < 3 {
            return Err(MeshError::parse(
                F,
                None,
                format!(
                    "face {i} has {} vertices; a face needs at least 3",
                    idx.len()
                ),
            ));
        }
        let mut resolved = [0u32; 3];
        let check = |index: i64| -> Result<u32, MeshError> {
            match u32::try_from(index) {
                Ok(v) if (v as usize) < vertex_count => Ok(v),
                _ => Err(MeshError::IndexOutOfRange {
                    format: Some(F),
                    index,
                    vertex_count,
                    line: None,
                    face: Some(i),
                }),
            }
        };
        resolved[0] = check(idx[0])?;
        for k in 1..idx.len() - 1 {
            resolved[1] = check(idx[k])?;
            resolved[2] = check(idx[k + 1])?;
            if triangles.len() >= limits.max_triangles {
                return Err(MeshError::TooManyTriangles {
                    count: triangles.len() as u64 + 1,
                    max: limits.max_triangles as u64,
                });
            }
            triangles.push(resolved);
        }
    }
    // Triangle strips: each list holds strips separated by -1 (or its unsigned 0xFFFFFFFF);
    // a strip of n indices makes
    // n - 2 triangles, every other one with its first two vertices swapped so that all keep
    // the strip's winding.
    for (i, strip) in strips.iter().enumerate() {
        for run in strip
            .indices
            .split(|&v| v == -1 || v == i64::from(u32::MAX))
        {
            for k in 0..run.len().saturating_sub(2) {
                let check = |index: i64| -> Result<u32, MeshError> {
                    match u32::try_from(index) {
                        Ok(v) if (v as usize) < vertex_count => Ok(v),
                        _ => Err(MeshError::parse(
                            F,
                            None,
                            format!(
                                "tristrips list {i}: vertex index {index} is out of range \
                                 (the file has {vertex_count} vertices; -1 separates strips)"
                            ),
                        )),
                    }
                };
                let (a, b, c) = (check(run[k])?, check(run[k + 1])?, check(run[k + 2])?);
                if triangles.len() >= limits.max_triangles {
                    return Err(MeshError::TooManyTriangles {
                        count: triangles.len() as u64 + 1,
                        max: limits.max_triangles as u64,
                    });
                }
                triangles.push(if k % 2 == 0 { [a, b, c] } else { [b, a, c] });
            }
        }
    }
    if triangles.is_empty() {
        return Err(MeshError::NoTriangles {
            format: Some(F),
            vertices: points.len(),
        });
    }
    Ok(RawMesh {
        vertices: points,
        triangles,
    })
}

/// Converts a `ply-rs-bw` error into a [`MeshError::Parse`] with its line number.
fn convert(e: ply_rs_bw::parser::ParseError) -> MeshError {
    let line = e.line();
    let mut message = e.to_string();
    if let Some(l) = line {
        let prefix = format!("Line {l}: ");
        if let Some(rest) = message.strip_prefix(&prefix) {
            message = rest.to_string();
        }
    }
    // The crate's messages span several lines ("\n\tString: ...\n\tError: <grammar dump>");
    // keep the first part, on one line.
    let message = message.split("\n\tError:").next().unwrap_or_default();
    let message = message.split_whitespace().collect::<Vec<_>>().join(" ");
    if e.kind() == std::io::ErrorKind::UnexpectedEof {
        return MeshError::parse(
            F,
            line,
            format!("the data ends early (the file is truncated or its header counts are wrong): {message}"),
        );
    }
    MeshError::parse(F, line, message)
}

/// Fewest bytes one element of `def` can take in `encoding`.
fn min_element_bytes(def: &ElementDef, encoding: &Encoding) -> u64 {
    match encoding {
        // Every property is at least one character plus a separator (space or newline).
        Encoding::Ascii => 2 * def.properties.len() as u64,
        Encoding::BinaryBigEndian | Encoding::BinaryLittleEndian => def
            .properties
            .values()
            .map(|p| match &p.data_type {
                PropertyType::Scalar(s) => scalar_size(s),
                PropertyType::List(count, _) => scalar_size(count),
            })
            .sum(),
    }
}

fn scalar_size(s: &ScalarType) -> u64 {
    match s {
        ScalarType::Char | ScalarType::UChar => 1,
        ScalarType::Short | ScalarType::UShort => 2,
        ScalarType::Int | ScalarType::UInt | ScalarType::Float => 4,
        ScalarType::Double => 8,
    }
}

/// A vertex: only x, y, z are kept.
struct Vertex {
    xyz: [f64; 3],
}

impl Vertex {
    fn set(&mut self, name: &str, v: f64) -> PropertyAccessResult {
        let k = match name {
            "x" => 0,
            "y" => 1,
            "z" => 2,
            _ => return PropertyAccessResult::Ignored,
        };
        self.xyz[k] = v;
        PropertyAccessResult::Set
    }
}

impl PropertyAccess for Vertex {
    fn new() -> Self {
        Vertex { xyz: [0.0; 3] }
    }
    fn set_char(&mut self, n: &str, v: i8) -> PropertyAccessResult {
        self.set(n, f64::from(v))
    }
    fn set_uchar(&mut self, n: &str, v: u8) -> PropertyAccessResult {
        self.set(n, f64::from(v))
    }
    fn set_short(&mut self, n: &str, v: i16) -> PropertyAccessResult {
        self.set(n, f64::from(v))
    }
    fn set_ushort(&mut self, n: &str, v: u16) -> PropertyAccessResult {
        self.set(n, f64::from(v))
    }
    fn set_int(&mut self, n: &str, v: i32) -> PropertyAccessResult {
        self.set(n, f64::from(v))
    }
    fn set_uint(&mut self, n: &str, v: u32) -> PropertyAccessResult {
        self.set(n, f64::from(v))
    }
    fn set_float(&mut self, n: &str, v: f32) -> PropertyAccessResult {
        self.set(n, f64::from(v))
    }
    fn set_double(&mut self, n: &str, v: f64) -> PropertyAccessResult {
        self.set(n, v)
    }
}

/// A face: only the vertex index list is kept.
struct Face {
    indices: Vec<i64>,
}

impl Face {
    fn set<T: Copy + Into<i64>>(&mut self, name: &str, v: &[T]) -> PropertyAccessResult {
        if name == "vertex_indices" || name == "vertex_index" {
            self.indices = v.iter().map(|&x| x.into()).collect();
            PropertyAccessResult::Set
        } else {
            PropertyAccessResult::Ignored
        }
    }
}

impl PropertyAccess for Face {
    fn new() -> Self {
        Face {
            indices: Vec::new(),
        }
    }
    fn set_list_char(&mut self, n: &str, v: Vec<i8>) -> PropertyAccessResult {
        self.set(n, &v)
    }
    fn set_list_uchar(&mut self, n: &str, v: Vec<u8>) -> PropertyAccessResult {
        self.set(n, &v)
    }
    fn set_list_short(&mut self, n: &str, v: Vec<i16>) -> PropertyAccessResult {
        self.set(n, &v)
    }
    fn set_list_ushort(&mut self, n: &str, v: Vec<u16>) -> PropertyAccessResult {
        self.set(n, &v)
    }
    fn set_list_int(&mut self, n: &str, v: Vec<i32>) -> PropertyAccessResult {
        self.set(n, &v)
    }
    fn set_list_uint(&mut self, n: &str, v: Vec<u32>) -> PropertyAccessResult {
        self.set(n, &v)
    }
}

/// An element whose properties are all ignored.
struct Skip;

impl PropertyAccess for Skip {
    fn new() -> Self {
        Skip
    }
}
