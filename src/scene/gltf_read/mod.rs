//! glTF 2.0 reader: `.glb`, and `.gltf` with embedded (data URI) or separate buffers, turned into
//! the same [`Scene`] the COLLADA reader makes, in Blender's Z-up metres.
//!
//! The `gltf` crate parses the GLB container and the JSON and checks every index in it; this
//! module checks the rest (buffer and accessor ranges, finite numbers, a node graph that is a
//! forest) before using anything, so a malformed file is one [`SceneError`] whose element is a
//! JSON pointer (`/accessors/3`) or the GLB chunk that is wrong, never a panic or an allocation
//! the file's bytes cannot back. What is read but cannot be rendered (line primitives,
//! absorption, a second camera) comes back in [`Scene::warnings`].

mod accessor;
mod buffers;
mod lights;
mod materials;
mod nodes;

use std::path::Path;

pub use lights::WATTS_TO_LUMENS;

use super::{Scene, SceneError, Shape};
use buffers::Buffers;

/// Whether a file is glTF: by its extension (`.glb`, `.gltf`) or the GLB magic bytes.
pub fn is_gltf(path: &Path, head: &[u8]) -> bool {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    ext.eq_ignore_ascii_case("glb") || ext.eq_ignore_ascii_case("gltf") || head.starts_with(b"glTF")
}

/// Reads a `.glb` or `.gltf` file; separate buffers are looked up beside it.
pub fn read_file(path: &Path) -> Result<Scene, SceneError> {
    let file = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| SceneError {
        file: file.clone(),
        pos: None,
        element: "file".into(),
        message: e.to_string(),
    })?;
    parse_bytes(&bytes, &file, path.parent())
}

/// Parses the bytes of a glTF file (GLB or JSON); `dir` is where separate buffers are looked up
/// (`None`: the file must be self-contained), `file` names it in error messages.
pub fn parse_bytes(bytes: &[u8], file: &str, dir: Option<&Path>) -> Result<Scene, SceneError> {
    let located = |e: GltfError| SceneError {
        file: file.to_string(),
        pos: None,
        element: e.at,
        message: e.message,
    };
    let mut gltf = parse_and_validate(bytes).map_err(located)?;
    let buffers: Buffers = buffers::load(&mut gltf, dir).map_err(located)?;
    let mut warnings = Vec::new();
    let parts = nodes::walk(&gltf.document, &buffers, &mut warnings).map_err(located)?;
    let instanced_something = parts.nodes.iter().filter_map(|n| n.instance.as_ref()).any(|i| {
        match &parts.geometries[i.geometry].shape {
            Shape::Mesh(mesh) => !mesh.triangles.is_empty(),
            Shape::Sphere { .. } => true,
        }
    });
    if !instanced_something {
        return Err(located(GltfError::new(
            "/scenes",
            "the scene has no geometry (no node instances a mesh with triangles)",
        )));
    }
    Ok(Scene {
        file: file.to_string(),
        up_axis: "Y_UP".into(),
        meter: 1.0,
        geometries: parts.geometries,
        nodes: parts.nodes,
        materials: parts.materials,
        lights: parts.lights,
        camera: parts.camera,
        warnings,
    })
}

/// The `gltf` crate's parse and validation. Its validation indexes `accessors` with a primitive's
/// POSITION attribute before checking it (gltf-json 1.4.1 `primitive_validate_hook`), so that
/// index is checked here first.
fn parse_and_validate(bytes: &[u8]) -> Result<gltf::Gltf, GltfError> {
    let unchecked = gltf::Gltf::from_slice_without_validation(bytes).map_err(|e| crate_error(e, bytes))?;
    let root = unchecked.document.into_json();
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            let position = gltf::json::validation::Checked::Valid(gltf::Semantic::Positions);
            if let Some(a) = primitive.attributes.get(&position)
                && a.value() >= root.accessors.len()
            {
                return Err(GltfError::new(
                    &pointer(&[
                        "meshes",
                        &m.to_string(),
                        "primitives",
                        &p.to_string(),
                        "attributes",
                        "POSITION",
                    ]),
                    format!(
                        "accessor {} does not exist ({} accessors)",
                        a.value(),
                        root.accessors.len()
                    ),
                ));
            }
        }
    }
    let document = gltf::Document::from_json(root).map_err(|e| crate_error(e, bytes))?;
    Ok(gltf::Gltf {
        document,
        blob: unchecked.blob,
    })
}

