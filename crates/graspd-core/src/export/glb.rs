//! The GLB container (glTF 2.0 binary, spec §4.4) and the binary buffer builder.

use std::io;

use gltf_json::accessor::{ComponentType, GenericComponentType, Type};
use gltf_json::buffer::{Target, View};
use gltf_json::validation::{Checked::Valid, USize64};
use gltf_json::{Accessor, Buffer, Index, Value};

/// `"glTF"` as a little-endian u32.
pub(crate) const MAGIC: u32 = 0x4654_6C67;
/// Chunk type of the JSON chunk (`"JSON"`).
pub(crate) const CHUNK_JSON: u32 = 0x4E4F_534A;
/// Chunk type of the binary chunk (`"BIN\0"`).
pub(crate) const CHUNK_BIN: u32 = 0x004E_4942;

/// Accumulates the BIN chunk and the `bufferViews` / `accessors` that describe it. Every
/// accessor gets its own tightly packed buffer view starting on a 4-byte boundary.
#[derive(Default)]
pub(crate) struct BinBuilder {
    pub(crate) bin: Vec<u8>,
    pub(crate) views: Vec<View>,
    pub(crate) accessors: Vec<Accessor>,
}

impl BinBuilder {
    /// Appends `bytes` to the buffer as a view bound to `target`.
    fn view(&mut self, bytes: &[u8], target: Target) -> Index<View> {
        debug_assert_eq!(self.bin.len() % 4, 0);
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        Index::push(
            &mut self.views,
            View {
                buffer: Index::new(0),
                byte_length: USize64::from(bytes.len()),
                byte_offset: Some(USize64::from(offset)),
                byte_stride: None,
                name: None,
                target: Some(Valid(target)),
                extensions: None,
                extras: Default::default(),
            },
        )
    }

    /// Adds an accessor of `count` elements of `type_` with `component`s over all of `view`.
    fn accessor(
        &mut self,
        view: Index<View>,
        component: ComponentType,
        type_: Type,
        count: usize,
        bounds: Option<(Value, Value)>,
    ) -> Index<Accessor> {
        let (min, max) = bounds.unzip();
        Index::push(
            &mut self.accessors,
            Accessor {
                buffer_view: Some(view),
                byte_offset: None,
                count: USize64::from(count),
                component_type: Valid(GenericComponentType(component)),
                extensions: None,
                extras: Default::default(),
                type_: Valid(type_),
                min,
                max,
                name: None,
                normalized: false,
                sparse: None,
            },
        )
    }

    /// Adds a `VEC3` f32 vertex attribute; with `bounds` the accessor carries the exact
    /// component-wise `min`/`max` (required for `POSITION`). `data` must be non-empty and
    /// finite. Returns the accessor index.
    pub(crate) fn vec3(&mut self, data: &[[f32; 3]], bounds: bool) -> Index<Accessor> {
        debug_assert!(!data.is_empty());
        let bytes: Vec<u8> = data
            .iter()
            .flatten()
            .flat_map(|c| c.to_le_bytes())
            .collect();
        let view = self.view(&bytes, Target::ArrayBuffer);
        let bounds = bounds.then(|| {
            let mut lo = [f32::INFINITY; 3];
            let mut hi = [f32::NEG_INFINITY; 3];
            for v in data {
                for k in 0..3 {
                    lo[k] = lo[k].min(v[k]);
                    hi[k] = hi[k].max(v[k]);
                }
            }
            // f32 -> f64 is exact, so the JSON numbers read back as the very same f32s.
            let json = |b: [f32; 3]| Value::from(b.map(f64::from).to_vec());
            (json(lo), json(hi))
        });
        self.accessor(view, ComponentType::F32, Type::Vec3, data.len(), bounds)
    }

    /// Adds a `SCALAR` u32 index accessor (non-empty). Returns the accessor index.
    pub(crate) fn indices(&mut self, data: &[u32]) -> Index<Accessor> {
        debug_assert!(!data.is_empty());
        let bytes: Vec<u8> = data.iter().flat_map(|c| c.to_le_bytes()).collect();
        let view = self.view(&bytes, Target::ElementArrayBuffer);
        self.accessor(view, ComponentType::U32, Type::Scalar, data.len(), None)
    }

    /// The `buffers` entry describing the BIN chunk: none when it is empty (the GLB then
    /// has no BIN chunk).
    pub(crate) fn buffers(&self) -> Vec<Buffer> {
        if self.bin.is_empty() {
            return Vec::new();
        }
        vec![Buffer {
            byte_length: USize64::from(self.bin.len()),
            name: None,
            uri: None,
            extensions: None,
            extras: Default::default(),
        }]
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
