//! The binary buffer of a `.glb`: one buffer view and accessor per array, 4-byte aligned, and
//! the GLB container (12-byte header, a JSON chunk and a BIN chunk, each padded to 4 bytes).

use serde_json::{Value, json};

/// Collects arrays into one buffer and describes them as buffer views and accessors.
#[derive(Default)]
pub(super) struct BinBuilder {
    data: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

const FLOAT: u32 = 5126;
const UNSIGNED_INT: u32 = 5125;
const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;

impl BinBuilder {
    /// Appends the bytes as a new buffer view; returns its index.
    fn view(&mut self, bytes: &[u8], target: Option<u32>) -> usize {
        while !self.data.len().is_multiple_of(4) {
            self.data.push(0);
        }
        let mut v = json!({"buffer": 0, "byteOffset": self.data.len(), "byteLength": bytes.len()});
        if let Some(t) = target {
            v["target"] = json!(t);
        }
        self.data.extend_from_slice(bytes);
        self.views.push(v);
        self.views.len() - 1
    }

    fn accessor(
        &mut self,
        view: usize,
        component: u32,
        count: usize,
        ty: &str,
        bounds: Option<(Vec<f32>, Vec<f32>)>,
    ) -> usize {
        let mut a = json!({"bufferView": view, "componentType": component, "count": count, "type": ty});
        if let Some((min, max)) = bounds {
            a["min"] = json!(min);
            a["max"] = json!(max);
        }
        self.accessors.push(a);
        self.accessors.len() - 1
    }

    fn floats<const N: usize>(&mut self, values: &[[f32; N]], ty: &str, target: Option<u32>) -> usize {
        let bytes: Vec<u8> = values.iter().flatten().flat_map(|f| f.to_le_bytes()).collect();
        let mut min = [f32::INFINITY; N];
        let mut max = [f32::NEG_INFINITY; N];
        for v in values {
            for k in 0..N {
                min[k] = min[k].min(v[k]);
                max[k] = max[k].max(v[k]);
            }
        }
        let view = self.view(&bytes, target);
        let bounds = (!values.is_empty()).then(|| (min.to_vec(), max.to_vec()));
        self.accessor(view, FLOAT, values.len(), ty, bounds)
    }

    /// Vertex positions (with the min/max glTF requires) or translations.
    pub fn vec3_accessor(&mut self, values: &[[f32; 3]]) -> usize {
        self.floats(values, "VEC3", Some(ARRAY_BUFFER))
    }

    /// Translations of an animation (no buffer target: not vertex data).
    pub fn vec3_keys(&mut self, values: &[[f32; 3]]) -> usize {
        self.floats(values, "VEC3", None)
    }

    /// Rotations (quaternions x, y, z, w).
    pub fn vec4_accessor(&mut self, values: &[[f32; 4]]) -> usize {
        self.floats(values, "VEC4", None)
    }

    /// Key frame times (min/max are required for an animation input).
    pub fn scalar_accessor(&mut self, values: &[f32]) -> usize {
        let v: Vec<[f32; 1]> = values.iter().map(|&x| [x]).collect();
        self.floats(&v, "SCALAR", None)
    }

    /// Triangle indices.
    pub fn index_accessor(&mut self, indices: &[u32]) -> usize {
        let bytes: Vec<u8> = indices.iter().flat_map(|i| i.to_le_bytes()).collect();
        let view = self.view(&bytes, Some(ELEMENT_ARRAY_BUFFER));
        self.accessor(view, UNSIGNED_INT, indices.len(), "SCALAR", None)
    }

    /// (buffer views, accessors, buffer bytes).
    pub fn finish(self) -> (Vec<Value>, Vec<Value>, Vec<u8>) {
        (self.views, self.accessors, self.data)
    }
}

/// The GLB container around a JSON text and a binary buffer.
pub(super) fn glb(json: &[u8], bin: &[u8]) -> Vec<u8> {
    let pad = |n: usize| (4 - n % 4) % 4;
    let (json_len, bin_len) = (json.len() + pad(json.len()), bin.len() + pad(bin.len()));
    let total = 12 + 8 + json_len + 8 + bin_len;
    let mut out = Vec::with_capacity(total);
    let u32le = |n: usize| (n as u32).to_le_bytes();
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&u32le(total));
    out.extend_from_slice(&u32le(json_len));
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(json);
    out.extend(std::iter::repeat_n(b' ', pad(json.len())));
    out.extend_from_slice(&u32le(bin_len));
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(bin);
    out.extend(std::iter::repeat_n(0u8, pad(bin.len())));
    out
}
