//! icefall against Mitsuba 3 on scenes that were never used to tune the renderer (Blender-made:
//! a Cornell box with a cracked ice cube, course-renderer style spheres of glass, mirror, rough
//! glass and rough copper, a cube with one coincident-face crack). The references are committed
//! EXRs rendered by `tools/mitsuba_reference.py` (tests/fixtures/reference/README.md), so no
//! Mitsuba is needed here.
//!
//! The films are compared as 16x16-pixel block means, channel by channel. Both sides are Monte
//! Carlo estimates with a measured standard error per block (icefall's from `BATCHES` renders with
//! different seeds, Mitsuba's stored beside its image), so each block must agree within
//! `Z` combined standard errors plus `REL` of the reference: noise alone fails this with a
//! probability of about 1e-6 per block, a real difference of a few percent does not pass it.
//! Where both have converged (relative standard error below 0.5 %) the blocks must also be within
//! 3 %, the "within a few percent". Over a scene, the median block differs by at most
//! 0.5 % and none by more than 2 %, and icefall's own noise is capped, so that a noisier renderer
//! cannot pass on a wider allowance. No pixel may be NaN or negative.
//!
//! `cargo test --release --test render_reference -- --ignored --nocapture` runs the same check at
//! 16 times the samples (about 16 times longer) and prints the per-scene table either way.

use std::path::{Path, PathBuf};

use icefall::render::{RenderSettings, Renderer};
use serde::Deserialize;

const BLOCK: usize = 16;
/// icefall's film is the mean of this many renders with different seeds; their per-pixel spread
/// gives its standard error.
const BATCHES: u32 = 4;
/// Standard errors allowed between the two block means.
const Z: f64 = 5.0;
/// Relative difference allowed beyond the noise: the two renderers differ in float rounding and
/// ray offsets; at high sample counts the measured block differences are a few 0.1 %.
const REL: f64 = 0.01;
/// Relative standard error under which a block counts as converged.
const CONVERGED: f64 = 0.005;
/// Largest relative difference of a converged block.
const CONVERGED_BOUND: f64 = 0.03;
/// The median and the largest relative difference of a block's mean (channels summed).
const MEDIAN_BOUND: f64 = 0.005;
const MAX_BOUND: f64 = 0.02;
/// icefall's relative standard error of a block mean (channels summed) at the test's sample count:
/// median and largest. Twice the noise (a roulette that kills paths too early) fails it.
const NOISE_MEDIAN_BOUND: f64 = 0.005;
const NOISE_MAX_BOUND: f64 = 0.02;

#[derive(Deserialize)]
struct Manifest {
    scene: Vec<Entry>,
}

#[derive(Deserialize)]
#[allow(dead_code)] // `mitsuba_scene` and `reference_spp` are for tools/mitsuba_reference.py
struct Entry {
    name: String,
    scene: String,
    mitsuba_scene: Option<String>,
    materials: String,
    width: u32,
    height: u32,
    max_depth: u32,
    reference_spp: u32,
}

fn folder() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/reference")
}

fn manifest() -> Manifest {
    let text = std::fs::read_to_string(folder().join("scenes.toml")).expect("scenes.toml");
    toml::from_str(&text).expect("scenes.toml parses")
}

/// An RGB image: width, height, pixels row-major (top row first).
struct Image {
    width: usize,
    height: usize,
    pixels: Vec<[f64; 3]>,
}

fn read_exr(path: &Path) -> Image {
    let img = image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgb32f();
    Image {
        width: img.width() as usize,
        height: img.height() as usize,
        pixels: img.pixels().map(|p| p.0.map(f64::from)).collect(),
    }
}

