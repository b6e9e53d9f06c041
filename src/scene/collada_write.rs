//! COLLADA writer in Blender's dialect (issue 2): owner fills this in.
//!
//! CONTRACT: `pub fn write_string(scene: &Scene) -> String` and
//! `pub fn write_file(scene: &Scene, path: &Path) -> std::io::Result<()>` (atomic, via crate::output).
