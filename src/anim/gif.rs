//! GIF assembly: one global 256-colour palette for the whole animation, optional Floyd–Steinberg
//! dithering, frame delays from the frame rate, looping forever.
//!
//! A GIF frame holds at most 256 colours. Choosing them per frame makes the palette jump from one
//! frame to the next, and smooth areas (a lit floor, the glow inside ice) visibly flicker. So the
//! palette is learnt once, by NeuQuant (Dekker 1994, a self-organising map, via `color_quant`), from
//! a sample of pixels drawn evenly from every frame, and every frame is mapped onto it.
//! Frames are read twice (once to sample, once to encode) rather than held in memory, so a long
//! high-resolution animation needs no more memory than one frame.

use std::borrow::Cow;
use std::io::Write;
use std::path::Path;

use color_quant::NeuQuant;
use image::RgbImage;

use super::AnimError;

/// How a GIF is assembled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GifOptions {
    /// Playback rate in frames per second.
    pub fps: f64,
    /// Floyd–Steinberg error diffusion: smoother gradients, but a grain that shimmers from frame
    /// to frame, so it is off by default.
    pub dither: bool,
}

/// How many pixels, over all frames together, NeuQuant learns the palette from.
const PALETTE_SAMPLE_PIXELS: usize = 1 << 18;
/// NeuQuant's sampling factor: 1 learns from every sample pixel (best, and fast enough at 2^18
/// pixels), 30 from one in 30.
const NEUQUANT_SAMPLE_FACTOR: i32 = 1;

/// The delay of every frame in centiseconds (GIF's unit). Delays are whole centiseconds, so frame
/// `i` ends at `round(100 (i+1) / fps)`: at 24 fps the delays mix 4 and 5 and the animation keeps
/// its true length instead of drifting to 25 fps.
pub fn frame_delays_cs(count: usize, fps: f64) -> Result<Vec<u16>, AnimError> {
    // Viewers show delays under 2 cs as 10 cs, and 65535 cs is the largest delay GIF can store.
    if !(0.01..=50.0).contains(&fps) {
        return Err(AnimError::Fps(fps));
    }
    let end = |i: usize| (100.0 * i as f64 / fps).round() as u64;
    Ok((0..count)
        .map(|i| (end(i + 1) - end(i)).min(u16::MAX as u64) as u16)
        .collect())
}

/// The global palette: 256 colours learnt from sample pixels of all frames.
pub struct Palette {
    quant: NeuQuant,
    rgb: Vec<u8>,
}

impl Palette {
    /// Learns a palette from RGBA sample pixels (4 bytes each).
    fn learn(rgba_samples: &[u8]) -> Palette {
        let quant = NeuQuant::new(NEUQUANT_SAMPLE_FACTOR, 256, rgba_samples);
        let rgb = quant.color_map_rgb();
        Palette { quant, rgb }
    }

    /// The palette as GIF stores it: 256 × (r, g, b).
    pub fn rgb(&self) -> &[u8] {
        &self.rgb
    }

    fn index_of(&self, rgb: [u8; 3]) -> u8 {
        self.quant.index_of(&[rgb[0], rgb[1], rgb[2], 255]) as u8
    }

    fn color(&self, index: u8) -> [f32; 3] {
        let i = 3 * index as usize;
        [self.rgb[i] as f32, self.rgb[i + 1] as f32, self.rgb[i + 2] as f32]
    }

    /// Palette indices of an image, each pixel mapped to its nearest palette colour.
    pub fn map(&self, img: &RgbImage) -> Vec<u8> {
        img.pixels().map(|p| self.index_of(p.0)).collect()
    }

    /// Palette indices of an image with Floyd–Steinberg error diffusion: the quantisation error
    /// of each pixel is passed on to its unvisited neighbours (7/16 right, 3/16 below left, 5/16
    /// below, 1/16 below right), so the local average colour is kept.
    pub fn map_dithered(&self, img: &RgbImage) -> Vec<u8> {
        let (w, h) = (img.width() as usize, img.height() as usize);
        let mut out = Vec::with_capacity(w * h);
        // Error carried into the current row and into the next one (one slot of padding each side).
        let mut row = vec![[0f32; 3]; w + 2];
        let mut next = vec![[0f32; 3]; w + 2];
        for y in 0..h {
            for x in 0..w {
                let p = img.get_pixel(x as u32, y as u32).0;
                let want: [f32; 3] = std::array::from_fn(|c| p[c] as f32 + row[x + 1][c]);
                let clamped = want.map(|v| v.clamp(0.0, 255.0).round() as u8);
                let index = self.index_of(clamped);
                let got = self.color(index);
                for c in 0..3 {
                    let err = want[c] - got[c];
                    row[x + 2][c] += err * 7.0 / 16.0;
                    next[x][c] += err * 3.0 / 16.0;
                    next[x + 1][c] += err * 5.0 / 16.0;
                    next[x + 2][c] += err * 1.0 / 16.0;
                }
                out.push(index);
            }
            std::mem::swap(&mut row, &mut next);
            next.fill([0.0; 3]);
        }
        out
    }
}

