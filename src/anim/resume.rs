//! Resuming an interrupted animation: every frame PNG carries a fingerprint (SHA-256) of all that
//! decides its pixels, so a rerun keeps the frames whose fingerprint matches and renders only the
//! missing or stale ones. Frames are written atomically, so a frame that exists is whole.
//!
//! The fingerprint lives in the frame itself (PNG `tEXt` chunks), not in a shared index file:
//! machines of a job array that render slices into one shared folder never write the same file.

use std::collections::HashSet;
use std::fmt;
use std::path::Path;
use std::str::FromStr;

use sha2::{Digest, Sha256};

use super::AnimError;
use super::frames::{check_png_whole, frame_file_name, frame_path, read_png_tags};

/// PNG text keyword of the fingerprint of the whole job (the same for every frame of one run).
pub const JOB_TAG: &str = "icefall-job";
/// PNG text keyword of the fingerprint of one frame (the job's plus the frame index).
pub const FRAME_TAG: &str = "icefall-frame";
/// PNG text keyword of the number of frames of the animation the frame belongs to, so that
/// `icefall gif` knows which frames are missing and which are left over from a longer run.
pub const LENGTH_TAG: &str = "icefall-animation-frames";

/// Builds a [`JobFingerprint`] from named parts (scene, simulation, render settings, …).
pub struct FingerprintBuilder(Sha256);

/// The fingerprint of everything that decides an animation's frames except the frame index.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct JobFingerprint {
    digest: [u8; 32],
}

impl Default for FingerprintBuilder {
    fn default() -> Self {
        Self::new()
    }
}

impl FingerprintBuilder {
    /// Starts with the icefall version: a new renderer may change pixels.
    pub fn new() -> Self {
        FingerprintBuilder(Sha256::new()).part("icefall", env!("CARGO_PKG_VERSION").as_bytes())
    }

    /// Adds a named part. Name and bytes are length-prefixed, so parts cannot run into each other.
    pub fn part(mut self, name: &str, bytes: &[u8]) -> Self {
        for field in [name.as_bytes(), bytes] {
            self.0.update((field.len() as u64).to_le_bytes());
            self.0.update(field);
        }
        self
    }

    /// Adds a part from a value's `Debug` form (streamed: a large scene is never one big string).
    /// `Debug` of `f64` prints the shortest text that reads back to the same bits, so equal values
    /// give equal fingerprints and any change of a number changes it.
    pub fn part_debug(mut self, name: &str, value: &impl fmt::Debug) -> Self {
        struct Hash<'a>(&'a mut Sha256, u64);
        impl fmt::Write for Hash<'_> {
            fn write_str(&mut self, s: &str) -> fmt::Result {
                self.0.update(s.as_bytes());
                self.1 += s.len() as u64;
                Ok(())
            }
        }
        self.0.update((name.len() as u64).to_le_bytes());
        self.0.update(name.as_bytes());
        let mut h = Hash(&mut self.0, 0);
        fmt::write(&mut h, format_args!("{value:?}")).expect("hashing never fails");
        let len = h.1;
        // The length goes after the text here (it is known only then); still unambiguous.
        self.0.update(len.to_le_bytes());
        self
    }

    pub fn finish(self) -> JobFingerprint {
        JobFingerprint {
            digest: self.0.finalize().into(),
        }
    }
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

impl JobFingerprint {
    pub fn job_hex(&self) -> String {
        hex(&self.digest)
    }

    /// The fingerprint of frame `index`.
    pub fn frame_hex(&self, index: u64) -> String {
        let mut h = Sha256::new();
        h.update(self.digest);
        h.update(index.to_le_bytes());
        hex(&h.finalize())
    }

    /// The PNG text chunks to store with frame `index`.
    pub fn tags(&self, index: u64) -> Vec<(&'static str, String)> {
        vec![
            ("Software", format!("icefall {}", env!("CARGO_PKG_VERSION"))),
            (JOB_TAG, self.job_hex()),
            (FRAME_TAG, self.frame_hex(index)),
        ]
    }
}

/// What a rerun finds where a frame should be.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrameStatus {
    Missing,
    /// A frame rendered with other settings (or by another tool): it is rendered again.
    Stale,
    /// Rendered by this very job: kept.
    Current,
}

/// Whether frame `index` in `dir` is this job's. A frame with the right fingerprint is decoded
/// whole before it is kept: one cut short is rendered again.
pub fn frame_status(dir: &Path, index: u64, job: &JobFingerprint) -> Result<FrameStatus, AnimError> {
    let path = frame_path(dir, index);
    let tags = match read_png_tags(&path) {
        Ok(Some(tags)) => tags,
        Ok(None) => return Ok(FrameStatus::Missing),
        // A file that is not a readable PNG is not ours to keep: render it again.
        Err(AnimError::Png { .. }) => return Ok(FrameStatus::Stale),
        Err(e) => return Err(e),
    };
    let want = job.frame_hex(index);
    if !tags.iter().any(|(k, v)| k == FRAME_TAG && *v == want) {
        return Ok(FrameStatus::Stale);
    }
    match check_png_whole(&path) {
        Ok(()) => Ok(FrameStatus::Current),
        Err(AnimError::Png { .. }) => Ok(FrameStatus::Stale),
        Err(e) => Err(e),
    }
}

