//! Frame files: their names (`frame_0001.png`, numbered from 1), finding a numbered sequence in a
//! folder, and PNGs that carry text tags (the fingerprint that lets a rerun keep a frame).

use std::path::{Path, PathBuf};

use image::RgbImage;

use super::AnimError;

/// The file name of frame `index` (1-based): `frame_0001.png`.
pub fn frame_file_name(index: u64) -> String {
    format!("frame_{index:04}.png")
}

pub fn frame_path(dir: &Path, index: u64) -> PathBuf {
    dir.join(frame_file_name(index))
}

/// Splits `frame_0012.png` into ("frame_", 12, 4 digits); `None` for a name that is not a
/// numbered PNG.
fn split_numbered(name: &str) -> Option<(&str, u64, usize)> {
    let stem = name.strip_suffix(".png").or_else(|| name.strip_suffix(".PNG"))?;
    let digits = stem.len() - stem.trim_end_matches(|c: char| c.is_ascii_digit()).len();
    if digits == 0 || stem.starts_with('.') {
        return None;
    }
    let prefix = &stem[..stem.len() - digits];
    Some((prefix, stem[prefix.len()..].parse().ok()?, digits))
}

/// The numbered PNGs of a folder (`frame_0001.png`, `0001.png`, …) in numeric order. They must
/// form one sequence: one name prefix and no gap, so a slice of a job array that did not finish
/// is caught instead of silently skipped.
pub fn numbered_frames(dir: &Path) -> Result<Vec<PathBuf>, AnimError> {
    let mut found: Vec<(u64, String, String, usize)> = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(AnimError::io(dir))? {
        let name = entry.map_err(AnimError::io(dir))?.file_name();
        let Some(name) = name.to_str() else { continue };
        if let Some((prefix, number, digits)) = split_numbered(name) {
            found.push((number, prefix.to_string(), name.to_string(), digits));
        }
    }
    if found.is_empty() {
        return Err(AnimError::Frames(format!(
            "{}: no numbered PNG frames (frame_0001.png, …)",
            dir.display()
        )));
    }
    found.sort();
    let (first, prefix, _, digits) = found[0].clone();
    if let Some(other) = found.iter().find(|f| f.1 != prefix) {
        return Err(AnimError::Frames(format!(
            "{}: two frame sequences in one folder ({} and {})",
            dir.display(),
            found[0].2,
            other.2
        )));
    }
    for (k, f) in found.iter().enumerate() {
        let expected = first + k as u64;
        if f.0 != expected {
            return Err(AnimError::Frames(format!(
                "{}: {prefix}{expected:0digits$}.png is missing (the frames run from {} to {})",
                dir.display(),
                found[0].2,
                found.last().map_or("", |l| l.2.as_str())
            )));
        }
    }
    Ok(found.into_iter().map(|f| dir.join(f.2)).collect())
}

/// Writes an 8-bit RGB PNG with text chunks `tags` (keyword, text), atomically.
pub fn write_png_tagged(path: &Path, img: &RgbImage, tags: &[(&str, String)]) -> Result<(), AnimError> {
    let encode = |w: &mut std::io::BufWriter<std::fs::File>| -> Result<(), png::EncodingError> {
        let mut enc = png::Encoder::new(w, img.width(), img.height());
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        for (keyword, text) in tags {
            enc.add_text_chunk(keyword.to_string(), text.clone())?;
        }
        let mut writer = enc.write_header()?;
        writer.write_image_data(img.as_raw())?;
        writer.finish()
    };
    crate::output::write_atomic_with(path, |w| encode(w).map_err(std::io::Error::other))
        .map_err(AnimError::io(path))
}

/// The text chunks of a PNG, read from its header only (no pixel decoding); `None` when the file
/// does not exist.
pub fn read_png_tags(path: &Path) -> Result<Option<Vec<(String, String)>>, AnimError> {
    let file = match std::fs::File::open(path) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(AnimError::io(path)(e)),
    };
    let reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .map_err(|source| AnimError::Png {
            path: path.to_path_buf(),
            source,
        })?;
    Ok(Some(
        reader
            .info()
            .uncompressed_latin1_text
            .iter()
            .map(|t| (t.keyword.clone(), t.text.clone()))
            .collect(),
    ))
}

/// Decodes the whole PNG, pixels and all chunks up to its end: a file cut short (a node that died
/// while its file system had not yet stored the data) fails here even when its header and text
/// chunks, which come first, are whole.
pub fn check_png_whole(path: &Path) -> Result<(), AnimError> {
    let png_err = |source| AnimError::Png {
        path: path.to_path_buf(),
        source,
    };
    let file = std::fs::File::open(path).map_err(AnimError::io(path))?;
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .map_err(png_err)?;
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| AnimError::Frames(format!("{}: the PNG is too large to decode", path.display())))?;
    let mut pixels = vec![0; size];
    reader.next_frame(&mut pixels).map_err(png_err)?;
    reader.finish().map_err(png_err)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_numbered_from_one_with_four_digits() {
        assert_eq!(frame_file_name(1), "frame_0001.png");
        assert_eq!(frame_file_name(12345), "frame_12345.png");
        assert_eq!(split_numbered("frame_0012.png"), Some(("frame_", 12, 4)));
        assert_eq!(split_numbered("0007.png"), Some(("", 7, 4)));
        assert_eq!(split_numbered("preview.png"), None);
        assert_eq!(split_numbered("frame_0001.png.partial-12"), None);
    }

    #[test]
    fn sequences_sort_numerically_and_gaps_are_named() {
        let dir = tempfile::tempdir().unwrap();
        let img = RgbImage::new(2, 2);
        for i in 9998..=10001 {
            write_png_tagged(&frame_path(dir.path(), i), &img, &[]).unwrap();
        }
        std::fs::write(dir.path().join("notes.txt"), "x").unwrap();
        let names: Vec<_> = numbered_frames(dir.path())
            .unwrap()
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        assert_eq!(
            names,
            [
                "frame_9998.png",
                "frame_9999.png",
                "frame_10000.png",
                "frame_10001.png"
            ]
        );

        std::fs::remove_file(frame_path(dir.path(), 9999)).unwrap();
        let err = numbered_frames(dir.path()).unwrap_err().to_string();
        assert!(err.contains("frame_9999.png is missing"), "{err}");
    }

    #[test]
    fn tags_round_trip_and_a_missing_file_has_none() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.png");
        assert_eq!(read_png_tags(&p).unwrap(), None);
        let img = RgbImage::from_pixel(3, 2, image::Rgb([1, 2, 3]));
        write_png_tagged(&p, &img, &[("icefall-frame", "abc123".into())]).unwrap();
        assert_eq!(
            read_png_tags(&p).unwrap(),
            Some(vec![("icefall-frame".to_string(), "abc123".to_string())])
        );
        assert_eq!(image::open(&p).unwrap().to_rgb8(), img);
    }
}
