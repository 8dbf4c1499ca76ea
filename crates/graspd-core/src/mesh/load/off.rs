//! OFF reader (hand-written). Accepts `OFF`, `COFF`, `NOFF`, `CNOFF`, `STOFF`, ... headers,
//! counts on the header line or the next line, `#` comments and blank lines anywhere,
//! and extra per-vertex (colour, normal, texture) and per-face (colour) values, which are
//! ignored. One vertex or face per line. Binary OFF, `4OFF` and `nOFF` are rejected.

use nalgebra::Point3;

use super::text::{self, Lines};
use crate::mesh::error::MeshError;
use crate::mesh::format::MeshFormat;
use crate::mesh::raw::RawMesh;
use crate::mesh::units::MeshLimits;

const F: MeshFormat = MeshFormat::Off;

/// A lower bound on the bytes of a vertex or face line, used to reject absurd header counts
/// before allocating. Deliberately loose (a valid vertex line takes at least 6 bytes, a face
/// line 8) so that near misses are reported precisely by the parser itself.
const MIN_VERTEX_BYTES: u64 = 2;
/// See [`MIN_VERTEX_BYTES`].
const MIN_FACE_BYTES: u64 = 2;

/// Parses OFF text (coordinates in file units).
pub(crate) fn parse(bytes: &[u8], limits: &MeshLimits) -> Result<RawMesh, MeshError> {
    let body = text::strip_bom(bytes);
    let mut lines = Lines::new(body);
    let mut content = std::iter::from_fn(|| {
        for (ln, line) in lines.by_ref() {
            let line = text::strip_comment(line);
            if text::tokens(line).next().is_some() {
                return Some((ln, line));
            }
        }
        None
    });

    // Header keyword, possibly followed by the counts.
    let Some((ln, header)) = content.next() else {
        return Err(MeshError::Empty);
    };
    let mut toks = text::tokens(header);
    let keyword = toks.next().unwrap_or(&[]);
    if !keyword.ends_with(b"OFF") {
        return Err(MeshError::parse(
            F,
            Some(ln),
            format!(
                "expected an OFF header keyword, found {:?}",
                text::show(keyword)
            ),
        ));
    }
    if keyword.contains(&b'4') || keyword.contains(&b'n') {
        return Err(MeshError::parse(
            F,
            Some(ln),
            format!(
                "{:?} (4-D or n-D vertices) is not supported; only 3-D OFF is",
                text::show(keyword)
            ),
        ));
    }
    let mut counts: Vec<&[u8]> = toks.collect();
    if counts
        .first()
        .is_some_and(|t| t.eq_ignore_ascii_case(b"BINARY"))
    {
        return Err(MeshError::parse(
            F,
            Some(ln),
            "binary OFF is not supported: convert it to ASCII OFF, PLY or STL",
        ));
    }
    let mut counts_line = ln;
    if counts.is_empty() {
        let Some((l, line)) = content.next() else {
            return Err(MeshError::parse(
                F,
                Some(ln),
                "the file ends after the header: the vertex and face counts are missing",
            ));
        };
        counts = text::tokens(line).collect();
        counts_line = l;
    }
    let count = |i: usize, what: &str| -> Result<u64, MeshError> {
        let tok = counts.get(i).ok_or_else(|| {
            MeshError::parse(
                F,
                Some(counts_line),
                format!("the {what} count is missing (expected `vertices faces edges`)"),
            )
        })?;
        text::parse_i64(tok)
            .and_then(|v| u64::try_from(v).ok())
            .ok_or_else(|| {
                MeshError::parse(
                    F,
                    Some(counts_line),
                    format!(
                        "the {what} count {:?} is not a non-negative integer",
                        text::show(tok)
                    ),
                )
            })
    };
    let nv = count(0, "vertex")?;
    let nf = count(1, "face")?;

    // Check the claims against the data before allocating anything for them.
    let remaining = lines.remaining() as u64;
    if nv.saturating_mul(MIN_VERTEX_BYTES) > remaining + 1 {
        return Err(MeshError::HeaderCountMismatch {
            format: F,
            element: "vertex".to_string(),
            claimed: nv,
            available: (remaining + 1) / MIN_VERTEX_BYTES,
        });
    }
    let after_vertices = (remaining + 1).saturating_sub(nv * MIN_VERTEX_BYTES);
    if nf.saturating_mul(MIN_FACE_BYTES) > after_vertices {
        return Err(MeshError::HeaderCountMismatch {
            format: F,
            element: "face".to_string(),
            claimed: nf,
            available: after_vertices / MIN_FACE_BYTES,
        });
    }
    if nv > limits.max_vertices as u64 {
        return Err(MeshError::TooManyVertices {
            count: nv,
            max: limits.max_vertices as u64,
        });
    }
    if nf > limits.max_triangles as u64 {
        return Err(MeshError::TooManyTriangles {
            count: nf,
            max: limits.max_triangles as u64,
        });
    }
    let nv = nv as usize;
    let nf = nf as usize;

    let mut content = std::iter::from_fn(|| {
        for (ln, line) in lines.by_ref() {
            let line = text::strip_comment(line);
            if text::tokens(line).next().is_some() {
                return Some((ln, line));
            }
        }
        None
    });

    let mut vertices = Vec::with_capacity(nv);
    for i in 0..nv {
        let Some((ln, line)) = content.next() else {
            return Err(MeshError::HeaderCountMismatch {
                format: F,
                element: "vertex".to_string(),
                claimed: nv as u64,
                available: i as u64,
            });
        };
        let mut toks = text::tokens(line);
        let xyz = text::parse_xyz(&mut toks, F, ln, i, "it")?;
        vertices.push(Point3::new(xyz[0], xyz[1], xyz[2]));
    }

    let mut triangles = Vec::with_capacity(nf);
    let mut polygon: Vec<u32> = Vec::new();
    for i in 0..nf {
        let Some((ln, line)) = content.next() else {
            return Err(MeshError::HeaderCountMismatch {
                format: F,
                element: "face".to_string(),
                claimed: nf as u64,
                available: i as u64,
            });
        };
        let mut toks = text::tokens(line);
        let n_tok = toks.next().unwrap_or(&[]);
        let n = text::parse_i64(n_tok)
            .and_then(|n| usize::try_from(n).ok())
            .ok_or_else(|| {
                MeshError::parse(
                    F,
                    Some(ln),
                    format!(
                        "face vertex count {:?} is not a non-negative integer",
                        text::show(n_tok)
                    ),
                )
            })?;
        if n < 3 {
            return Err(MeshError::parse(
                F,
                Some(ln),
                format!("face {i} has {n} vertices; a face needs at least 3"),
            ));
        }
        polygon.clear();
        for k in 0..n {
            let tok = toks.next().ok_or_else(|| {
                MeshError::parse(
                    F,
                    Some(ln),
                    format!("face {i} declares {n} vertices but lists only {k}"),
                )
            })?;
            let index = text::parse_i64(tok).ok_or_else(|| {
                MeshError::parse(
                    F,
                    Some(ln),
                    format!("face index {:?} is not an integer", text::show(tok)),
                )
            })?;
            match u32::try_from(index) {
                Ok(v) if (v as usize) < nv => polygon.push(v),
                _ => {
                    return Err(MeshError::IndexOutOfRange {
                        format: Some(F),
                        index,
                        vertex_count: nv,
                        line: Some(ln),
                        face: None,
                    })
                }
            }
        }
        for k in 1..polygon.len() - 1 {
            if triangles.len() >= limits.max_triangles {
                return Err(MeshError::TooManyTriangles {
                    count: triangles.len() as u64 + 1,
                    max: limits.max_triangles as u64,
                });
            }
            triangles.push([polygon[0], polygon[k], polygon[k + 1]]);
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