/// Removes the temporaries (`frame_0007.png.partial-*`) that a hard-killed run left of the frames
/// in `frames`, and returns how many. Only the frames a task renders are its own: the temporaries
/// of other frames may belong to other tasks writing them right now.
pub fn remove_leftovers(dir: &Path, frames: &[u64]) -> Result<usize, AnimError> {
    let entries = match std::fs::read_dir(dir) {
        Ok(entries) => entries,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(0),
        Err(e) => return Err(AnimError::io(dir)(e)),
    };
    let mine: HashSet<String> = frames.iter().map(|&k| frame_file_name(k)).collect();
    let mut removed = 0;
    for entry in entries {
        let entry = entry.map_err(AnimError::io(dir))?;
        let name = entry.file_name();
        let Some((frame, _)) = name.to_str().and_then(|n| n.split_once(".partial-")) else {
            continue;
        };
        if mine.contains(frame) {
            match std::fs::remove_file(entry.path()) {
                Ok(()) => removed += 1,
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(e) => return Err(AnimError::io(entry.path())(e)),
            }
        }
    }
    Ok(removed)
}

/// The frames (from `paths`) whose job fingerprint differs from the first frame's: frames that
/// were rendered with other settings and would mix into one GIF. Frames without a fingerprint
/// (rendered by another tool) are not judged.
pub fn frames_from_other_jobs(paths: &[impl AsRef<Path>]) -> Result<Vec<usize>, AnimError> {
    let mut first: Option<String> = None;
    let mut odd = Vec::new();
    for (i, p) in paths.iter().enumerate() {
        let tags = read_png_tags(p.as_ref())?.unwrap_or_default();
        let Some((_, job)) = tags.into_iter().find(|(k, _)| k == JOB_TAG) else {
            continue;
        };
        match &first {
            None => first = Some(job),
            Some(f) if *f != job => odd.push(i),
            Some(_) => {}
        }
    }
    Ok(odd)
}

/// Frames `first..=last` (1-based, both included) of an animation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FrameRange {
    pub first: u64,
    pub last: u64,
}

impl FrameRange {
    pub fn all(frames: u64) -> FrameRange {
        FrameRange {
            first: 1,
            last: frames,
        }
    }

    pub fn len(&self) -> u64 {
        self.last + 1 - self.first
    }

    pub fn is_empty(&self) -> bool {
        self.last < self.first
    }

    pub fn contains(&self, index: u64) -> bool {
        (self.first..=self.last).contains(&index)
    }

    pub fn iter(&self) -> impl Iterator<Item = u64> {
        self.first..=self.last
    }

    /// Checks that the range lies inside an animation of `frames` frames.
    pub fn within(self, frames: u64) -> Result<FrameRange, AnimError> {
        if self.last > frames {
            return Err(AnimError::Frames(format!(
                "--frame-range {self}: the animation has only {frames} frames"
            )));
        }
        Ok(self)
    }
}

impl fmt::Display for FrameRange {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}..{}", self.first, self.last)
    }
}

/// Parses `A..B` (both included, 1-based, as in Blender), `A..=B`, or a single frame `N`.
impl FromStr for FrameRange {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let number = |t: &str| {
            t.trim()
                .parse::<u64>()
                .map_err(|_| format!("`{s}` is not a frame range like 1..30 (frames count from 1)"))
        };
        let (first, last) = match s.split_once("..") {
            Some((a, b)) => (number(a)?, number(b.strip_prefix('=').unwrap_or(b))?),
            None => (number(s)?, number(s)?),
        };
        if first == 0 || last < first {
            return Err(format!(
                "`{s}`: a frame range A..B needs 1 <= A <= B (both frames are included)"
            ));
        }
        Ok(FrameRange { first, last })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::anim::frames::write_png_tagged;

    fn job(spp: u32) -> JobFingerprint {
        FingerprintBuilder::new()
            .part("scene", b"cube")
            .part_debug("spp", &spp)
            .finish()
    }

    #[test]
    fn fingerprints_change_with_every_part_and_frame() {
        assert_eq!(job(16), job(16));
        assert_ne!(job(16), job(17));
        assert_ne!(job(16).frame_hex(1), job(16).frame_hex(2));
        assert_eq!(job(16).frame_hex(1).len(), 64);
        // Parts cannot be shifted into each other.
        let a = FingerprintBuilder::new().part("a", b"bc").finish();
        let b = FingerprintBuilder::new().part("ab", b"c").finish();
        assert_ne!(a, b);
        let x = FingerprintBuilder::new().part_debug("v", &0.1f64).finish();
        let y = FingerprintBuilder::new()
            .part_debug("v", &0.1f64.next_up())
            .finish();
        assert_ne!(x, y);
    }

