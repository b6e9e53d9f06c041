//! Error of the path tracer against its run time, over samples per pixel.
//!
//! Renders of the scene at `spp` samples (four seeds, errors averaged) are compared with a
//! reference render of the same scene at `reference_spp` (another seed, so they are independent)
//! by the relative mean squared error
//!
//!   relMSE = mean over pixels and channels of (x − r)² / (r² + ε),  ε = 0.01,
//!
//! which weighs dark and bright regions alike (ε keeps black pixels from dividing by zero). A
//! Monte Carlo estimator's variance falls as 1/spp, so relMSE should fall with slope −1 against
//! spp (and against time, which is proportional to spp). The reference's own noise adds about
//! `relMSE(spp) · spp / reference_spp`: keep `spp ≤ reference_spp / 16` for a bias under ~6 %.
//!
//! Each spp is measured twice: the plain path tracer (method `path-tracer`) and the path tracer
//! writing its feature images followed by the denoiser (`path-tracer+denoiser`, its time
//! including both), so the two curves of error against time show what the denoiser buys.
//! Denoised error falls more slowly than 1/spp: what is left is mostly the filter's bias.

use std::time::Instant;

use super::Run;
use crate::render::denoise::denoise;
use crate::render::{RenderError, RenderSettings, Renderer};
use crate::scene::Scene;

/// Mixed into the seed of the reference render.
const REFERENCE_SEED: u64 = 0x5eed_0f4e;

/// Independent renders (seeds) averaged per spp.
const RENDERS_PER_SPP: u64 = 4;

/// The method name of the denoised renders.
pub const DENOISED: &str = "path-tracer+denoiser";

/// The ε of the relative MSE.
pub const EPSILON: f64 = 0.01;

/// What to sweep.
#[derive(Debug, Clone)]
pub struct Sweep {
    pub width: u32,
    pub height: u32,
    pub max_depth: u32,
    pub seed: u64,
    pub spp: Vec<u32>,
    pub reference_spp: u32,
}

/// Relative MSE of `image` against `reference` (same size, linear RGB).
pub fn relative_mse(image: &[[f32; 3]], reference: &[[f32; 3]]) -> f64 {
    assert_eq!(image.len(), reference.len(), "images of different sizes");
    let sum: f64 = image
        .iter()
        .zip(reference)
        .flat_map(|(x, r)| x.iter().zip(r))
        .map(|(&x, &r)| {
            let (x, r) = (f64::from(x), f64::from(r));
            (x - r).powi(2) / (r * r + EPSILON)
        })
        .sum();
    sum / (3 * image.len().max(1)) as f64
}

/// Renders the scene at every spp of the sweep and at the reference spp: one `render` run per spp.
pub fn sweep(scene: &Scene, sweep: &Sweep) -> Result<Vec<Run>, RenderError> {
    let renderer = Renderer::new(scene)?;
    let settings = |spp, seed| RenderSettings {
        width: sweep.width,
        height: sweep.height,
        spp,
        max_depth: sweep.max_depth,
        clamp_indirect: None,
        seed,
        threads: None,
        show_lamps: true,
        // As `icefall render` does.
        caustic_paths: 1.0 / 64.0,
        caustic_guide: true,
    };
    // A different seed makes the reference independent of the renders it judges.
    let reference = renderer.render(
        &settings(sweep.reference_spp, sweep.seed ^ REFERENCE_SEED),
        &|_| {},
    );
    let mut runs = Vec::new();
    for denoised in [false, true] {
        for &spp in &sweep.spp {
            // The mean over a few independent renders: one image's relMSE is itself noisy when
            // a few caustic paths (fireflies) dominate it.
            let (mut seconds, mut error) = (0.0, 0.0);
            for k in 0..RENDERS_PER_SPP {
                let s = settings(spp, sweep.seed.wrapping_add(k));
                let t0 = Instant::now();
                let film = if denoised {
                    let (film, features) = renderer.render_with_features(&s, &|_| {});
                    denoise(&film, &features)
                } else {
                    renderer.render(&s, &|_| {})
                };
                seconds += t0.elapsed().as_secs_f64();
                error += relative_mse(&film.pixels, &reference.pixels);
            }
            let n = RENDERS_PER_SPP as f64;
            runs.push(Run {
                kind: "render",
                method: if denoised { DENOISED } else { "path-tracer" },
                dt_or_spp: f64::from(spp),
                wall_seconds: seconds / n,
                error: error / n,
            });
        }
    }
    Ok(runs)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_mse_of_known_images() {
        let reference = vec![[1.0, 0.0, 0.5]; 4];
        assert_eq!(relative_mse(&reference, &reference), 0.0);
        // +10 % everywhere: (0.1²/(1 + ε) + 0 + 0.05²/(0.25 + ε)) / 3.
        let brighter: Vec<[f32; 3]> = reference.iter().map(|p| p.map(|c| c * 1.1)).collect();
        let expected = (0.01 / 1.01 + 0.0025 / 0.26) / 3.0;
        assert!((relative_mse(&brighter, &reference) - expected).abs() < 1e-7);
    }

    /// Averages of n independent noisy samples: relMSE falls as 1/n.
    #[test]
    fn relative_mse_of_averaged_noise_falls_as_one_over_n() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let reference = vec![[0.5f32; 3]; 4000];
        let mut noisy = |n: u32| -> Vec<[f32; 3]> {
            (0..reference.len())
                .map(|_| {
                    [0; 3].map(|_| (0..n).map(|_| rng.random_range(0.0..1.0f32)).sum::<f32>() / n as f32)
                })
                .collect()
        };
        let (e4, e64) = (
            relative_mse(&noisy(4), &reference),
            relative_mse(&noisy(64), &reference),
        );
        // Uniform noise variance 1/12, divided by n, over (0.25 + 0.01): e4 ≈ 0.0801, e64 ≈ 0.0050.
        assert!((e4 / 0.0801 - 1.0).abs() < 0.05, "{e4}");
        assert!((e4 / e64 / 16.0 - 1.0).abs() < 0.1, "{}", e4 / e64);
    }
}
