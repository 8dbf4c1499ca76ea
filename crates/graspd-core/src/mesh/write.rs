//! Writers for [`RawMesh`] in every supported format (coordinates written as given, usually
//! metres). Text formats use Rust's shortest round-trip float formatting, so reading a file
//! back gives bit-identical f64 coordinates; binary STL stores f32, as the format requires.
//! Out-of-range indices give an `InvalidInput` I/O error instead of a panic.

use std::io::{self, Write};

use nalgebra::{Point3, Vector3};

use super::format::MeshFormat;
use super::raw::RawMesh;

fn invalid(msg: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, msg)
}

/// The three corners of every triangle, or an error naming the first bad index.
fn corners(raw: &RawMesh) -> impl Iterator<Item = io::Result<[Point3<f64>; 3]>> + '_ {
    raw.triangles.iter().enumerate().map(|(f, t)| {
        let get = |i: u32| {
            raw.vertices.get(i as usize).copied().ok_or_else(|| {
                invalid(format!(
                    "triangle {f} uses vertex {i} but there are only {} vertices",
                    raw.vertices.len()
                ))
            })
        };
        Ok([get(t[0])?, get(t[1])?, get(t[2])?])
    })
}

fn check_indices(raw: &RawMesh) -> io::Result<()> {
    corners(raw).try_for_each(|c| c.map(|_| ()))
}

fn unit_normal(c: &[Point3<f64>; 3]) -> Vector3<f64> {
    (c[1] - c[0])
        .cross(&(c[2] - c[0]))
        .try_normalize(0.0)
        .unwrap_or_else(Vector3::zeros)
}

/// Writes Wavefront OBJ (`v x y z` lines, then 1-based `f a b c` lines).
///
/// # Errors
/// Any error of `w`, or `InvalidInput` if a triangle uses a vertex that does not exist.
pub fn write_obj(raw: &RawMesh, mut w: impl Write) -> io::Result<()> {
    check_indices(raw)?;
    writeln!(w, "# written by graspd")?;
    for p in &raw.vertices {
        writeln!(w, "v {} {} {}", p.x, p.y, p.z)?;
    }
    for t in &raw.triangles {
        writeln!(
            w,
            "f {} {} {}",
            t[0] as u64 + 1,
            t[1] as u64 + 1,
            t[2] as u64 + 1
        )?;
    }
    w.flush()
}

/// Writes binary STL (80-byte header that does not start with `solid`, f32 coordinates,
/// facet normals from the vertex order).
///
/// # Errors
/// Any error of `w`, or `InvalidInput` if a triangle uses a vertex that does not exist or there
/// are 2^32 triangles or more.
pub fn write_stl_binary(raw: &RawMesh, mut w: impl Write) -> io::Result<()> {
    let count = u32::try_from(raw.triangles.len())
        .map_err(|_| invalid("binary STL holds at most 2^32 - 1 triangles".to_string()))?;
    check_indices(raw)?;
    let mut header = [b' '; 80];
    let text = b"binary STL written by graspd";
    header[..text.len()].copy_from_slice(text);
    w.write_all(&header)?;
    w.write_all(&count.to_le_bytes())?;
    let mut facet = [0u8; 50];
    for c in corners(raw) {
        let c = c?;
        let n = unit_normal(&c);
        let values = [n, c[0].coords, c[1].coords, c[2].coords];
        for (k, v) in values.iter().enumerate() {
            for j in 0..3 {
                let o = 12 * k + 4 * j;
                facet[o..o + 4].copy_from_slice(&(v[j] as f32).to_le_bytes());
            }
        }
        w.write_all(&facet)?;
    }
    w.flush()
}

/// Writes ASCII STL (`solid graspd` ... `endsolid graspd`).
///
/// # Errors
/// Any error of `w`, or `InvalidInput` if a triangle uses a vertex that does not exist.
pub fn write_stl_ascii(raw: &RawMesh, mut w: impl Write) -> io::Result<()> {
    check_indices(raw)?;
    writeln!(w, "solid graspd")?;
    for c in corners(raw) {
        let c = c?;
        let n = unit_normal(&c);
        writeln!(w, "  facet normal {} {} {}", n.x, n.y, n.z)?;
        writeln!(w, "    outer loop")?;
        for p in &c {
            writeln!(w, "      vertex {} {} {}", p.x, p.y, p.z)?;
        }
        writeln!(w, "    endloop")?;
        writeln!(w, "  endfacet")?;
    }
    writeln!(w, "endsolid graspd")?;
    w.flush()
}

