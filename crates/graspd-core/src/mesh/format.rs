//! Mesh file formats and detection of the format from the content of the data.

use std::fmt;
use std::str::FromStr;

use super::error::MeshError;
use super::load::text;

/// A supported mesh file format; its [`name`](MeshFormat::name) is the one spelling of it
/// that every front end uses (CLI `--format`, REST `?format=`, gRPC `format`, stored records).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "lowercase")]
pub enum MeshFormat {
    /// Wavefront OBJ (text).
    Obj,
    /// STL, ASCII or binary.
    Stl,
    /// Stanford PLY, ASCII or binary (little or big endian).
    Ply,
    /// Object File Format (OFF, COFF, NOFF, ...; text).
    Off,
}

impl MeshFormat {
    /// Every format, in the order the names are listed in messages.
    pub const ALL: [MeshFormat; 4] = [
        MeshFormat::Obj,
        MeshFormat::Stl,
        MeshFormat::Ply,
        MeshFormat::Off,
    ];

    /// The name a request may give to detect the format from the content instead.
    pub const AUTO: &'static str = "auto";

    /// The lowercase name accepted by [`FromStr`] and used as a file extension.
    pub fn name(self) -> &'static str {
        self.extension()
    }

    /// A format name, or `""` / [`AUTO`](Self::AUTO) (`None`: detect from the content).
    ///
    /// # Errors
    /// [`MeshError::InvalidFormatName`] for any other name.
    pub fn parse_or_auto(s: &str) -> Result<Option<MeshFormat>, MeshError> {
        let t = s.trim();
        if t.is_empty() || t.eq_ignore_ascii_case(Self::AUTO) {
            Ok(None)
        } else {
            t.parse().map(Some)
        }
    }

    /// The lowercase name accepted by [`FromStr`] and used as a file extension.
    pub fn extension(self) -> &'static str {
        match self {
            MeshFormat::Obj => "obj",
            MeshFormat::Stl => "stl",
            MeshFormat::Ply => "ply",
            MeshFormat::Off => "off",
        }
    }

    /// Detects the format of `bytes`.
    ///
    /// The content decides first: the PLY magic line, an OFF header keyword, the binary-STL
    /// size rule (`84 + 50 * count == len`, so a binary STL whose header starts with `solid` is
    /// still binary), `solid` followed by `facet`/`endsolid`, OBJ `v`/`f` lines. The extension
    /// (`"obj"`, `".stl"`, ...; case-insensitive) only breaks ties where the content is not
    /// conclusive (e.g. a damaged binary STL, or an OBJ with only comments and groups).
    ///
    /// # Errors
    /// [`MeshError::Empty`] for empty or whitespace-only data, [`MeshError::UnknownFormat`] for
    /// data that is not a mesh in any supported format.
    pub fn detect(bytes: &[u8], extension_hint: Option<&str>) -> Result<MeshFormat, MeshError> {
        let body = text::strip_bom(bytes);
        if body.iter().all(u8::is_ascii_whitespace) {
            return Err(MeshError::Empty);
        }
        if body.starts_with(b"ply") && matches!(body.get(3), Some(b'\n' | b'\r')) {
            return Ok(MeshFormat::Ply);
        }
        if binary_stl_size_matches(bytes) {
            return Ok(MeshFormat::Stl);
        }
        let hint = extension_hint.and_then(|h| h.parse::<MeshFormat>().ok());
        if looks_textual(body) {
            let first = text::first_token(body);
            if first.is_some_and(is_off_keyword) {
                return Ok(MeshFormat::Off);
            }
            if first.is_some_and(|t| t.eq_ignore_ascii_case(b"solid"))
                && (contains(body, b"facet") || contains(body, b"endsolid"))
            {
                return Ok(MeshFormat::Stl);
            }
            if has_obj_geometry(body) {
                return Ok(MeshFormat::Obj);
            }
            match hint {
                Some(MeshFormat::Obj) if only_obj_statements(body) => return Ok(MeshFormat::Obj),
                // ASCII STL without facets, or a binary STL cut off inside its (text) header.
                Some(MeshFormat::Stl)
                    if first.is_some_and(|t| t.eq_ignore_ascii_case(b"solid"))
                        || bytes.len() < 84 + 50 =>
                {
                    return Ok(MeshFormat::Stl)
                }
                _ => {}
            }
            Err(MeshError::UnknownFormat {
                detail: "text without an OBJ, STL, PLY or OFF signature".to_string(),
            })
        } else {
            if plausible_binary_stl(bytes) || hint == Some(MeshFormat::Stl) {
                return Ok(MeshFormat::Stl);
            }
            Err(MeshError::UnknownFormat {
                detail: format!(
                    "{} bytes of binary data that are neither binary STL nor PLY",
                    bytes.len()
                ),
            })
        }
    }
}

