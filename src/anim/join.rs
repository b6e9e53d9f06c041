//! Which frames of a folder make one animation, for `icefall gif`. Frames written by `icefall sim`
//! carry the length of their animation, so every missing frame can be named (a task of a job
//! array that failed) and frames past the end (left by an earlier, longer run into the same
//! folder) are told apart. Other numbered PNGs must form one sequence without gaps.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use super::AnimError;
use super::frames::{frame_file_name, frame_path, numbered_frames, read_png_tags};
use super::resume::LENGTH_TAG;

/// The frames to join, in order, and those found past the animation's end.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Joined {
    pub frames: Vec<PathBuf>,
    /// Frames numbered past the animation's length, left out of the GIF.
    pub beyond: Vec<PathBuf>,
}

/// How many missing frames an error names before it only counts the rest.
const NAMED: usize = 8;

pub fn frames_to_join(dir: &Path) -> Result<Joined, AnimError> {
    let mut ours = BTreeSet::new();
    for entry in std::fs::read_dir(dir).map_err(AnimError::io(dir))? {
        let name = entry.map_err(AnimError::io(dir))?.file_name();
        let index = name.to_str().and_then(|n| {
            n.strip_prefix("frame_")?
                .strip_suffix(".png")?
                .parse::<u64>()
                .ok()
        });
        // Only the exact names icefall writes: frame_0007.png, not frame_7.png.
        if let Some(k) = index.filter(|&k| k > 0 && name.to_str() == Some(&frame_file_name(k))) {
            ours.insert(k);
        }
    }
    let length = match ours.first() {
        Some(&first) => read_png_tags(&frame_path(dir, first))?
            .unwrap_or_default()
            .into_iter()
            .find(|(k, _)| k == LENGTH_TAG)
            .and_then(|(_, v)| v.parse::<u64>().ok()),
        None => None,
    };
    let Some(length) = length else {
        return Ok(Joined {
            frames: numbered_frames(dir)?,
            beyond: Vec::new(),
        });
    };
    let missing: Vec<u64> = (1..=length).filter(|k| !ours.contains(k)).collect();
    if !missing.is_empty() {
        let mut names: Vec<String> = missing.iter().take(NAMED).map(|&k| frame_file_name(k)).collect();
        if missing.len() > NAMED {
            names.push(format!("and {} more", missing.len() - NAMED));
        }
        return Err(AnimError::Frames(format!(
            "{}: {} of the animation's {length} frames are missing: {}",
            dir.display(),
            missing.len(),
            names.join(", ")
        )));
    }
    Ok(Joined {
        frames: (1..=length).map(|k| frame_path(dir, k)).collect(),
        beyond: ours.range(length + 1..).map(|&k| frame_path(dir, k)).collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::anim::frames::write_png_tagged;

    fn write(dir: &Path, k: u64, length: Option<u64>) {
        let tags: Vec<(&str, String)> = length.map(|n| (LENGTH_TAG, n.to_string())).into_iter().collect();
        write_png_tagged(&frame_path(dir, k), &image::RgbImage::new(2, 2), &tags).unwrap();
    }

    #[test]
    fn every_missing_frame_is_named_and_frames_past_the_end_are_set_apart() {
        let dir = tempfile::tempdir().unwrap();
        for k in [1, 2, 4] {
            write(dir.path(), k, Some(6));
        }
        let err = frames_to_join(dir.path()).unwrap_err().to_string();
        assert!(
            err.contains(
                "3 of the animation's 6 frames are missing: frame_0003.png, frame_0005.png, frame_0006.png"
            ),
            "{err}"
        );
        for k in [3, 5, 6] {
            write(dir.path(), k, Some(6));
        }
        // An earlier run of 9 frames left its last three.
        for k in 7..=9 {
            write(dir.path(), k, Some(9));
        }
        let joined = frames_to_join(dir.path()).unwrap();
        assert_eq!(
            joined.frames,
            (1..=6).map(|k| frame_path(dir.path(), k)).collect::<Vec<_>>()
        );
        assert_eq!(
            joined.beyond,
            (7..=9).map(|k| frame_path(dir.path(), k)).collect::<Vec<_>>()
        );
    }

    #[test]
    fn many_missing_frames_are_counted() {
        let dir = tempfile::tempdir().unwrap();
        write(dir.path(), 1, Some(20));
        let err = frames_to_join(dir.path()).unwrap_err().to_string();
        assert!(
            err.contains("19 of the animation's 20") && err.ends_with("and 11 more"),
            "{err}"
        );
    }

    #[test]
    fn frames_without_a_length_must_form_one_sequence() {
        let dir = tempfile::tempdir().unwrap();
        for k in [2, 3] {
            write(dir.path(), k, None);
        }
        assert_eq!(frames_to_join(dir.path()).unwrap().frames.len(), 2);
        write(dir.path(), 5, None);
        assert!(
            frames_to_join(dir.path())
                .unwrap_err()
                .to_string()
                .contains("frame_0004.png is missing")
        );
    }
}
