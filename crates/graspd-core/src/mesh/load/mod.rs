//! Loading mesh files into a [`RawMesh`] in metres.

use std::path::Path;

use super::error::MeshError;
use super::format::MeshFormat;
use super::raw::RawMesh;
use super::units::{MeshLimits, Units};

mod obj;
mod off;
mod ply;
mod stl;
pub(crate) mod text;

/// How to read a mesh file.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LoadOptions {
    /// The format, or `None` (the default) to detect it from the content
    /// (see [`MeshFormat::detect`]).
    pub format: Option<MeshFormat>,
    /// Unit of the coordinates in the file (default metres); converted to metres at load.
    pub units: Units,
    /// Resource caps (default [`MeshLimits::default`]).
    pub limits: MeshLimits,
    /// A name for the mesh, e.g. the original file name. Its extension (if any) is used as
    /// the format tie-breaker by [`load_bytes`], and [`Mesh`](super::Mesh) keeps it.
    pub name: Option<String>,
}

/// Reads a mesh from bytes and converts it to metres.
///
/// The size cap is checked before anything is parsed; the format is detected from the
/// content unless `opts.format` is set (the extension of `opts.name` breaks ties); parsing
/// stops as soon as the triangle or vertex cap is exceeded. The result is unprocessed: no
/// welding or orientation fix (see [`Mesh::from_raw`](super::Mesh::from_raw)).
///
/// # Errors
/// A [`MeshError`] saying what is wrong and where.
pub fn load_bytes(bytes: &[u8], opts: &LoadOptions) -> Result<RawMesh, MeshError> {
    let hint = opts.name.as_deref().and_then(extension_of);
    load_with_hint(bytes, opts, hint.as_deref())
}

/// Reads a mesh file and converts it to metres; like [`load_bytes`], with the file's
/// extension as the format tie-breaker. The size cap is checked before the file is read.
///
/// # Errors
/// [`MeshError::Io`] if the file cannot be read, otherwise as [`load_bytes`].
pub fn load_path(path: impl AsRef<Path>, opts: &LoadOptions) -> Result<RawMesh, MeshError> {
    let path = path.as_ref();
    let bytes = read_capped(path, &opts.limits)?;
    let hint = path
        .to_str()
        .and_then(extension_of)
        .or_else(|| opts.name.as_deref().and_then(extension_of));
    load_with_hint(&bytes, opts, hint.as_deref())
}

/// Reads a whole file, refusing files over the size cap before reading them.
pub(crate) fn read_capped(path: &Path, limits: &MeshLimits) -> Result<Vec<u8>, MeshError> {
    let io = |source| MeshError::Io {
        path: path.to_path_buf(),
        source,
    };
    let len = std::fs::metadata(path).map_err(io)?.len();
    if len > limits.max_bytes as u64 {
        return Err(MeshError::TooLarge {
            bytes: len,
            max: limits.max_bytes as u64,
        });
    }
    std::fs::read(path).map_err(io)
}

fn extension_of(name: &str) -> Option<String> {
    Path::new(name)
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
}

fn load_with_hint(
    bytes: &[u8],
    opts: &LoadOptions,
    hint: Option<&str>,
) -> Result<RawMesh, MeshError> {
    if bytes.len() > opts.limits.max_bytes {
        return Err(MeshError::TooLarge {
            bytes: bytes.len() as u64,
            max: opts.limits.max_bytes as u64,
        });
    }
    if text::strip_bom(bytes).iter().all(u8::is_ascii_whitespace) {
        return Err(MeshError::Empty);
    }
    let format = match opts.format {
        Some(f) => f,
        None => MeshFormat::detect(bytes, hint)?,
    };
    let mut raw = match format {
        MeshFormat::Obj => obj::parse(bytes, &opts.limits)?,
        MeshFormat::Stl => stl::parse(bytes, &opts.limits)?,
        MeshFormat::Ply => ply::parse(bytes, &opts.limits)?,
        MeshFormat::Off => off::parse(bytes, &opts.limits)?,
    };
    let factor = opts.units.to_metres_factor();
    for (i, p) in raw.vertices.iter_mut().enumerate() {
        if factor != 1.0 {
            p.coords *= factor;
        }
        if !p.coords.iter().all(|c| c.is_finite()) {
            return Err(MeshError::NonFinite {
                format: Some(format),
                vertex: i,
                line: None,
            });
        }
    }
    tracing::debug!(
        %format,
        vertices = raw.vertices.len(),
        triangles = raw.triangles.len(),
        "mesh loaded"
    );
    Ok(raw)
}