    #[test]
    fn a_frame_is_kept_only_with_its_own_fingerprint() {
        let dir = tempfile::tempdir().unwrap();
        let img = image::RgbImage::new(2, 2);
        assert_eq!(
            frame_status(dir.path(), 3, &job(16)).unwrap(),
            FrameStatus::Missing
        );
        write_png_tagged(&frame_path(dir.path(), 3), &img, &job(16).tags(3)).unwrap();
        assert_eq!(
            frame_status(dir.path(), 3, &job(16)).unwrap(),
            FrameStatus::Current
        );
        assert_eq!(frame_status(dir.path(), 3, &job(32)).unwrap(), FrameStatus::Stale);
        // The same job's fingerprint for another frame index does not match.
        std::fs::rename(frame_path(dir.path(), 3), frame_path(dir.path(), 4)).unwrap();
        assert_eq!(frame_status(dir.path(), 4, &job(16)).unwrap(), FrameStatus::Stale);
        std::fs::write(frame_path(dir.path(), 5), b"not a png").unwrap();
        assert_eq!(frame_status(dir.path(), 5, &job(16)).unwrap(), FrameStatus::Stale);
    }

    #[test]
    fn a_frame_cut_short_is_stale_and_only_own_leftovers_go() {
        let dir = tempfile::tempdir().unwrap();
        let img = image::RgbImage::from_fn(16, 16, |x, y| image::Rgb([x as u8 * 9, y as u8 * 13, 7]));
        let path = frame_path(dir.path(), 2);
        write_png_tagged(&path, &img, &job(16).tags(2)).unwrap();
        let whole = std::fs::read(&path).unwrap();
        // Cut inside the pixel data: the fingerprint before it is intact.
        let idat = whole.windows(4).position(|w| w == b"IDAT").unwrap();
        std::fs::write(&path, &whole[..idat + 10]).unwrap();
        assert!(
            read_png_tags(&path)
                .unwrap()
                .unwrap()
                .iter()
                .any(|(k, _)| k == FRAME_TAG)
        );
        assert_eq!(frame_status(dir.path(), 2, &job(16)).unwrap(), FrameStatus::Stale);
        // Missing its end chunk only.
        std::fs::write(&path, &whole[..whole.len() - 12]).unwrap();
        assert_eq!(frame_status(dir.path(), 2, &job(16)).unwrap(), FrameStatus::Stale);
        std::fs::write(&path, &whole).unwrap();
        assert_eq!(
            frame_status(dir.path(), 2, &job(16)).unwrap(),
            FrameStatus::Current
        );

        for name in [
            "frame_0002.png.partial-7-ab",
            "frame_0003.png.partial-8",
            "frame_0020.png",
        ] {
            std::fs::write(dir.path().join(name), b"x").unwrap();
        }
        assert_eq!(remove_leftovers(dir.path(), &[2, 4]).unwrap(), 1);
        let mut left: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        left.sort();
        assert_eq!(
            left,
            ["frame_0002.png", "frame_0003.png.partial-8", "frame_0020.png"]
        );
    }

    #[test]
    fn frames_of_another_job_are_found() {
        let dir = tempfile::tempdir().unwrap();
        let img = image::RgbImage::new(2, 2);
        let paths: Vec<_> = (1..=4).map(|i| frame_path(dir.path(), i)).collect();
        for (i, p) in paths.iter().enumerate() {
            let j = if i == 2 { job(32) } else { job(16) };
            write_png_tagged(p, &img, &j.tags(i as u64 + 1)).unwrap();
        }
        assert_eq!(frames_from_other_jobs(&paths).unwrap(), vec![2]);
    }

    #[test]
    fn frame_ranges_parse_inclusive_and_refuse_nonsense() {
        let r: FrameRange = "11..20".parse().unwrap();
        assert_eq!((r.first, r.last, r.len()), (11, 20, 10));
        assert_eq!(
            "3..=4".parse::<FrameRange>().unwrap(),
            FrameRange { first: 3, last: 4 }
        );
        assert_eq!(
            "7".parse::<FrameRange>().unwrap(),
            FrameRange { first: 7, last: 7 }
        );
        for bad in ["0..3", "5..4", "a..b", "", "1..", "-1..2"] {
            assert!(bad.parse::<FrameRange>().is_err(), "{bad}");
        }
        assert!(r.within(20).is_ok());
        assert!(r.within(19).unwrap_err().to_string().contains("only 19 frames"));
    }
}
