//! Material overrides from TOML (issue 2): owner fills this in.

use std::path::{Path, PathBuf};

use super::{Scene, SceneError};

/// `SCENE.materials.toml` for `SCENE.dae`.
pub fn beside(scene_path: &Path) -> PathBuf {
    scene_path.with_extension("materials.toml")
}

/// Replaces the materials named in the TOML file (by material name or id).
pub fn apply_file(scene: &mut Scene, file: &Path) -> Result<(), SceneError> {
    let _ = scene;
    Err(SceneError {
        file: file.display().to_string(),
        pos: None,
        element: "materials".into(),
        message: "overrides not implemented yet".into(),
    })
}
