//! Wavefront OBJ reader (hand-written: exact line numbers in errors, negative indices,
//! per-vertex colours, and no attempt to open `mtllib` files).
//!
//! Read: `v x y z [w | r g b]` (extra numbers ignored) and `f`/`fo` with `a`, `a/b`, `a//c`,
//! `a/b/c` references, positive (1-based) or negative (relative); polygons are
//! fan-triangulated. Ignored: `vn`, `vt`, `vp`, `o`, `g`, `s`, `usemtl`, `mtllib`, `l`, `p`,
//! free-form statements and anything unknown. Line continuations (`\`) are not supported.

use nalgebra::Point3;

use super::text::{self, Lines};
use crate::mesh::error::MeshError;
use crate::mesh::format::MeshFormat;
use crate::mesh::raw::RawMesh;
use crate::mesh::units::MeshLimits;

const F: MeshFormat = MeshFormat::Obj;

/// Parses OBJ text (coordinates in file units).
pub(crate) fn parse(bytes: &[u8], limits: &MeshLimits) -> Result<RawMesh, MeshError> {
    let body = text::strip_bom(bytes);
    let mut vertices: Vec<Point3<f64>> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    let mut polygon: Vec<u32> = Vec::new();
    // Largest positive reference seen and its line: checked at the end (forward references).
    let mut max_positive: Option<(i64, usize)> = None;

    for (ln, line) in Lines::new(body) {
        let mut toks = text::tokens(text::strip_comment(line));
        match toks.next() {
            Some(b"v") => {
                let xyz = text::parse_xyz(&mut toks, F, ln, vertices.len(), "`v`")?;
                if vertices.len() >= limits.max_vertices {
                    return Err(MeshError::TooManyVertices {
                        count: vertices.len() as u64 + 1,
                        max: limits.max_vertices as u64,
                    });
                }
                vertices.push(Point3::new(xyz[0], xyz[1], xyz[2]));
            }
            Some(b"f") | Some(b"fo") => {
                polygon.clear();
                for tok in toks {
                    let head = tok.split(|&b| b == b'/').next().unwrap_or(&[]);
                    let index = text::parse_i64(head).ok_or_else(|| {
                        MeshError::parse(
                            F,
                            Some(ln),
                            format!("face reference {:?} is not an integer", text::show(tok)),
                        )
                    })?;
                    polygon.push(resolve(index, vertices.len(), ln, &mut max_positive)?);
                }
                if polygon.len() < 3 {
                    return Err(MeshError::parse(
                        F,
                        Some(ln),
                        format!(
                            "face has {} vertices; a face needs at least 3",
                            polygon.len()
                        ),
                    ));
                }
                for i in 1..polygon.len() - 1 {
                    if triangles.len() >= limits.max_triangles {
                        return Err(MeshError::TooManyTriangles {
                            count: triangles.len() as u64 + 1,
                            max: limits.max_triangles as u64,
                        });
                    }
                    triangles.push([polygon[0], polygon[i], polygon[i + 1]]);
                }
            }
            _ => {}
        }
    }

    if let Some((index, line)) = max_positive {
        if index as u64 > vertices.len() as u64 {
            return Err(MeshError::IndexOutOfRange {
                format: Some(F),
                index,
                vertex_count: vertices.len(),
                line: Some(line),
                face: None,
            });
        }
    }
    if triangles.is_empty() {
        return Err(MeshError::NoTriangles {
            format: Some(F),
            vertices: vertices.len(),
        });
    }
    Ok(RawMesh {
        vertices,
        triangles,
    })
}

/// Turns an OBJ reference (1-based, or negative = relative to the vertices so far) into a
/// 0-based index. Positive references are range-checked at the end of the file.
fn resolve(
    index: i64,
    defined: usize,
    line: usize,
    max_positive: &mut Option<(i64, usize)>,
) -> Result<u32, MeshError> {
    let out_of_range = || MeshError::IndexOutOfRange {
        format: Some(F),
        index,
        vertex_count: defined,
        line: Some(line),
        face: None,
    };
    if index == 0 {
        return Err(MeshError::parse(
            F,
            Some(line),
            "face index 0 is invalid (OBJ indices start at 1; negative ones count back from the last vertex)",
        ));
    }
    if index > 0 {
        let zero_based = u32::try_from(index - 1).map_err(|_| out_of_range())?;
        if max_positive.is_none_or(|(m, _)| index > m) {
            *max_positive = Some((index, line));
        }
        Ok(zero_based)
    } else {
        let absolute = defined as i64 + index;
        if absolute < 0 {
            return Err(out_of_range());
        }
        u32::try_from(absolute).map_err(|_| out_of_range())
    }
}
