//! The denoiser against Mitsuba 3 on the reference scenes (a Cornell box with a cracked ice cube
//! of smooth glass 1.31, glass/mirror/rough spheres, a cracked slab), 96×64 pixels at 16 spp,
//! against Mitsuba's 16384-spp images (tests/fixtures/reference). The filter's parameters were
//! chosen on icefall's own 2048-spp renders of benches/scenes/bench_cornell_ice.dae and
//! fractures/cube_cracked.dae, not on these (docs/performance.md says what was decided looking
//! at them).
//!
//! `issue_target` is issue 22's target: relMSE at most a fifth of the noisy image's, 16×16
//! blocks within 5 % at the 90th percentile and 2 % over the whole image. Measured: relMSE
//! ratios 0.181, 0.143, 0.131; blocks p90 2.7 %, 2.4 %, 3.8 % (the noisy images 2.7 %, 3.2 %,
//! 4.7 %); whole image 1.0 %, 0.14 %, 1.0 % (noisy 1.0 %, 0.24 %, 1.1 %). These are seed 1's:
//! over 16 seeds the ratios' medians are 0.09, 0.17, 0.16 and the worst 0.18, 0.24, 0.25, so
//! the target holds for most seeds, not all (tools/denoise_seeds.py). The per-scene tests
//! hold each scene to what it achieves, with a margin. A no-op filter fails the relMSE bounds,
//! one that blurs light across edges or loses the fireflies' energy the block bounds.
//!
//! At one sample per pixel the film has no variance of its own; the filter estimates it from
//! the neighbours (`one_sample_per_pixel`).
//!
//! `cargo test --release --test denoise -- --nocapture` prints the figures.

use std::path::{Path, PathBuf};

use icefall::render::denoise::{denoise, quality};
use icefall::render::{RenderSettings, Renderer};

const SPP: u32 = 16;

fn folder() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/reference")
}

/// (relMSE noisy, relMSE denoised, p90 block error denoised, overall error denoised, same for noisy)
fn study(name: &str, scene: &str, materials: &str) -> (f64, f64, f64, f64, f64, f64) {
    study_at(name, scene, materials, SPP)
}

/// [`study`] at `spp` samples per pixel.
fn study_at(name: &str, scene: &str, materials: &str, spp: u32) -> (f64, f64, f64, f64, f64, f64) {
    let dir = folder();
    let reference: Vec<[f32; 3]> = image::open(dir.join(format!("{name}.exr")))
        .expect("reference EXR")
        .into_rgb32f()
        .pixels()
        .map(|p| p.0)
        .collect();
    let scene = icefall::scene::load(&dir.join(scene), Some(&dir.join(materials))).expect("scene");
    let renderer = Renderer::new(&scene).expect("renderer");
    let settings = RenderSettings {
        width: 96,
        height: 64,
        spp,
        max_depth: 16,
        seed: 1,
        clamp_indirect: None,
        threads: None,
        // The references show the lamps, as Mitsuba does.
        show_lamps: true,
        caustic_paths: 0.0,
        caustic_guide: true,
    };
    let (film, features) = renderer.render_with_features(&settings, &|_| {});
    assert_eq!(film.pixels.len(), reference.len(), "{name}: size");
    let denoised = denoise(&film, &features);
    let blocks = |pixels: &[[f32; 3]]| {
        let e = quality::block_mean_errors(pixels, &reference, 96, 16);
        (quality::quantile(&e[..e.len() - 1], 0.9), e[e.len() - 1])
    };
    let (p90, overall) = blocks(&denoised.pixels);
    let (p90_noisy, overall_noisy) = blocks(&film.pixels);
    let row = (
        quality::relative_mse(&film.pixels, &reference),
        quality::relative_mse(&denoised.pixels, &reference),
        p90,
        overall,
        p90_noisy,
        overall_noisy,
    );
    println!(
        "{name} at {spp} spp: relMSE {:.5} -> {:.5} (ratio {:.3}); blocks p90 {:.2} % (noisy {:.2} %), overall {:.2} % (noisy {:.2} %)",
        row.0,
        row.1,
        row.1 / row.0,
        100.0 * row.2,
        100.0 * row.4,
        100.0 * row.3,
        100.0 * row.5
    );
    row
}

/// Checks one scene against bounds: the largest ratio of relMSEs, block error p90, overall error.
fn check_with(name: &str, scene: &str, materials: &str, bounds: (f64, f64, f64)) {
    let (noisy, denoised, p90, overall, _, _) = study(name, scene, materials);
    assert!(
        denoised <= noisy * bounds.0,
        "{name}: relMSE {denoised} is over {} of {noisy}",
        bounds.0
    );
    assert!(
        p90 <= bounds.1,
        "{name}: 90th-percentile block error {:.2} %",
        100.0 * p90
    );
    assert!(
        overall <= bounds.2,
        "{name}: overall error {:.2} %",
        100.0 * overall
    );
}

#[test]
fn issue_target() {
    for (name, scene, materials) in [
        (
            "cornell_cracked",
            "cornell_cracked.dae",
            "cornell_cracked.materials.toml",
        ),
        (
            "course_spheres",
            "course_spheres.dae",
            "course_spheres.materials.toml",
        ),
        ("slab_crack", "slab_coincident.dae", "slab.materials.toml"),
    ] {
        check_with(name, scene, materials, (0.2, 0.05, 0.02));
    }
}

#[test]
fn cornell_box_with_cracked_ice() {
    check_with(
        "cornell_cracked",
        "cornell_cracked.dae",
        "cornell_cracked.materials.toml",
        (0.2, 0.035, 0.013),
    );
}

#[test]
fn glass_mirror_and_rough_spheres() {
    check_with(
        "course_spheres",
        "course_spheres.dae",
        "course_spheres.materials.toml",
        (0.17, 0.03, 0.005),
    );
}

#[test]
fn cracked_slab() {
    check_with(
        "slab_crack",
        "slab_coincident.dae",
        "slab.materials.toml",
        (0.16, 0.045, 0.013),
    );
}

/// One sample per pixel (a quick preview, `--spp 1`): no pixel variance, so the filter estimates
/// it from the pixels around that see the same surface. Measured: relMSE ratio 0.071, whole
/// image 1.9 % off (the noisy one 1.5 %); without the estimate the filter took every
/// difference for an edge and returned the image unchanged (ratio 1).
#[test]
fn one_sample_per_pixel() {
    let (noisy, denoised, _, overall, _, _) = study_at(
        "cornell_cracked",
        "cornell_cracked.dae",
        "cornell_cracked.materials.toml",
        1,
    );
    assert!(denoised <= 0.2 * noisy, "relMSE {denoised} against {noisy}");
    assert!(overall <= 0.03, "overall error {:.2} %", 100.0 * overall);
}
