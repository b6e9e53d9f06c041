use std::fmt;

/// A problem with an input file, located where possible (roxmltree gives 1-based line and column).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub struct SceneError {
    pub file: String,
    /// 1-based line and column of the offending element, when known.
    pub pos: Option<(u32, u32)>,
    /// The element (or file part) that is wrong, e.g. "<float_array>".
    pub element: String,
    pub message: String,
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.pos {
            Some((line, col)) => write!(
                f,
                "{}:{}:{}: {}: {}",
                self.file, line, col, self.element, self.message
            ),
            None => write!(f, "{}: {}: {}", self.file, self.element, self.message),
        }
    }
}