impl fmt::Display for MeshFormat {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            MeshFormat::Obj => "OBJ",
            MeshFormat::Stl => "STL",
            MeshFormat::Ply => "PLY",
            MeshFormat::Off => "OFF",
        })
    }
}

impl FromStr for MeshFormat {
    type Err = MeshError;

    /// Parses obj|stl|ply|off, case-insensitive, with an optional leading dot.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let t = s.trim();
        let t = t.strip_prefix('.').unwrap_or(t);
        match t.to_ascii_lowercase().as_str() {
            "obj" => Ok(MeshFormat::Obj),
            "stl" => Ok(MeshFormat::Stl),
            "ply" => Ok(MeshFormat::Ply),
            "off" => Ok(MeshFormat::Off),
            _ => Err(MeshError::InvalidFormatName {
                name: s.to_string(),
            }),
        }
    }
}

/// Binary STL: 80-byte header, u32 count, 50 bytes per facet, nothing else.
fn binary_stl_size_matches(bytes: &[u8]) -> bool {
    match binary_stl_count(bytes) {
        Some(count) => 84 + 50 * u64::from(count) == bytes.len() as u64,
        None => false,
    }
}

/// The facet count of a binary STL header, if the data is long enough to have one.
pub(crate) fn binary_stl_count(bytes: &[u8]) -> Option<u32> {
    let c = bytes.get(80..84)?;
    Some(u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
}

/// Whether the first facets' vertex coordinates look like real f32 coordinates (finite, zero
/// or of magnitude 1e-30..1e15): true for a damaged binary STL, almost never for random bytes.
fn plausible_binary_stl(bytes: &[u8]) -> bool {
    let Some(count) = binary_stl_count(bytes) else {
        return false;
    };
    let available = (bytes.len().saturating_sub(84)) / 50;
    let check = (count as usize).min(available).min(4);
    if check == 0 {
        return false;
    }
    (0..check).all(|i| {
        let start = 84 + 50 * i + 12;
        bytes.get(start..start + 36).is_some_and(|facet| {
            facet.chunks_exact(4).all(|c| {
                let x = f32::from_le_bytes([c[0], c[1], c[2], c[3]]).abs();
                x == 0.0 || (1e-30..1e15).contains(&x)
            })
        })
    })
}

/// No NUL and almost no control characters in the first 8 KiB.
fn looks_textual(bytes: &[u8]) -> bool {
    let sample = &bytes[..bytes.len().min(8192)];
    if sample.contains(&0) {
        return false;
    }
    let control = sample
        .iter()
        .filter(|&&b| b < 0x20 && !matches!(b, b'\t' | b'\n' | b'\r' | 0x0c))
        .count();
    control * 100 <= sample.len()
}

/// OFF, COFF, NOFF, CNOFF, STOFF, 4OFF, nOFF, ... (an optional prefix of S T C N 4 n letters).
fn is_off_keyword(token: &[u8]) -> bool {
    token.len() >= 3
        && token.ends_with(b"OFF")
        && token[..token.len() - 3]
            .iter()
            .all(|b| matches!(b, b'S' | b'T' | b'C' | b'N' | b'4' | b'n'))
}

fn contains(haystack: &[u8], needle: &[u8]) -> bool {
    haystack.windows(needle.len()).any(|w| w == needle)
}

/// A `v x y z` line with three numbers or an `f a b c` line with three integer references.
fn has_obj_geometry(body: &[u8]) -> bool {
    text::Lines::new(body).any(|(_, line)| {
        let mut toks = text::tokens(text::strip_comment(line));
        match toks.next() {
            Some(b"v") => {
                toks.take(3)
                    .filter(|t| text::parse_f64(t).is_some())
                    .count()
                    == 3
            }
            Some(b"f") => {
                toks.take(3)
                    .filter(|t| {
                        let head = t.split(|&b| b == b'/').next().unwrap_or(&[]);
                        text::parse_i64(head).is_some()
                    })
                    .count()
                    == 3
            }
            _ => false,
        }
    })
}

/// Every statement is a known OBJ keyword (used only with an `obj` extension hint).
fn only_obj_statements(body: &[u8]) -> bool {
    const KEYWORDS: &[&[u8]] = &[
        b"v", b"vt", b"vn", b"vp", b"f", b"fo", b"l", b"p", b"o", b"g", b"s", b"usemtl", b"mtllib",
        b"cstype", b"deg", b"curv", b"curv2", b"surf", b"parm", b"end", b"mg", b"lod",
    ];
    text::Lines::new(body).all(
        |(_, line)| match text::tokens(text::strip_comment(line)).next() {
            None => true,
            Some(t) => KEYWORDS.contains(&t),
        },
    )
}