/// Pixels of `img` at evenly spread positions (the golden-ratio sequence, which does not alias
/// with the image width the way a fixed stride can), appended to `rgba` as RGBA.
fn sample_pixels(img: &RgbImage, count: usize, rgba: &mut Vec<u8>) {
    let n = (img.width() * img.height()) as usize;
    let pixels = img.as_raw();
    let golden = 0.618_033_988_749_894_9_f64;
    for j in 0..count.min(n) {
        let i = (((j as f64 + 0.5) * golden).fract() * n as f64) as usize;
        rgba.extend_from_slice(&pixels[3 * i..3 * i + 3]);
        rgba.push(255);
    }
}

/// Writes an animated GIF of `count` frames to `out`. `frame(i)` returns frame `i` (it is called
/// twice per frame: once to learn the palette, once to encode). All frames must have one size.
pub fn encode_gif<W: Write>(
    out: W,
    count: usize,
    mut frame: impl FnMut(usize) -> Result<RgbImage, AnimError>,
    options: &GifOptions,
) -> Result<(), AnimError> {
    if count == 0 {
        return Err(AnimError::Frames("no frames to put in the GIF".into()));
    }
    let delays = frame_delays_cs(count, options.fps)?;
    let first = frame(0)?;
    let (w, h) = first.dimensions();
    if w > u16::MAX as u32 || h > u16::MAX as u32 {
        return Err(AnimError::Frames(format!(
            "{w}x{h} frames are larger than GIF allows (65535x65535)"
        )));
    }

    let per_frame = PALETTE_SAMPLE_PIXELS.div_ceil(count).max(1);
    let mut samples = Vec::with_capacity(4 * per_frame * count);
    sample_pixels(&first, per_frame, &mut samples);
    for i in 1..count {
        let img = frame(i)?;
        check_size(&img, w, h, i)?;
        sample_pixels(&img, per_frame, &mut samples);
    }
    let palette = Palette::learn(&samples);
    drop(samples);

    let gif_err = |e: gif::EncodingError| AnimError::Frames(format!("GIF encoding failed: {e}"));
    let mut encoder = gif::Encoder::new(out, w as u16, h as u16, palette.rgb()).map_err(gif_err)?;
    encoder.set_repeat(gif::Repeat::Infinite).map_err(gif_err)?;
    for (i, delay) in delays.into_iter().enumerate() {
        let img = if i == 0 { first.clone() } else { frame(i)? };
        check_size(&img, w, h, i)?;
        let indices = if options.dither {
            palette.map_dithered(&img)
        } else {
            palette.map(&img)
        };
        let gif_frame = gif::Frame {
            width: w as u16,
            height: h as u16,
            delay,
            buffer: Cow::Owned(indices),
            // `None`: the frame uses the global palette; no frame carries a local one.
            palette: None,
            ..gif::Frame::default()
        };
        encoder.write_frame(&gif_frame).map_err(gif_err)?;
    }
    Ok(())
}

fn check_size(img: &RgbImage, w: u32, h: u32, i: usize) -> Result<(), AnimError> {
    if img.dimensions() != (w, h) {
        return Err(AnimError::Frames(format!(
            "frame {} is {}x{} but the first frame is {w}x{h}",
            i + 1,
            img.width(),
            img.height()
        )));
    }
    Ok(())
}

/// Reads an image file as 8-bit RGB (any format and bit depth the `image` crate reads).
pub fn read_rgb(path: &Path) -> Result<RgbImage, AnimError> {
    let to_err = |source| AnimError::Image {
        path: path.to_path_buf(),
        source,
    };
    Ok(image::ImageReader::open(path)
        .map_err(AnimError::io(path))?
        .decode()
        .map_err(to_err)?
        .to_rgb8())
}

