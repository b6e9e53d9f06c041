//! How much the denoiser removes, and what it costs, on one scene:
//!
//! `cargo run --release --example denoise_study -- SCENE.dae MATERIALS.toml WxH SPP REF_SPP REF.exr`
//!
//! renders SCENE at SPP samples per pixel with and without the feature images, denoises it, and
//! compares both with a reference at REF_SPP (read from REF.exr if it exists, else rendered with
//! another seed and written there). Prints the render and denoise times, the relative MSE of the
//! noisy and the denoised image, and the 16×16 block-mean errors (90th percentile and overall).
//! MATERIALS may be `-` (none). A scene without camera or lights gets `icefall render`'s defaults.

mod common;

use std::path::Path;
use std::time::Instant;

use icefall::render::denoise::{denoise, quality};
use icefall::render::{Film, Renderer};

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [scene, materials, size, spp, ref_spp, ref_path] = args.as_slice() else {
        anyhow::bail!("usage: denoise_study SCENE.dae MATERIALS.toml|- WxH SPP REF_SPP REF.exr");
    };
    let (scene, width, height) = common::load(scene, materials, size)?;
    let renderer = Renderer::new(&scene)?;
    let settings = |spp, seed| common::settings(width, height, spp, seed, true);
    let reference = if Path::new(ref_path).exists() {
        let img = image::open(ref_path)?.into_rgb32f();
        img.pixels().map(|p| p.0).collect::<Vec<_>>()
    } else {
        let t = Instant::now();
        let film = renderer.render(&settings(ref_spp.parse()?, 0x5eed_0f4e), &|_| {});
        film.save(Path::new(ref_path))?;
        eprintln!("reference: {:.1} s", t.elapsed().as_secs_f64());
        film.pixels
    };
    let spp: u32 = spp.parse()?;
    let t = Instant::now();
    let plain = renderer.render(&settings(spp, 1), &|_| {});
    let t_plain = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let (film, features) = renderer.render_with_features(&settings(spp, 1), &|_| {});
    let t_features = t.elapsed().as_secs_f64();
    assert_eq!(plain, film, "the film with features differs from the plain one");
    let t = Instant::now();
    let denoised = denoise(&film, &features);
    let t_denoise = t.elapsed().as_secs_f64();
    let report = |name: &str, f: &Film| {
        let e = quality::block_mean_errors(&f.pixels, &reference, width as usize, 16);
        let (blocks, overall) = e.split_at(e.len() - 1);
        println!(
            "{name:>9}: relMSE {:.5}  block error p90 {:.2} %  max {:.2} %  overall {:.2} %",
            quality::relative_mse(&f.pixels, &reference),
            100.0 * quality::quantile(blocks, 0.9),
            100.0 * quality::quantile(blocks, 1.0),
            100.0 * overall[0]
        );
    };
    println!(
        "{width}x{height} {spp} spp: render {t_plain:.2} s, with features {t_features:.2} s, denoise {t_denoise:.3} s"
    );
    report("noisy", &film);
    report("denoised", &denoised);
    println!(
        "ratio {:.3}",
        quality::relative_mse(&denoised.pixels, &reference) / quality::relative_mse(&film.pixels, &reference)
    );
    if let Ok(out) = std::env::var("DENOISE_STUDY_PNG") {
        denoised.save(Path::new(&format!("{out}_denoised.png")))?;
        film.save(Path::new(&format!("{out}_noisy.png")))?;
    }
    Ok(())
}
