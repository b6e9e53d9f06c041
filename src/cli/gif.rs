//! `icefall gif FRAMES_DIR -o OUT.gif --fps 24`: assembles numbered PNG frames (for example the
//! slices of a job array, each rendered with `icefall sim --frame-range`) into one looping GIF.

use std::path::{Path, PathBuf};

use crate::anim::gif::{GifOptions, write_gif};
use crate::anim::join::frames_to_join;
use crate::anim::resume::frames_from_other_jobs;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Folder of numbered PNG frames (frame_0001.png, frame_0002.png, …)
    pub frames_dir: PathBuf,
    /// Output GIF [default: for DIR/frames, DIR/<DIR name>.gif; else FRAMES_DIR.gif]
    #[arg(short, long, value_name = "OUT.gif")]
    pub output: Option<PathBuf>,
    /// Playback rate, frames per second (at most 50: GIF delays are whole centiseconds)
    #[arg(long, default_value_t = 24.0)]
    pub fps: f64,
    /// Floyd–Steinberg dithering: smoother gradients, but the grain shimmers between frames
    #[arg(long)]
    pub dither: bool,
}

/// Where the GIF of a frames folder goes by default: `anim/cube/frames` → `anim/cube/cube.gif`.
pub fn default_gif_path(frames_dir: &Path) -> PathBuf {
    let with_gif = |p: &Path| {
        let mut s = p.as_os_str().to_os_string();
        s.push(".gif");
        PathBuf::from(s)
    };
    match frames_dir.parent().filter(|p| !p.as_os_str().is_empty()) {
        Some(parent) if frames_dir.file_name().is_some_and(|d| d == "frames") => match parent.file_name() {
            Some(name) => with_gif(&parent.join(name)),
            None => with_gif(frames_dir),
        },
        _ => with_gif(frames_dir.components().as_path()),
    }
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let joined = frames_to_join(&args.frames_dir)?;
    if let (Some(first), Some(last)) = (joined.beyond.first(), joined.beyond.last()) {
        eprintln!(
            "warning: {} frame(s) ({} … {}) lie past the animation's {} frames, left by an earlier, \
             longer run: they are not in the GIF",
            joined.beyond.len(),
            first.display(),
            last.display(),
            joined.frames.len()
        );
    }
    let frames = joined.frames;
    let out = args.output.unwrap_or_else(|| default_gif_path(&args.frames_dir));
    let odd = frames_from_other_jobs(&frames)?;
    if let Some(&first) = odd.first() {
        eprintln!(
            "warning: {} of the frames (first {}) were rendered with other settings than {}",
            odd.len(),
            frames[first].display(),
            frames[0].display()
        );
    }
    let options = GifOptions {
        fps: args.fps,
        dither: args.dither,
    };
    write_gif(&frames, &out, &options)?;
    eprintln!("wrote {} ({} frames)", out.display(), frames.len());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_gif_sits_beside_the_frames_folder() {
        assert_eq!(
            default_gif_path(Path::new("anim/cube/frames")),
            PathBuf::from("anim/cube/cube.gif")
        );
        assert_eq!(default_gif_path(Path::new("shots")), PathBuf::from("shots.gif"));
        assert_eq!(default_gif_path(Path::new("frames")), PathBuf::from("frames.gif"));
        assert_eq!(
            default_gif_path(Path::new("anim/cube.v2/frames")),
            PathBuf::from("anim/cube.v2/cube.v2.gif")
        );
    }
}
