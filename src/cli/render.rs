//! `icefall render SCENE.dae -o OUT.png|OUT.exr --spp 64 --size 320x180 [--max-depth 16]
//! [--materials FILE] [--seed 0] [--denoise] [--threads N]`: path traces one frame (and denoises it
//! on request). A scene without a camera
//! or lights gets the defaults `icefall sim` gives it (src/anim/defaults.rs).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, bail};
use indicatif::{ProgressBar, ProgressStyle};

use super::look_args::LookArgs;
use crate::anim::defaults::complete_still;
use crate::render::denoise::denoise;
use crate::render::{RenderSettings, Renderer};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The COLLADA scene (.dae)
    pub scene: PathBuf,
    /// Output image: .png (8-bit sRGB through the view transform) or .exr (linear f32)
    #[arg(short, long)]
    pub output: PathBuf,
    /// Samples per pixel
    #[arg(long, default_value_t = 64, value_parser = clap::value_parser!(u32).range(1..))]
    pub spp: u32,
    /// Film size WxH, or W alone (the height then follows the scene camera's aspect ratio)
    #[arg(long, default_value = "320x180", value_parser = parse_size)]
    pub size: Size,
    /// Longest path in vertices, as Mitsuba counts: 1 = emitters only, 2 = direct light
    #[arg(long, default_value_t = 16, value_parser = clap::value_parser!(u32).range(1..))]
    pub max_depth: u32,
    /// Material overrides (TOML); default: SCENE.materials.toml beside the scene, when present
    #[arg(long, value_name = "FILE")]
    pub materials: Option<PathBuf>,
    /// Seed of the sample sequence
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Firefly clamp: the largest channel value (linear radiance) of the light one sample gathers
    /// after its first bounce. Biased: the energy above it is lost (default: no clamp, unbiased)
    #[arg(long, value_name = "X", value_parser = parse_clamp)]
    pub clamp_indirect: Option<f32>,
    /// Light paths that trace caustics from the area lights through the glass onto the
    /// surfaces the camera sees (light tracing; unbiased), per camera sample: a number or a
    /// fraction, e.g. 1/64 (one light path per pixel at 64 spp); 0 leaves them to the path tracer
    #[arg(long, value_name = "R", default_value = "1/64", value_parser = parse_caustic_paths)]
    pub caustic_paths: f32,
    /// With light tracing on: do not guide the path tracer towards the caustics seen through the
    /// ice (by default light paths of their own teach it where that light comes from)
    #[arg(long)]
    pub no_caustic_guide: bool,
    /// Denoise the image (guided by the albedo, normals and depth the path tracer writes beside
    /// it); an EXR then holds the denoised linear image. Default: the unbiased path-traced image
    #[arg(long)]
    pub denoise: bool,
    /// Worker threads (default: all cores)
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub threads: Option<u32>,
    #[command(flatten)]
    pub look: LookArgs,
}

/// `--caustic-paths`: light paths per camera sample, a number or a fraction `A/B`, finite and at
/// least 0.
pub fn parse_caustic_paths(s: &str) -> Result<f32, String> {
    let value = match s.split_once('/') {
        Some((a, b)) => match (a.trim().parse::<f32>(), b.trim().parse::<f32>()) {
            (Ok(a), Ok(b)) if b > 0.0 => Some(a / b),
            _ => None,
        },
        None => s.trim().parse::<f32>().ok(),
    };
    match value {
        Some(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!(
            "'{s}' is not a number of light paths per camera sample (0 or more, e.g. 1/64)"
        )),
    }
}

/// `--clamp-indirect`: a positive radiance, or `inf` for no clamp.
pub fn parse_clamp(s: &str) -> Result<f32, String> {
    match s.trim().parse::<f32>() {
        Ok(v) if v > 0.0 => Ok(v),
        _ => Err(format!("'{s}' is not a positive number (or inf)")),
    }
}

/// `--size`: a width and optionally a height.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Size {
    pub width: u32,
    pub height: Option<u32>,
}

impl Size {
    /// The film height: the one given, else the width over the camera's aspect ratio.
    pub fn height_for(&self, aspect: f64) -> u32 {
        self.height
            .unwrap_or_else(|| ((self.width as f64 / aspect).round() as u32).max(1))
    }
}

