//! The GLB container (glTF 2.0 binary, spec §4.4) and the binary buffer builder.

use std::io;

use serde_json::{json, Value};

/// `"glTF"` as a little-endian u32.
pub(crate) const MAGIC: u32 = 0x4654_6C67;
/// Chunk type of the JSON chunk (`"JSON"`).
pub(crate) const CHUNK_JSON: u32 = 0x4E4F_534A;
/// Chunk type of the binary chunk (`"BIN\0"`).
pub(crate) const CHUNK_BIN: u32 = 0x004E_4942;

/// `bufferView.target` for vertex attributes.
const ARRAY_BUFFER: u32 = 34962;
/// `bufferView.target` for indices.
const ELEMENT_ARRAY_BUFFER: u32 = 34963;
/// `accessor.componentType` for f32.
const FLOAT: u32 = 5126;
/// `accessor.componentType` for u32.
const UNSIGNED_INT: u32 = 5125;

/// Accumulates the BIN chunk and the `bufferViews` / `accessors` that describe it. Every
/// accessor gets its own tightly packed buffer view starting on a 4-byte boundary.
#[derive(Default)]
pub(crate) struct BinBuilder {
    pub(crate) bin: Vec<u8>,
    pub(crate) views: Vec<Value>,
    pub(crate) accessors: Vec<Value>,
}

impl BinBuilder {
    fn view(&mut self, bytes: &[u8], target: u32) -> usize {
        debug_assert_eq!(self.bin.len() % 4, 0);
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        self.views.push(json!({
            "buffer": 0,
            "byteOffset": offset,
            "byteLength": bytes.len(),
            "target": target,
        }));
        self.views.len() - 1
    }

    /// Adds a `VEC3` f32 vertex attribute; with `bounds` the accessor carries the exact
    /// component-wise `min`/`max` (required for `POSITION`). `data` must be non-empty and
    /// finite. Returns the accessor index.
    pub(crate) fn vec3(&mut self, data: &[[f32; 3]], bounds: bool) -> usize {
        debug_assert!(!data.is_empty());
        let bytes: Vec<u8> = data
            .iter()
            .flatten()
            .flat_map(|c| c.to_le_bytes())
            .collect();
        let view = self.view(&bytes, ARRAY_BUFFER);
        let mut acc = json!({
            "bufferView": view,
            "componentType": FLOAT,
            "count": data.len(),
            "type": "VEC3",
        });
        if bounds {
            let mut lo = [f32::INFINITY; 3];
            let mut hi = [f32::NEG_INFINITY; 3];
            for v in data {
                for k in 0..3 {
                    lo[k] = lo[k].min(v[k]);
                    hi[k] = hi[k].max(v[k]);
                }
            }
            // f32 -> f64 is exact, so the JSON numbers read back as the very same f32s.
            acc["min"] = json!(lo.map(f64::from));
            acc["max"] = json!(hi.map(f64::from));
        }
        self.accessors.push(acc);
        self.accessors.len() - 1
    }

    /// Adds a `SCALAR` u32 index accessor (non-empty). Returns the accessor index.
    pub(crate) fn indices(&mut self, data: &[u32]) -> usize {
        debug_assert!(!data.is_empty());
        let bytes: Vec<u8> = data.iter().flat_map(|c| c.to_le_bytes()).collect();
        let view = self.view(&bytes, ELEMENT_ARRAY_BUFFER);
        self.accessors.push(json!({
            "bufferView": view,
            "componentType": UNSIGNED_INT,
            "count": data.len(),
            "type": "SCALAR",
        }));
        self.accessors.len() - 1
    }
}

fn padded_len(n: usize) -> usize {
    n.div_ceil(4) * 4
}

/// Frames `json` and `bin` as a GLB file: the 12-byte header (magic, version 2, total
/// length), the JSON chunk padded with spaces and, if `bin` is non-empty, the BIN chunk
/// padded with zeros. Fails with `InvalidInput` if the file would exceed 4 GiB.
pub(crate) fn assemble(json: &[u8], bin: &[u8]) -> io::Result<Vec<u8>> {
    let json_len = padded_len(json.len());
    let bin_len = padded_len(bin.len());
    let total = 12 + 8 + json_len + if bin.is_empty() { 0 } else { 8 + bin_len };
    let too_big = || {
        io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("GLB would be {total} bytes; the format's limit is 4 GiB"),
        )
    };
    let total32 = u32::try_from(total).map_err(|_| too_big())?;
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(&MAGIC.to_le_bytes());
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&total32.to_le_bytes());
    out.extend_from_slice(&(json_len as u32).to_le_bytes());
    out.extend_from_slice(&CHUNK_JSON.to_le_bytes());
    out.extend_from_slice(json);
    out.resize(20 + json_len, b' ');
    if !bin.is_empty() {
        out.extend_from_slice(&(bin_len as u32).to_le_bytes());
        out.extend_from_slice(&CHUNK_BIN.to_le_bytes());
        out.extend_from_slice(bin);
        out.resize(total, 0);
    }
    debug_assert_eq!(out.len(), total);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_and_padding() {
        let out = assemble(b"{}", &[1, 2, 3, 4, 5]).unwrap();
        assert_eq!(&out[0..4], b"glTF");
        assert_eq!(
            u32::from_le_bytes(out[8..12].try_into().unwrap()) as usize,
            out.len()
        );
        assert_eq!(&out[20..24], b"{}  ");
        assert_eq!(&out[28..32], b"BIN\0");
        assert_eq!(&out[32..], &[1, 2, 3, 4, 5, 0, 0, 0]);
        assert_eq!(out.len(), 40);
        assert_eq!(assemble(b"{}", &[]).unwrap().len(), 24);
    }
}
