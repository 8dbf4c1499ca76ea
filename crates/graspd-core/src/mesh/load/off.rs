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

/// The content lines of an OFF file: numbered, without `#` comments, blank lines skipped.
struct Content<'a> {
    lines: Lines<'a>,
}

impl<'a> Content<'a> {
    /// The next line with a token, with its 1-based number.
    fn next(&mut self) -> Option<(usize, &'a [u8])> {
        for (ln, line) in self.lines.by_ref() {
            let line = text::strip_comment(line);
            if text::tokens(line).next().is_some() {
                return Some((ln, line));
            }
        }
        None
    }

    /// The bytes not yet read.
    fn remaining(&self) -> usize {
        self.lines.remaining()
    }
}

/// Parses OFF text (coordinates in file units): the header, the counts checked against the
/// data and the limits, the vertices, then the faces (fan-triangulated).
pub(crate) fn parse(bytes: &[u8], limits: &MeshLimits) -> Result<RawMesh, MeshError> {
    let mut content = Content {
        lines: Lines::new(text::strip_bom(bytes)),
    };
    let (nv, nf) = header(&mut content)?;
    let (nv, nf) = check_counts(nv, nf, content.remaining() as u64, limits)?;
    let vertices = vertices(&mut content, nv)?;
    let triangles = faces(&mut content, nf, nv, limits)?;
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

/// Phase 1: the header keyword (ending in `OFF`; 4-D, n-D and binary OFF are refused) and
/// the vertex and face counts that follow it, on its line or the next content line.
fn header(content: &mut Content) -> Result<(u64, u64), MeshError> {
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
    Ok((count(0, "vertex")?, count(1, "face")?))
}

/// Phase 2: checks the claimed counts against the `remaining` bytes of data (at least
/// [`MIN_VERTEX_BYTES`] / [`MIN_FACE_BYTES`] per line) and the limits, before anything is
/// allocated for them.
fn check_counts(
    nv: u64,
    nf: u64,
    remaining: u64,
    limits: &MeshLimits,
) -> Result<(usize, usize), MeshError> {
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
    Ok((nv as usize, nf as usize))
}

/// Phase 3: `nv` vertex lines, `x y z` first (extra values ignored).
fn vertices(content: &mut Content, nv: usize) -> Result<Vec<Point3<f64>>, MeshError> {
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
    Ok(vertices)
}

/// Phase 4: `nf` face lines (`n i_1 ... i_n`, extra values ignored) over `nv` vertices, each
/// polygon fanned into triangles from its first vertex, at most `limits.max_triangles`.
fn faces(
    content: &mut Content,
    nf: usize,
    nv: usize,
    limits: &MeshLimits,
) -> Result<Vec<[u32; 3]>, MeshError> {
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
        face(line, ln, i, nv, &mut polygon)?;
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
    Ok(triangles)
}

/// Reads face `i` from `line` (number `ln`) into `polygon`: its vertex count (at least 3)
/// and that many indices, each below `nv`.
fn face(
    line: &[u8],
    ln: usize,
    i: usize,
    nv: usize,
    polygon: &mut Vec<u32>,
) -> Result<(), MeshError> {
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
    Ok(())
}