pub fn parse_size(s: &str) -> Result<Size, String> {
    let dim = |t: &str| match t.trim().parse::<u32>() {
        Ok(v) if (1..=16384).contains(&v) => Ok(v),
        _ => Err(format!("'{t}' is not a size between 1 and 16384")),
    };
    match s.split_once(['x', 'X']) {
        Some((w, h)) => Ok(Size {
            width: dim(w)?,
            height: Some(dim(h)?),
        }),
        None => Ok(Size {
            width: dim(s)?,
            height: None,
        }),
    }
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let ext = args
        .output
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if !matches!(ext.as_deref(), Some("png" | "exr")) {
        bail!(
            "{}: unsupported output format (use .png or .exr)",
            args.output.display()
        );
    }
    let (mut scene, overridden) =
        super::load::scene_noting_overrides(&args.scene, args.materials.as_deref())?;
    // Pieces (closed meshes, as `icefall sim` picks them) without a material of their own
    // render as ice.
    if let Ok(pieces) = crate::sim::pieces::select(&scene, None, None)
        && let Some(ice) = crate::scene::ice_default::pieces_as_ice(&mut scene, &pieces, &overridden)
    {
        let file = args
            .materials
            .clone()
            .unwrap_or_else(|| crate::scene::overrides::beside(&args.scene));
        eprintln!("{}", ice.line(&scene.file, &file.display().to_string()));
    }
    // A bare scene (no camera or no lights) gets the defaults `icefall sim` gives it.
    if scene.camera.is_none() || scene.lights.is_empty() {
        let aspect = match args.size.height {
            Some(h) => args.size.width as f64 / h as f64,
            None => 16.0 / 9.0,
        };
        let (added, floor_z) = complete_still(&mut scene, aspect)
            .with_context(|| format!("{}: cannot add a default camera and lights", scene.file))?;
        for line in added.lines(&scene.file, floor_z) {
            eprintln!("{line}");
        }
    }
    let renderer =
        Renderer::new(&scene).with_context(|| format!("cannot render {}", args.scene.display()))?;
    let aspect = scene.camera.as_ref().map_or(16.0 / 9.0, |c| c.aspect_ratio);
    let height = args.size.height_for(aspect);
    let settings = RenderSettings {
        width: args.size.width,
        height,
        spp: args.spp,
        max_depth: args.max_depth,
        seed: args.seed,
        clamp_indirect: args.clamp_indirect.filter(|c| c.is_finite()),
        threads: args.threads.map(|t| t as usize),
        show_lamps: args.look.show_lamps,
        caustic_paths: args.caustic_paths,
        caustic_guide: !args.no_caustic_guide,
    };
    let total = settings.width as u64 * settings.height as u64 * settings.spp as u64;
    let bar = ProgressBar::new(total).with_style(
        ProgressStyle::with_template("{bar:40} {percent:>3}% {elapsed_precise} eta {eta}")
            .expect("valid progress template"),
    );
    let start = Instant::now();
    let film = if args.denoise {
        let (film, features) = renderer.render_with_features(&settings, &|done| bar.set_position(done));
        denoise(&film, &features)
    } else {
        renderer.render(&settings, &|done| bar.set_position(done))
    };
    let seconds = start.elapsed().as_secs_f64();
    bar.finish_and_clear();
    film.save_viewed(&args.output, &args.look.view_transform())?;
    println!(
        "rendered {}x{}, {} spp in {:.2} s ({:.2} Msamples/s)",
        settings.width,
        settings.height,
        settings.spp,
        seconds,
        total as f64 / seconds / 1e6
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_and_bad_ones_say_why() {
        assert_eq!(
            parse_size("320x180"),
            Ok(Size {
                width: 320,
                height: Some(180)
            })
        );
        assert_eq!(
            parse_size("640"),
            Ok(Size {
                width: 640,
                height: None
            })
        );
        assert!(parse_size("0x10").unwrap_err().contains("'0'"));
        assert!(parse_size("axb").is_err());
    }

    #[test]
    fn caustic_paths_take_numbers_and_fractions() {
        assert_eq!(parse_caustic_paths("1/64"), Ok(1.0 / 64.0));
        assert_eq!(parse_caustic_paths("0.5"), Ok(0.5));
        assert_eq!(parse_caustic_paths("0"), Ok(0.0));
        for bad in ["-1", "1/0", "inf", "nan", "a/4", "1/-2", ""] {
            assert!(parse_caustic_paths(bad).is_err(), "{bad}");
        }
    }
}
