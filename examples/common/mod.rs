//! What the denoiser examples share: a scene from the command line's words, ready to render.
#![allow(dead_code)]

use std::path::Path;

use icefall::render::RenderSettings;
use icefall::scene::Scene;

/// The scene at `scene` with the materials file `materials` (`-`: none) and a `WxH` size; a scene
/// without camera or lights gets `icefall render`'s defaults.
pub fn load(scene: &str, materials: &str, size: &str) -> anyhow::Result<(Scene, u32, u32)> {
    let materials = (materials != "-").then(|| Path::new(materials));
    let (w, h) = size.split_once('x').ok_or_else(|| anyhow::anyhow!("size WxH"))?;
    let (width, height): (u32, u32) = (w.parse()?, h.parse()?);
    let mut scene = icefall::scene::load(Path::new(scene), materials)?;
    if scene.camera.is_none() || scene.lights.is_empty() {
        icefall::anim::defaults::complete_still(&mut scene, f64::from(width) / f64::from(height))?;
    }
    Ok((scene, width, height))
}

/// The path tracer's settings for the studies: depth 16, no clamp, no light tracing.
pub fn settings(width: u32, height: u32, spp: u32, seed: u64, show_lamps: bool) -> RenderSettings {
    RenderSettings {
        width,
        height,
        spp,
        max_depth: 16,
        seed,
        clamp_indirect: None,
        threads: None,
        show_lamps,
        caustic_paths: 0.0,
        caustic_guide: true,
    }
}