/// Assembles the image files `frames` (in order) into the GIF `out`, written atomically.
pub fn write_gif(frames: &[impl AsRef<Path>], out: &Path, options: &GifOptions) -> Result<(), AnimError> {
    // The GIF is built in memory (it is small next to the frames), then written in one go.
    let mut bytes = Vec::new();
    encode_gif(
        &mut bytes,
        frames.len(),
        |i| read_rgb(frames[i].as_ref()),
        options,
    )?;
    crate::output::write_atomic(out, &bytes).map_err(AnimError::io(out))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delays_keep_the_true_length() {
        assert_eq!(frame_delays_cs(5, 25.0).unwrap(), vec![4; 5]);
        let d = frame_delays_cs(24, 24.0).unwrap();
        assert_eq!(d.iter().map(|&x| x as u32).sum::<u32>(), 100);
        assert!(d.iter().all(|&x| x == 4 || x == 5), "{d:?}");
        assert_eq!(frame_delays_cs(3, 10.0).unwrap(), vec![10, 10, 10]);
    }

    #[test]
    fn rates_gif_cannot_show_are_refused() {
        for fps in [0.0, -1.0, 60.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(frame_delays_cs(3, fps), Err(AnimError::Fps(_))), "{fps}");
        }
    }

    fn gradient(w: u32, h: u32) -> RgbImage {
        RgbImage::from_fn(w, h, |x, y| {
            image::Rgb([(x * 255 / (w - 1)) as u8, (y * 255 / (h - 1)) as u8, 96])
        })
    }

    fn mean_abs_error(img: &RgbImage, palette: &Palette, indices: &[u8]) -> f64 {
        img.pixels()
            .zip(indices)
            .map(|(p, &i)| {
                let c = palette.color(i);
                (0..3).map(|k| (p[k] as f64 - c[k] as f64).abs()).sum::<f64>() / 3.0
            })
            .sum::<f64>()
            / indices.len() as f64
    }

    #[test]
    fn a_learnt_palette_reproduces_a_gradient_closely() {
        let img = gradient(64, 64);
        let mut s = Vec::new();
        sample_pixels(&img, 64 * 64, &mut s);
        let palette = Palette::learn(&s);
        assert_eq!(palette.rgb().len(), 256 * 3);
        let err = mean_abs_error(&img, &palette, &palette.map(&img));
        // 4096 colours of a 2-D ramp into 256: at best a 16 x 16 grid of cells 16 levels wide,
        // a mean error of 4 in the two varying channels, 2.7 over all three. NeuQuant (sampling
        // factor 1) gets 4.1; a palette that missed the ramp would be off by tens.
        assert!(err < 5.0, "mean error {err}");
    }

    /// Mean over 8x8 blocks of |block average of the image − block average of the mapping|.
    fn block_average_error(img: &RgbImage, palette: &Palette, indices: &[u8]) -> f64 {
        let w = img.width() as usize;
        let (bw, bh) = (w / 8, img.height() as usize / 8);
        let mut total = 0.0;
        for by in 0..bh {
            for bx in 0..bw {
                for c in 0..3 {
                    let mut d = 0.0;
                    for y in 8 * by..8 * by + 8 {
                        for x in 8 * bx..8 * bx + 8 {
                            let got = palette.color(indices[y * w + x])[c] as f64;
                            d += img.get_pixel(x as u32, y as u32)[c] as f64 - got;
                        }
                    }
                    total += (d / 64.0).abs();
                }
            }
        }
        total / (3 * bw * bh) as f64
    }

    #[test]
    fn dithering_keeps_the_local_average_colour() {
        // A slow ramp in a region the palette covers coarsely: plain mapping makes bands whose
        // error does not average out over a block, error diffusion does.
        let img = RgbImage::from_fn(128, 64, |x, y| {
            image::Rgb([(96 + x / 2) as u8, (96 + y / 2) as u8, 96])
        });
        let mut s = Vec::new();
        sample_pixels(&gradient(64, 64), 64 * 64, &mut s);
        let palette = Palette::learn(&s);
        let plain = block_average_error(&img, &palette, &palette.map(&img));
        let dithered = block_average_error(&img, &palette, &palette.map_dithered(&img));
        assert!(dithered < 1.0, "dithered block error {dithered}");
        assert!(plain > 2.0 * dithered, "plain {plain}, dithered {dithered}");
    }

    #[test]
    fn encoded_gif_has_one_global_palette_and_loops() {
        let frames: Vec<RgbImage> = (0..4)
            .map(|k| RgbImage::from_fn(20, 10, |x, _| image::Rgb([(x * 10 + k * 20) as u8, 50, 0])))
            .collect();
        let mut bytes = Vec::new();
        let opts = GifOptions {
            fps: 20.0,
            dither: false,
        };
        encode_gif(&mut bytes, 4, |i| Ok(frames[i].clone()), &opts).unwrap();

        let mut dec_opts = gif::DecodeOptions::new();
        dec_opts.set_color_output(gif::ColorOutput::Indexed);
        let mut dec = dec_opts.read_info(bytes.as_slice()).unwrap();
        assert_eq!(dec.global_palette().map(|p| p.len()), Some(256 * 3));
        assert_eq!((dec.width(), dec.height()), (20, 10));
        let mut n = 0;
        while let Some(f) = dec.read_next_frame().unwrap() {
            assert!(f.palette.is_none(), "frame {n} has a local palette");
            assert_eq!(f.delay, 5);
            n += 1;
        }
        assert_eq!(n, 4);
        assert_eq!(dec.repeat(), gif::Repeat::Infinite);
    }

    #[test]
    fn frames_of_different_sizes_are_refused() {
        let a = RgbImage::new(4, 4);
        let b = RgbImage::new(5, 4);
        let opts = GifOptions {
            fps: 10.0,
            dither: false,
        };
        let err = encode_gif(
            Vec::new(),
            2,
            |i| Ok(if i == 0 { a.clone() } else { b.clone() }),
            &opts,
        )
        .unwrap_err();
        assert!(err.to_string().contains("frame 2 is 5x4"), "{err}");
    }
}
