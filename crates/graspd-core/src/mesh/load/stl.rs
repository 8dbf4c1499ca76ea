//! STL reader, binary and ASCII (hand-written: exact size checks and line numbers).
//!
//! Binary is chosen when `84 + 50 * count == len` (whatever the 80-byte header says, so a
//! binary file whose header starts with `solid` is read correctly), or when the data is not
//! text. Both give a triangle soup (three new vertices per facet); welding happens in repair.
//! Facet normals in the file are ignored: orientation comes from the vertex order.

use nalgebra::Point3;

use super::text::{self, Lines};
use crate::mesh::error::MeshError;
use crate::mesh::format::{self, MeshFormat};
use crate::mesh::raw::RawMesh;
use crate::mesh::units::MeshLimits;

const F: MeshFormat = MeshFormat::Stl;

/// Parses binary or ASCII STL (coordinates in file units).
pub(crate) fn parse(bytes: &[u8], limits: &MeshLimits) -> Result<RawMesh, MeshError> {
    let exact_binary = format::binary_stl_count(bytes)
        .is_some_and(|c| 84 + 50 * u64::from(c) == bytes.len() as u64);
    let body = text::strip_bom(bytes);
    let ascii = !exact_binary
        && text::first_token(body).is_some_and(|t| t.eq_ignore_ascii_case(b"solid"))
        && !body[..body.len().min(8192)].contains(&0);
    if ascii {
        parse_ascii(body, limits)
    } else {
        parse_binary(bytes, limits)
    }
}

fn parse_binary(bytes: &[u8], limits: &MeshLimits) -> Result<RawMesh, MeshError> {
    let len = bytes.len() as u64;
    let Some(count) = format::binary_stl_count(bytes) else {
        return Err(MeshError::Truncated {
            format: F,
            expected: 84,
            got: len,
        });
    };
    let expected = 84 + 50 * u64::from(count);
    if len < expected {
        let whole = (len - 84) / 50;
        if (len - 84) % 50 != 0 {
            return Err(MeshError::Truncated {
                format: F,
                expected,
                got: len,
            });
        }
        return Err(MeshError::HeaderCountMismatch {
            format: F,
            element: "triangle".to_string(),
            claimed: u64::from(count),
            available: whole,
        });
    }
    if len > expected {
        tracing::warn!(
            trailing = len - expected,
            "binary STL has bytes after the last facet; ignored"
        );
    }
    if count == 0 {
        return Err(MeshError::NoTriangles {
            format: Some(F),
            vertices: 0,
        });
    }
    let count = count as usize;
    if count > limits.max_triangles {
        return Err(MeshError::TooManyTriangles {
            count: count as u64,
            max: limits.max_triangles as u64,
        });
    }
    if count.saturating_mul(3) > limits.max_vertices {
        return Err(MeshError::TooManyVertices {
            count: count as u64 * 3,
            max: limits.max_vertices as u64,
        });
    }
    // `count` is now bounded by the data length, so these allocations are too.
    let mut vertices = Vec::with_capacity(count * 3);
    let mut triangles = Vec::with_capacity(count);
    for (i, facet) in bytes[84..expected as usize].chunks_exact(50).enumerate() {
        for k in 0..3 {
            let o = 12 + 12 * k;
            let c = |j: usize| {
                let b = &facet[o + 4 * j..o + 4 * j + 4];
                f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            };
            let p = Point3::new(c(0), c(1), c(2));
            if !p.coords.iter().all(|v| v.is_finite()) {
                return Err(MeshError::NonFinite {
                    format: Some(F),
                    vertex: 3 * i + k,
                    line: None,
                });
            }
            vertices.push(p);
        }
        let b = (3 * i) as u32;
        triangles.push([b, b + 1, b + 2]);
    }
    Ok(RawMesh {
        vertices,
        triangles,
    })
}

fn parse_ascii(body: &[u8], limits: &MeshLimits) -> Result<RawMesh, MeshError> {
    let mut vertices: Vec<Point3<f64>> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    let mut polygon: Vec<Point3<f64>> = Vec::new();
    let mut in_facet: Option<usize> = None;
    let mut last_line = 0;
    for (ln, line) in Lines::new(body) {
        last_line = ln;
        let mut toks = text::tokens(line);
        let Some(keyword) = toks.next() else { continue };
        match keyword.to_ascii_lowercase().as_slice() {
            b"solid" | b"endsolid" | b"outer" | b"endloop" => {}
            b"facet" => {
                if in_facet.is_some() {
                    return Err(MeshError::parse(
                        F,
                        Some(ln),
                        "`facet` inside a facet (missing `endfacet`)",
                    ));
                }
                in_facet = Some(ln);
                polygon.clear();
            }
            b"vertex" => {
                let xyz =
                    text::parse_xyz(&mut toks, F, ln, vertices.len() + polygon.len(), "`vertex`")?;
                if polygon.len() >= 1024 {
                    return Err(MeshError::parse(
                        F,
                        Some(ln),
                        "facet has more than 1024 vertices (missing `endfacet`?)",
                    ));
                }
                polygon.push(Point3::new(xyz[0], xyz[1], xyz[2]));
            }
            b"endfacet" => {
                if polygon.len() < 3 {
                    return Err(MeshError::parse(
                        F,
                        Some(ln),
                        format!(
                            "facet has {} vertices; a facet needs at least 3",
                            polygon.len()
                        ),
                    ));
                }
                let n_tri = polygon.len() - 2;
                if triangles.len() + n_tri > limits.max_triangles {
                    return Err(MeshError::TooManyTriangles {
                        count: (triangles.len() + n_tri) as u64,
                        max: limits.max_triangles as u64,
                    });
                }
                if vertices.len() + polygon.len() > limits.max_vertices {
                    return Err(MeshError::TooManyVertices {
                        count: (vertices.len() + polygon.len()) as u64,
                        max: limits.max_vertices as u64,
                    });
                }
                let base = vertices.len() as u32;
                vertices.extend_from_slice(&polygon);
                for i in 1..polygon.len() as u32 - 1 {
                    triangles.push([base, base + i, base + i + 1]);
                }
                polygon.clear();
                in_facet = None;
            }
            other => {
                return Err(MeshError::parse(
                    F,
                    Some(ln),
                    format!(
                        "unexpected {:?} in ASCII STL (expected solid, facet, outer loop, vertex, endloop, endfacet or endsolid)",
                        text::show(other)
                    ),
                ));
            }
        }
    }
    if let Some(start) = in_facet {
        return Err(MeshError::parse(
            F,
            Some(last_line),
            format!("the file ends inside the facet started on line {start} (missing `endfacet`): it is probably truncated"),
        ));
    }
    if triangles.is_empty() {
        return Err(MeshError::NoTriangles {
            format: Some(F),
            vertices: 0,
        });
    }
    Ok(RawMesh {
        vertices,
        triangles,
    })
}