/// Per block and channel: the mean of `image` over the block.
fn block_means(image: &Image) -> Vec<[f64; 3]> {
    let (bw, bh) = (image.width / BLOCK, image.height / BLOCK);
    let mut out = vec![[0.0; 3]; bw * bh];
    for y in 0..bh * BLOCK {
        for x in 0..bw * BLOCK {
            let p = image.pixels[y * image.width + x];
            let b = &mut out[(y / BLOCK) * bw + x / BLOCK];
            for c in 0..3 {
                b[c] += p[c] / (BLOCK * BLOCK) as f64;
            }
        }
    }
    out
}

/// icefall's film of a scene (the mean of `BATCHES` renders) and the standard error of each
/// block mean: the per-pixel sample variances over the batches, divided by the batch count,
/// summed over the block's pixels and divided by the pixel count squared.
fn render_icefall(entry: &Entry, spp: u32, caustic_paths: f32) -> (Image, Vec<[f64; 3]>) {
    let dir = folder();
    let scene = icefall::scene::load(&dir.join(&entry.scene), Some(&dir.join(&entry.materials)))
        .unwrap_or_else(|e| panic!("{}: {e}", entry.scene));
    let renderer = Renderer::new(&scene).expect("renderer");
    let films: Vec<_> = (0..BATCHES)
        .map(|seed| {
            let s = RenderSettings {
                width: entry.width,
                height: entry.height,
                spp: spp / BATCHES,
                max_depth: entry.max_depth,
                clamp_indirect: None,
                seed: u64::from(seed) + 1,
                threads: None,
                show_lamps: true,
                caustic_paths,
                caustic_guide: true,
            };
            renderer.render(&s, &|_| {})
        })
        .collect();
    let (w, h) = (entry.width as usize, entry.height as usize);
    let k = f64::from(BATCHES);
    let mut mean = vec![[0.0; 3]; w * h];
    let mut var_of_mean = vec![[0.0; 3]; w * h];
    for i in 0..w * h {
        for c in 0..3 {
            let values: Vec<f64> = films.iter().map(|f| f64::from(f.pixels[i][c])).collect();
            let m = values.iter().sum::<f64>() / k;
            let s2 = values.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (k - 1.0);
            mean[i][c] = m;
            var_of_mean[i][c] = s2 / k;
        }
    }
    let film = Image {
        width: w,
        height: h,
        pixels: mean,
    };
    let var_blocks = block_means(&Image {
        width: w,
        height: h,
        pixels: var_of_mean,
    });
    // block_means divides by the pixel count once; the variance of a mean needs it twice.
    let pixels = (BLOCK * BLOCK) as f64;
    let stderr = var_blocks
        .iter()
        .map(|v| v.map(|x| (x / pixels).sqrt()))
        .collect();
    (film, stderr)
}

