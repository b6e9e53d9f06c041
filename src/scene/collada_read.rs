//! COLLADA reader (issue 2): owner fills this in.

use std::path::Path;

use super::{Scene, SceneError};

/// Reads and parses a `.dae` file.
pub fn read_file(path: &Path) -> Result<Scene, SceneError> {
    let text = std::fs::read_to_string(path).map_err(|e| SceneError {
        file: path.display().to_string(),
        pos: None,
        element: "file".into(),
        message: e.to_string(),
    })?;
    parse_str(&text, &path.display().to_string())
}

/// Parses COLLADA text; `file` names it in error messages.
pub fn parse_str(text: &str, file: &str) -> Result<Scene, SceneError> {
    let _ = text;
    Err(SceneError {
        file: file.into(),
        pos: None,
        element: "COLLADA".into(),
        message: "reader not implemented yet".into(),
    })
}
