//! The scene as read from a COLLADA file: geometry, a node tree with world transforms, materials,
//! lights and a camera, all in Blender's convention (Z up, metres).
//!
//! Data flows one way: `collada_read` builds a [`Scene`], `overrides` replaces the materials that
//! COLLADA cannot express (glass), the simulation reads it to build rigid bodies, the renderer reads
//! it plus per-frame poses, and `collada_write` writes it back.

pub mod collada_read;
pub mod collada_write;
pub mod error;
pub mod gltf_read;
pub mod gltf_write;
pub mod ice_default;
mod icosphere;
mod mesh;
pub use mesh::box_mesh;
pub mod overrides;
mod sidecar_lights;
mod types;

use std::path::Path;

pub use error::SceneError;
pub use icosphere::icosphere;
pub use types::*;

/// Reads a scene and applies its material overrides: `materials` when given, else
/// `SCENE.materials.toml` beside the scene when that file exists.
pub fn load(path: &Path, materials: Option<&Path>) -> Result<Scene, SceneError> {
    Ok(load_noting_overrides(path, materials)?.0)
}

/// [`load`], also returning the indices of the materials the overrides replaced.
pub fn load_noting_overrides(
    path: &Path,
    materials: Option<&Path>,
) -> Result<(Scene, Vec<usize>), SceneError> {
    let mut scene = read_file(path)?;
    let beside = overrides::beside(path);
    let overridden = match materials {
        Some(file) => overrides::apply_file(&mut scene, file)?,
        None if beside.is_file() => overrides::apply_file(&mut scene, &beside)?,
        None => Vec::new(),
    };
    Ok((scene, overridden))
}

/// Reads a COLLADA or glTF file (told apart by extension and magic bytes), without overrides.
pub fn read_file(path: &Path) -> Result<Scene, SceneError> {
    let mut head = [0u8; 4];
    let n = std::fs::File::open(path)
        .and_then(|mut f| std::io::Read::read(&mut f, &mut head))
        .unwrap_or(0);
    if gltf_read::is_gltf(path, &head[..n]) {
        gltf_read::read_file(path)
    } else {
        collada_read::read_file(path)
    }
}
