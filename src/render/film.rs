//! The film: linear RGB per pixel, and its two file forms: PNG (8-bit sRGB through a view
//! transform, for looking at) and EXR (linear f32, the exact values, for comparing against a
//! reference).

use std::io::Cursor;
use std::path::Path;

use image::{ImageFormat, Rgb32FImage, RgbImage};

use super::RenderError;
use super::view::ViewTransform;

#[derive(Debug, Clone, PartialEq)]
pub struct Film {
    pub width: u32,
    pub height: u32,
    /// Linear RGB, row-major, top row first.
    pub pixels: Vec<[f32; 3]>,
}

impl Film {
    /// 8-bit sRGB, values above 1 clipped (the `standard` view at 0 EV).
    pub fn to_srgb8(&self) -> RgbImage {
        self.to_display8(&ViewTransform::STANDARD)
    }

    /// 8-bit sRGB through the view transform `view`.
    pub fn to_display8(&self, view: &ViewTransform) -> RgbImage {
        RgbImage::from_fn(self.width, self.height, |x, y| {
            image::Rgb(view.display8(self.pixels[(y * self.width + x) as usize]))
        })
    }

    /// Writes `.png` (sRGB 8-bit, values above 1 clipped) or `.exr` (linear f32), atomically.
    pub fn save(&self, path: &Path) -> Result<(), RenderError> {
        self.save_viewed(path, &ViewTransform::STANDARD)
    }

    /// Writes `.png` (8-bit, through the view transform `view`) or `.exr` (linear f32, no view
    /// transform), atomically.
    pub fn save_viewed(&self, path: &Path, view: &ViewTransform) -> Result<(), RenderError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        let mut bytes = Cursor::new(Vec::new());
        let encoded = match ext.as_deref() {
            Some("png") => self.to_display8(view).write_to(&mut bytes, ImageFormat::Png),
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
