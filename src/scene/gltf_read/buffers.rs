//! The bytes behind `buffers`: the GLB's BIN chunk, a `data:` URI (base64) or a file beside the
//! scene (a `.gltf` with a separate `.bin`).

use std::path::Path;

use base64::Engine;
use gltf::Gltf;

use super::{GltfError, pointer};

/// Every buffer's bytes, each at least as long as its declared `byteLength`.
pub(super) struct Buffers(Vec<Vec<u8>>);

impl Buffers {
    pub fn get(&self, index: usize) -> &[u8] {
        &self.0[index]
    }
}

/// Loads every buffer; `dir` is where relative URIs are looked up (the scene's folder), `None`
/// when the scene did not come from a file.
pub(super) fn load(gltf: &mut Gltf, dir: Option<&Path>) -> Result<Buffers, GltfError> {
    let mut blob = gltf.blob.take();
    let mut out = Vec::new();
    for buffer in gltf.document.buffers() {
        let at = pointer(&["buffers", &buffer.index().to_string()]);
        let bytes = match buffer.source() {
            gltf::buffer::Source::Bin => blob
                .take()
                .ok_or_else(|| GltfError::new(&at, "refers to the GLB's BIN chunk, which is missing"))?,
            gltf::buffer::Source::Uri(uri) => read_uri(uri, dir).map_err(|m| GltfError::new(&at, m))?,
        };
        if bytes.len() < buffer.length() {
            return Err(GltfError::new(
                &at,
                format!(
                    "byteLength is {} but the data has only {} bytes",
                    buffer.length(),
                    bytes.len()
                ),
            ));
        }
        out.push(bytes);
    }
    Ok(Buffers(out))
}

fn read_uri(uri: &str, dir: Option<&Path>) -> Result<Vec<u8>, String> {
    if let Some(data) = uri.strip_prefix("data:") {
        let (header, payload) = data
            .split_once(',')
            .ok_or_else(|| "a data URI without a comma".to_string())?;
        if !header.ends_with(";base64") {
            return Err(format!("data URI `{header}` is not base64"));
        }
        return base64::engine::general_purpose::STANDARD
            .decode(payload)
            .map_err(|e| format!("data URI: {e}"));
    }
    if uri.contains("://") {
        return Err(format!("URI `{uri}` is not a file beside the scene"));
    }
    let name = percent_decode(uri);
    let path = dir
        .ok_or_else(|| format!("refers to `{name}`, but the scene is not a file"))?
        .join(&name);
    std::fs::read(&path).map_err(|e| format!("cannot read `{}`: {e}", path.display()))
}

/// `%20` and the like in a relative URI (Blender writes file names as they are, others escape).
fn percent_decode(uri: &str) -> String {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = |b: u8| (b as char).to_digit(16);
        if bytes[i] == b'%'
            && let (Some(h), Some(l)) = (
                bytes.get(i + 1).copied().and_then(hex),
                bytes.get(i + 2).copied().and_then(hex),
            )
        {
            out.push((h * 16 + l) as u8);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percent_escapes_are_decoded_and_stray_percents_kept() {
        assert_eq!(percent_decode("my%20scene.bin"), "my scene.bin");
        assert_eq!(percent_decode("100%.bin"), "100%.bin");
    }

    #[test]
    fn a_base64_data_uri_decodes() {
        let bytes = read_uri("data:application/octet-stream;base64,AAECAw==", None).unwrap();
        assert_eq!(bytes, [0, 1, 2, 3]);
        assert!(read_uri("data:text/plain,abc", None).is_err());
    }
}
