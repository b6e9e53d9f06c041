use std::path::PathBuf;

/// What can go wrong while turning rendered frames into an animation. Every variant names the file
/// or the value that is wrong, so the CLI can print it on one line.
#[derive(Debug, thiserror::Error)]
pub enum AnimError {
    #[error("{}", path.display())]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{}: cannot read the image", path.display())]
    Image {
        path: PathBuf,
        source: image::ImageError,
    },
    #[error("{}: cannot read the PNG", path.display())]
    Png {
        path: PathBuf,
        source: png::DecodingError,
    },
    /// The set of frames cannot form one animation (none, a gap, mixed sizes, too large).
    #[error("{0}")]
    Frames(String),
    #[error(
        "--fps {0}: GIF frame delays are whole centiseconds, so the rate must be between 0.01 and 50 frames per second"
    )]
    Fps(f64),
}

impl AnimError {
    pub(crate) fn io(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> AnimError {
        let path = path.into();
        move |source| AnimError::Io { path, source }
    }
}
