//! Dumps noisy films, their features and the denoiser's output (raw little-endian f32) for study
//! outside Rust:
//!
//! `cargo run --release --example denoise_dump -- SCENE MATERIALS|- WxH SPP SEEDS HI_SPP OUT [REF.exr]`
//!
//! writes OUT_SPP.bin (per seed 1..=SEEDS: film, albedo, normal (3 each), distance (1),
//! variance (3), denoised (3) floats per pixel, each image whole in turn), OUT_hi.bin (a HI_SPP
//! render with another seed, if HI_SPP > 0) and OUT_ref.bin (REF.exr's pixels, if given).

mod common;
use std::io::Write;

use icefall::render::Renderer;
use icefall::render::denoise::denoise;

fn put(out: &mut Vec<u8>, v: impl IntoIterator<Item = f32>) {
    for x in v {
        out.extend_from_slice(&x.to_le_bytes());
    }
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [scene, materials, size, spp, seeds, hi_spp, out, rest @ ..] = args.as_slice() else {
        anyhow::bail!("usage: denoise_dump SCENE MATERIALS|- WxH SPP SEEDS HI_SPP OUT [REF.exr]");
    };
    let (scene, width, height) = common::load(scene, materials, size)?;
    let (spp, seeds, hi_spp): (u32, u64, u32) = (spp.parse()?, seeds.parse()?, hi_spp.parse()?);
    let renderer = Renderer::new(&scene)?;
    let settings = |spp, seed| common::settings(width, height, spp, seed, true);
    let write = |suffix: &str, bytes: &[u8]| -> anyhow::Result<()> {
        std::fs::File::create(format!("{out}_{suffix}.bin"))?.write_all(bytes)?;
        Ok(())
    };
    if let Some(reference) = rest.first() {
        let mut r = Vec::new();
        put(
            &mut r,
            image::open(reference)?.into_rgb32f().pixels().flat_map(|p| p.0),
        );
        write("ref", &r)?;
    }
    if seeds > 0 {
        let mut bytes = Vec::new();
        for seed in 1..=seeds {
            let (film, f) = renderer.render_with_features(&settings(spp, seed), &|_| {});
            let d = denoise(&film, &f);
            put(&mut bytes, film.pixels.iter().flatten().copied());
            put(&mut bytes, f.albedo.iter().flatten().copied());
            put(&mut bytes, f.normal.iter().flatten().copied());
            put(&mut bytes, f.distance.iter().copied());
            put(&mut bytes, f.variance.iter().flatten().copied());
            put(&mut bytes, d.pixels.iter().flatten().copied());
        }
        write(&spp.to_string(), &bytes)?;
    }
    if hi_spp > 0 {
        let film = renderer.render(&settings(hi_spp, 0xabc), &|_| {});
        let mut bytes = Vec::new();
        put(&mut bytes, film.pixels.iter().flatten().copied());
        write("hi", &bytes)?;
    }
    Ok(())
}