fn ply_header(raw: &RawMesh, encoding: &str, mut w: impl Write) -> io::Result<()> {
    if raw.triangles.iter().flatten().any(|&i| i > i32::MAX as u32) {
        return Err(invalid("PLY int indices must be below 2^31".to_string()));
    }
    check_indices(raw)?;
    write!(
        w,
        "ply\nformat {encoding} 1.0\ncomment written by graspd\n\
         element vertex {}\nproperty double x\nproperty double y\nproperty double z\n\
         element face {}\nproperty list uchar int vertex_indices\nend_header\n",
        raw.vertices.len(),
        raw.triangles.len()
    )
}

/// Writes ASCII PLY (double x, y, z; `uchar int vertex_indices` lists).
///
/// # Errors
/// Any error of `w`, or `InvalidInput` if a triangle uses a vertex that does not exist or an
/// index is 2^31 or more.
pub fn write_ply_ascii(raw: &RawMesh, mut w: impl Write) -> io::Result<()> {
    ply_header(raw, "ascii", &mut w)?;
    for p in &raw.vertices {
        writeln!(w, "{} {} {}", p.x, p.y, p.z)?;
    }
    for t in &raw.triangles {
        writeln!(w, "3 {} {} {}", t[0], t[1], t[2])?;
    }
    w.flush()
}

/// Writes binary little-endian PLY (double x, y, z; `uchar int vertex_indices` lists).
///
/// # Errors
/// Any error of `w`, or `InvalidInput` if a triangle uses a vertex that does not exist or an
/// index is 2^31 or more.
pub fn write_ply_binary(raw: &RawMesh, mut w: impl Write) -> io::Result<()> {
    ply_header(raw, "binary_little_endian", &mut w)?;
    for p in &raw.vertices {
        for c in [p.x, p.y, p.z] {
            w.write_all(&c.to_le_bytes())?;
        }
    }
    for t in &raw.triangles {
        w.write_all(&[3u8])?;
        for &i in t {
            w.write_all(&(i as i32).to_le_bytes())?;
        }
    }
    w.flush()
}

/// Writes OFF (`OFF`, counts, vertices, `3 a b c` faces).
///
/// # Errors
/// Any error of `w`, or `InvalidInput` if a triangle uses a vertex that does not exist.
pub fn write_off(raw: &RawMesh, mut w: impl Write) -> io::Result<()> {
    check_indices(raw)?;
    writeln!(w, "OFF")?;
    writeln!(w, "# written by graspd")?;
    writeln!(w, "{} {} 0", raw.vertices.len(), raw.triangles.len())?;
    for p in &raw.vertices {
        writeln!(w, "{} {} {}", p.x, p.y, p.z)?;
    }
    for t in &raw.triangles {
        writeln!(w, "3 {} {} {}", t[0], t[1], t[2])?;
    }
    w.flush()
}

/// Writes `raw` in `format`; `binary` selects binary STL / binary little-endian PLY and is
/// ignored for OBJ and OFF (text only).
///
/// # Errors
/// As the writer for that format.
pub fn write_mesh(
    raw: &RawMesh,
    format: MeshFormat,
    binary: bool,
    w: impl Write,
) -> io::Result<()> {
    match (format, binary) {
        (MeshFormat::Obj, _) => write_obj(raw, w),
        (MeshFormat::Off, _) => write_off(raw, w),
        (MeshFormat::Stl, true) => write_stl_binary(raw, w),
        (MeshFormat::Stl, false) => write_stl_ascii(raw, w),
        (MeshFormat::Ply, true) => write_ply_binary(raw, w),
        (MeshFormat::Ply, false) => write_ply_ascii(raw, w),
    }
}
