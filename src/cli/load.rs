//! The scene a command-line argument names, for every command that takes one.

use std::path::Path;

use crate::anim::shipped::{self, SceneSource};
use crate::scene::Scene;

/// Loads a scene file (COLLADA or glTF) with its material overrides, or, when no such file
/// exists, the shipped scene of that name (`icefall scenes`). The reader's warnings (what the
/// file holds that icefall does not use) are printed to stderr.
pub fn scene(arg: &Path, materials: Option<&Path>) -> anyhow::Result<Scene> {
    Ok(scene_noting_overrides(arg, materials)?.0)
}

/// [`scene`], also returning the indices of the materials the overrides replaced.
pub fn scene_noting_overrides(arg: &Path, materials: Option<&Path>) -> anyhow::Result<(Scene, Vec<usize>)> {
    let source = shipped::resolve(arg).map_err(anyhow::Error::msg)?;
    if let SceneSource::Shipped(s, format) = source {
        eprintln!(
            "{}: no such file here; using the shipped scene {} (`icefall scenes` lists them)",
            arg.display(),
            s.file_name(format)
        );
    }
    let (scene, overridden) = shipped::load_noting_overrides(&source, materials)?;
    print_warnings(&scene);
    Ok((scene, overridden))
}

/// One `warning:` line per thing the reader could not use.
pub fn print_warnings(scene: &Scene) {
    for w in &scene.warnings {
        eprintln!("warning: {}: {w}", scene.file);
    }
}
