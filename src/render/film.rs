//! The film: linear RGB per pixel, and its two file forms: PNG (sRGB, 8 bits, for looking at)
//! and EXR (linear f32, the exact values, for comparing against a reference).

use std::io::Cursor;
use std::path::Path;

use image::{ImageFormat, Rgb32FImage, RgbImage};

use super::RenderError;

#[derive(Debug, Clone, PartialEq)]
pub struct Film {
    pub width: u32,
    pub height: u32,
    /// Linear RGB, row-major, top row first.
    pub pixels: Vec<[f32; 3]>,
}

/// The sRGB transfer curve (IEC 61966-2-1) of a linear value in [0, 1].
fn srgb_encode(x: f32) -> f32 {
    if x <= 0.003_130_8 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    }
}

impl Film {
    /// 8-bit sRGB, values above 1 clipped.
    pub fn to_srgb8(&self) -> RgbImage {
        RgbImage::from_fn(self.width, self.height, |x, y| {
            let p = self.pixels[(y * self.width + x) as usize];
            image::Rgb(p.map(|c| (srgb_encode(c.clamp(0.0, 1.0)) * 255.0 + 0.5) as u8))
        })
    }

    /// Writes `.png` (sRGB 8-bit) or `.exr` (linear f32), atomically.
    pub fn save(&self, path: &Path) -> Result<(), RenderError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        let mut bytes = Cursor::new(Vec::new());
        let encoded = match ext.as_deref() {
            Some("png") => self.to_srgb8().write_to(&mut bytes, ImageFormat::Png),
            Some("exr") => {
                let flat: Vec<f32> = self.pixels.iter().flatten().copied().collect();
                Rgb32FImage::from_raw(self.width, self.height, flat)
                    .expect("film size matches its pixels")
                    .write_to(&mut bytes, ImageFormat::OpenExr)
            }
            _ => return Err(RenderError::OutputFormat(path.display().to_string())),
        };
        encoded.map_err(|e| RenderError::Encode(path.display().to_string(), e.to_string()))?;
        crate::output::write_atomic(path, bytes.get_ref())
            .map_err(|e| RenderError::Write(path.display().to_string(), e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_of_black_mid_and_white() {
        let film = Film {
            width: 3,
            height: 1,
            pixels: vec![[0.0; 3], [0.214_041_14; 3], [2.0; 3]],
        };
        let img = film.to_srgb8();
        assert_eq!(img.get_pixel(0, 0).0, [0, 0, 0]);
        assert_eq!(img.get_pixel(1, 0).0, [128, 128, 128]);
        assert_eq!(img.get_pixel(2, 0).0, [255, 255, 255]);
    }

    #[test]
    fn exr_round_trips_exact_values_and_unknown_extension_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        let film = Film {
            width: 2,
            height: 1,
            pixels: vec![[0.1, 2.5, 1e-3], [7.0, 0.0, 0.3]],
        };
        let path = dir.path().join("f.exr");
        film.save(&path).unwrap();
        let back = image::open(&path).unwrap().into_rgb32f();
        assert_eq!(back.as_raw(), &vec![0.1, 2.5, 1e-3, 7.0, 0.0, 0.3]);
        assert!(matches!(
            film.save(&dir.path().join("f.jpg")),
            Err(RenderError::OutputFormat(_))
        ));
    }
}