/// A problem at a JSON pointer (or GLB chunk), before the file name is put in front.
#[derive(Debug)]
pub(super) struct GltfError {
    at: String,
    message: String,
}

impl GltfError {
    pub fn new(at: &str, message: impl Into<String>) -> GltfError {
        GltfError {
            at: at.to_string(),
            message: message.into(),
        }
    }
}

/// A JSON pointer from its parts: `["nodes", "3"]` → `/nodes/3`.
pub(super) fn pointer(parts: &[&str]) -> String {
    parts.iter().map(|p| format!("/{p}")).collect()
}

/// The `gltf` crate's error, located: a GLB chunk, a JSON line and column, or the JSON pointer
/// of the first invalid value.
fn crate_error(e: gltf::Error, bytes: &[u8]) -> GltfError {
    use gltf::binary::Error as B;
    let glb = bytes.starts_with(b"glTF");
    match e {
        gltf::Error::Binary(b) => {
            let at = match &b {
                B::Version(_) | B::Magic(_) | B::Length { .. } | B::Io(_) => "GLB header".to_string(),
                B::ChunkLength { ty, .. } | B::ChunkType(ty) => format!("GLB {ty:?} chunk"),
                B::UnknownChunkType(_) => "GLB chunk".to_string(),
            };
            let message = match b {
                B::Length { length, length_read } => {
                    format!("declares {length} bytes but the file has {length_read} (truncated?)")
                }
                B::ChunkLength {
                    length, length_read, ..
                } => {
                    format!("declares {length} bytes but only {length_read} follow (truncated?)")
                }
                B::Magic(m) => format!("magic {m:?} is not `glTF`"),
                other => other.to_string(),
            };
            GltfError::new(&at, message)
        }
        gltf::Error::Deserialize(j) => GltfError::new(
            if glb { "GLB JSON chunk" } else { "JSON" },
            format!("{j}").replace('\n', " "),
        ),
        gltf::Error::Validation(errors) => {
            let more = match errors.len() {
                1 => String::new(),
                n => format!(" (and {} more problems)", n - 1),
            };
            let (path, error) = &errors[0];
            let (at, value) = json_pointer(path.as_str());
            GltfError::new(&at, format!("{error}{value}{more}"))
        }
        other => GltfError::new(if glb { "GLB" } else { "JSON" }, other.to_string()),
    }
}

/// The crate's paths (`meshes[0].primitives[1].attributes["POSITION"] = "X"`) as a JSON pointer
/// (`/meshes/0/primitives/1/attributes/POSITION`) and the offending value, if it names one.
fn json_pointer(path: &str) -> (String, String) {
    let (path, value) = match path.split_once(" = ") {
        Some((p, v)) => (p, format!(": {v}")),
        None => (path, String::new()),
    };
    let mut out = String::new();
    for part in path.split('.') {
        let mut rest = part;
        let name_end = rest.find('[').unwrap_or(rest.len());
        out.push('/');
        out.push_str(&rest[..name_end]);
        rest = &rest[name_end..];
        while let Some(open) = rest.strip_prefix('[') {
            let close = open.find(']').unwrap_or(open.len());
            out.push('/');
            out.push_str(open[..close].trim_matches('"'));
            rest = open.get(close + 1..).unwrap_or("");
        }
    }
    (out, value)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crate_paths_become_json_pointers() {
        assert_eq!(
            json_pointer("meshes[0].primitives[12].attributes[\"POSITION\"]").0,
            "/meshes/0/primitives/12/attributes/POSITION"
        );
        assert_eq!(
            json_pointer("nodes[3].mesh"),
            ("/nodes/3/mesh".into(), String::new())
        );
        assert_eq!(json_pointer("extensionsRequired[0] = \"X\"").1, ": \"X\"");
    }

    #[test]
    fn gltf_is_told_by_extension_or_magic() {
        assert!(is_gltf(Path::new("a.GLB"), b""));
        assert!(is_gltf(Path::new("a.gltf"), b"{"));
        assert!(is_gltf(Path::new("scene"), b"glTF\x02\0\0\0"));
        assert!(!is_gltf(Path::new("a.dae"), b"<?xml"));
    }
}