/// Compares one scene; returns its table row (median and max relative block difference, the
/// fraction of blocks within 3 %, the largest difference in standard errors).
fn compare(entry: &Entry, spp: u32, caustic_paths: f32) -> String {
    let dir = folder();
    let reference = read_exr(&dir.join(format!("{}.exr", entry.name)));
    let ref_err = read_exr(&dir.join(format!("{}.stderr.exr", entry.name)));
    assert_eq!(
        (reference.width, reference.height),
        (entry.width as usize, entry.height as usize),
        "{}: the reference has another size than scenes.toml says",
        entry.name
    );
    let (ours, our_err) = render_icefall(entry, spp, caustic_paths);
    assert!(
        ours.pixels.iter().flatten().all(|v| v.is_finite() && *v >= 0.0),
        "{}: NaN or negative pixel",
        entry.name
    );
    let (ref_blocks, our_blocks) = (block_means(&reference), block_means(&ours));
    assert_eq!(
        ref_err.pixels.len(),
        ref_blocks.len(),
        "{}: stderr blocks",
        entry.name
    );
    let bw = reference.width / BLOCK;
    let mut rel = Vec::new();
    let mut noise = Vec::new();
    let mut worst_z = 0.0f64;
    let mut failures = Vec::new();
    for (b, (r, o)) in ref_blocks.iter().zip(&our_blocks).enumerate() {
        for c in 0..3 {
            let (se_r, se_o) = (ref_err.pixels[b][c], our_err[b][c]);
            let sigma = (se_r * se_r + se_o * se_o).sqrt();
            let diff = (o[c] - r[c]).abs();
            let tol = Z * sigma + REL * r[c] + 1e-6;
            worst_z = worst_z.max(diff / sigma.max(1e-12));
            let converged = se_r < CONVERGED * r[c] && se_o < CONVERGED * o[c];
            let bound = if converged {
                tol.min(CONVERGED_BOUND * r[c])
            } else {
                tol
            };
            if diff > bound {
                failures.push(format!(
                    "block ({}, {}) channel {c}: icefall {:.5} ± {se_o:.5}, Mitsuba {:.5} ± {se_r:.5} \
                     (difference {:.2} %, allowed {:.2} %)",
                    b % bw,
                    b / bw,
                    o[c],
                    r[c],
                    100.0 * diff / r[c],
                    100.0 * bound / r[c]
                ));
            }
        }
        let (mo, mr) = (o.iter().sum::<f64>(), r.iter().sum::<f64>());
        rel.push((mo - mr).abs() / mr.max(1e-9));
        let se_o = our_err[b].iter().map(|s| s * s).sum::<f64>().sqrt();
        noise.push(se_o / mo.max(1e-9));
    }
    assert!(
        failures.is_empty(),
        "{}: icefall ({spp} spp) and Mitsuba disagree:\n{}",
        entry.name,
        failures.join("\n")
    );
    rel.sort_by(f64::total_cmp);
    noise.sort_by(f64::total_cmp);
    let (median, max) = (rel[rel.len() / 2], rel[rel.len() - 1]);
    let (noise_median, noise_max) = (noise[noise.len() / 2], noise[noise.len() - 1]);
    // What the README states: the blocks agree to 0.5 % (median) and 2 % at most, and icefall's
    // own noise is small enough that the `Z`-sigma allowance above cannot hide such a difference.
    assert!(
        median <= MEDIAN_BOUND && max <= MAX_BOUND,
        "{}: block differences median {:.2} %, max {:.2} % (allowed {:.1} % and {:.1} %)",
        entry.name,
        100.0 * median,
        100.0 * max,
        100.0 * MEDIAN_BOUND,
        100.0 * MAX_BOUND
    );
    assert!(
        noise_median <= NOISE_MEDIAN_BOUND && noise_max <= NOISE_MAX_BOUND,
        "{}: icefall's block standard error median {:.2} %, max {:.2} % (allowed {:.1} % and {:.1} %)",
        entry.name,
        100.0 * noise_median,
        100.0 * noise_max,
        100.0 * NOISE_MEDIAN_BOUND,
        100.0 * NOISE_MAX_BOUND
    );
    format!(
        "{:<16} blocks {:>3}  median {:.2} %  max {:.2} %  within 3 %: {:.0} %  worst {:.1} sigma  \
         noise median {:.2} %",
        entry.name,
        rel.len(),
        100.0 * median,
        100.0 * max,
        100.0 * rel.iter().filter(|&&r| r <= 0.03).count() as f64 / rel.len() as f64,
        worst_z,
        100.0 * noise_median
    )
}

/// Both ways of rendering caustics: the path tracer alone, and with light tracing (the default
/// of the command line, one light path per 64 camera samples).
fn compare_all(spp: u32) {
    for entry in manifest().scene {
        for caustic_paths in [0.0, 1.0 / 64.0] {
            println!(
                "{} (caustic paths {caustic_paths})",
                compare(&entry, spp, caustic_paths)
            );
        }
    }
}

#[test]
fn icefall_agrees_with_mitsuba_on_unseen_scenes() {
    compare_all(512);
}

#[test]
#[ignore = "about 16 times longer: run with --ignored"]
fn icefall_agrees_with_mitsuba_on_unseen_scenes_at_high_spp() {
    compare_all(8192);
}
