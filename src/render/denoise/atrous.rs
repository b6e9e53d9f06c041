//! The à-trous passes. Pass i averages each pixel with the 5×5 pixels around it spaced 2^i apart,
//! weighted by the B3-spline kernel (1, 4, 6, 4, 1)/16 in each axis times three edge-stopping
//! weights (SVGF, Schied et al. 2017, section 4.3):
//!
//! - normal: max(0, n_p·n_q)^σn, so surfaces facing other ways are not mixed;
//! - distance: exp(−|z_p − z_q| / (σz |∇z_p·(p − q)| + ε)), so a surface is not mixed with one
//!   behind it (the expected change of z along the surface, from its gradient, is allowed);
//! - colour: exp(−|l_p − l_q| / (σl √min(Var(l_p), Var(l_q)) + ε)), where l is luminance and Var
//!   its variance (prefiltered over 3×3 pixels): a difference of a few standard deviations of
//!   noise is noise, a larger one is an edge in the light. SVGF uses Var(l_p) alone; the smaller
//!   of the two makes the weight symmetric, so the filter moves no light on the whole.
//!
//! The colour is first divided by the albedo (what is filtered is the light arriving, smoother
//! than the colour) and multiplied back after the passes. After each pass the variance image is
//! filtered with the squared weights, as the variance of a weighted mean is, so the colour weight
//! tightens as the noise goes away.

use rayon::prelude::*;

use crate::render::features::Features;
use crate::render::film::Film;

/// The filter's parameters (SVGF's defaults for σ).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// Number of passes (the footprint is 4·(2^passes − 1) + 1 pixels across).
    pub passes: u32,
    pub sigma_normal: f32,
    pub sigma_distance: f32,
    pub sigma_colour: f32,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            passes: 5,
            sigma_normal: 128.0,
            sigma_distance: 1.0,
            sigma_colour: 4.0,
        }
    }
}

/// The B3-spline kernel's weights at offsets −2..=2.
const KERNEL: [f32; 5] = [1.0 / 16.0, 1.0 / 4.0, 3.0 / 8.0, 1.0 / 4.0, 1.0 / 16.0];

/// Albedo below this is taken as this when dividing it out (a black surface has no light to
/// filter; its colour is kept as it is, up to this scale).
const MIN_ALBEDO: f32 = 0.01;

fn luminance(c: [f32; 3]) -> f32 {
    0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
}

/// Per-pixel guides that do not change between passes.
struct Guides {
    w: usize,
    h: usize,
    /// Unit normal, or zero where the pixel's paths met no non-specular surface.
    normal: Vec<[f32; 3]>,
    distance: Vec<f32>,
    /// |∂z/∂x|, |∂z/∂y|: the smaller of the one-sided differences, so that a silhouette beside
    /// the pixel does not count as the surface's slope.
    gradient: Vec<[f32; 2]>,
}

impl Guides {
    fn new(features: &Features) -> Guides {
        let (w, h) = (features.width as usize, features.height as usize);
        let normal = features
            .normal
            .iter()
            .map(|n| {
                let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
                if len < 0.1 { [0.0; 3] } else { n.map(|c| c / len) }
            })
            .collect();
        let z = &features.distance;
        let one_sided = |a: Option<f32>, m: f32, b: Option<f32>| match (a, b) {
            (Some(a), Some(b)) => (m - a).abs().min((b - m).abs()),
            (Some(a), None) => (m - a).abs(),
            (None, Some(b)) => (b - m).abs(),
            (None, None) => 0.0,
        };
        let gradient = (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                let gx = one_sided((x > 0).then(|| z[i - 1]), z[i], (x + 1 < w).then(|| z[i + 1]));
                let gy = one_sided((y > 0).then(|| z[i - w]), z[i], (y + 1 < h).then(|| z[i + w]));
                [gx, gy]
            })
            .collect();
        Guides {
            w,
            h,
            normal,
            distance: z.clone(),
            gradient,
        }
    }

    /// The normal and distance weights of q seen from p, q at pixel offset (dx, dy).
    #[inline]
    fn geometry_weight(&self, p: usize, q: usize, dx: f32, dy: f32, params: &Params) -> f32 {
        let (np, nq) = (self.normal[p], self.normal[q]);
        let p_none = np == [0.0; 3];
        let q_none = nq == [0.0; 3];
        if p_none || q_none {
            // Pixels that met no surface are only mixed with each other.
            return if p_none && q_none { 1.0 } else { 0.0 };
        }
        let cos = (np[0] * nq[0] + np[1] * nq[1] + np[2] * nq[2]).max(0.0);
        let w_normal = cos.powf(params.sigma_normal);
        let (gp, gq) = (self.gradient[p], self.gradient[q]);
        let expected = (gp[0].max(gq[0]) * dx).abs() + (gp[1].max(gq[1]) * dy).abs();
        let dz = (self.distance[p] - self.distance[q]).abs();
        // ε relative to the distance: a flat surface facing the camera has zero gradient.
        let eps = 1e-3 * self.distance[p].abs().max(self.distance[q].abs()) + 1e-6;
        w_normal * (-dz / (params.sigma_distance * expected + eps)).exp()
    }
}

/// One pixel's colour (albedo divided out) and the variance of its luminance.
#[derive(Debug, Clone, Copy)]
struct Sample {
    light: [f32; 3],
    variance: f32,
}

/// The 3×3 Gaussian (1 2 1)/4 in each axis of the variance image, clipped at the borders: a
/// steadier estimate of each pixel's variance than its own.
fn prefiltered_variance(s: &[Sample], w: usize, h: usize) -> Vec<f32> {
    let k = [0.25f32, 0.5, 0.25];
    (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as i64, (i / w) as i64);
            let (mut sum, mut wsum) = (0.0f32, 0.0f32);
            for (j, ky) in k.iter().enumerate() {
                for (m, kx) in k.iter().enumerate() {
                    let (qx, qy) = (x + m as i64 - 1, y + j as i64 - 1);
                    if qx < 0 || qy < 0 || qx >= w as i64 || qy >= h as i64 {
                        continue;
                    }
                    sum += kx * ky * s[qy as usize * w + qx as usize].variance;
                    wsum += kx * ky;
                }
            }
            sum / wsum
        })
        .collect()
}

/// One à-trous pass with hole spacing `step`.
fn pass(input: &[Sample], guides: &Guides, step: usize, params: &Params) -> Vec<Sample> {
    let (w, h) = (guides.w, guides.h);
    let mut out = vec![
        Sample {
            light: [0.0; 3],
            variance: 0.0
        };
        w * h
    ];
    let var = prefiltered_variance(input, w, h);
    out.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
        for (x, o) in row.iter_mut().enumerate() {
            let p = y * w + x;
            let sp = input[p];
            let lp = luminance(sp.light);
            let (mut sum, mut wsum, mut var_sum) = ([0.0f32; 3], 0.0f32, 0.0f32);
            for (j, ky) in KERNEL.iter().enumerate() {
                let qy = y as i64 + (j as i64 - 2) * step as i64;
                if qy < 0 || qy >= h as i64 {
                    continue;
                }
                for (m, kx) in KERNEL.iter().enumerate() {
                    let qx = x as i64 + (m as i64 - 2) * step as i64;
                    if qx < 0 || qx >= w as i64 {
                        continue;
                    }
                    let q = qy as usize * w + qx as usize;
                    let sq = input[q];
                    let weight = if q == p {
                        kx * ky
                    } else {
                        let (dx, dy) = ((qx - x as i64) as f32, (qy - y as i64) as f32);
                        // The smaller of the two pixels' noise: the weight is the same seen from p
                        // or from q, so light taken from one pixel is given back by the other, and
                        // a firefly (a pixel far noisier than its neighbours) is neither spread
                        // over them (which raises the error of the dark pixels around it) nor
                        // averaged away alone (which loses its energy).
                        let dl = (lp - luminance(sq.light)).abs();
                        let sigma_l = params.sigma_colour * var[p].min(var[q]).sqrt() + 1e-6;
                        kx * ky * guides.geometry_weight(p, q, dx, dy, params) * (-dl / sigma_l).exp()
                    };
                    for (s, l) in sum.iter_mut().zip(sq.light) {
                        *s += weight * l;
                    }
                    wsum += weight;
                    var_sum += weight * weight * sq.variance;
                }
            }
            // wsum ≥ the centre's kernel weight > 0.
            *o = Sample {
                light: sum.map(|s| s / wsum),
                variance: var_sum / (wsum * wsum),
            };
        }
    });
    out
}

/// Denoises `film` guided by `features` (the same size).
pub fn filter(film: &Film, features: &Features, params: &Params) -> Film {
    assert_eq!(
        (film.width, film.height),
        (features.width, features.height),
        "film and features of different sizes"
    );
    let guides = Guides::new(features);
    let albedo: Vec<[f32; 3]> = features
        .albedo
        .iter()
        .map(|a| a.map(|c| c.max(MIN_ALBEDO)))
        .collect();
    let mut samples: Vec<Sample> = film
        .pixels
        .iter()
        .zip(&albedo)
        .zip(&features.variance)
        .map(|((c, a), v)| {
            let light = [c[0] / a[0], c[1] / a[1], c[2] / a[2]];
            // The channels' noise is strongly correlated (one path carries all three): the
            // luminance's standard deviation is the weighted sum of theirs.
            let sd = 0.2126 * v[0].sqrt() / a[0] + 0.7152 * v[1].sqrt() / a[1] + 0.0722 * v[2].sqrt() / a[2];
            Sample {
                light,
                variance: sd * sd,
            }
        })
        .collect();
    for i in 0..params.passes {
        samples = pass(&samples, &guides, 1 << i, params);
    }
    Film {
        width: film.width,
        height: film.height,
        pixels: samples
            .iter()
            .zip(&albedo)
            .map(|(s, a)| [s.light[0] * a[0], s.light[1] * a[1], s.light[2] * a[2]])
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::denoise::denoise;
    use rand::{Rng, SeedableRng};

    /// A `w`×`h` film of `colour(x, y)` on a plane facing the camera at distance 2, with albedo
    /// `albedo(x, y)` and per-pixel variance `var`.
    fn scene(
        w: u32,
        h: u32,
        colour: impl Fn(u32, u32) -> [f32; 3],
        albedo: impl Fn(u32, u32) -> [f32; 3],
        var: f32,
    ) -> (Film, Features) {
        let mut f = Features::new(w, h);
        let mut pixels = Vec::new();
        for y in 0..h {
            for x in 0..w {
                let i = (y * w + x) as usize;
                pixels.push(colour(x, y));
                f.albedo[i] = albedo(x, y);
                f.normal[i] = [0.0, 0.0, 1.0];
                f.distance[i] = 2.0;
                f.variance[i] = [var; 3];
            }
        }
        (
            Film {
                width: w,
                height: h,
                pixels,
            },
            f,
        )
    }

    #[test]
    fn a_noiseless_image_is_kept_and_texture_is_not_blurred() {
        // Constant light on a checkerboard albedo: the light divided out is constant, so the
        // filter returns the image as it was (to rounding), checks and all.
        let check = |x: u32, y: u32| {
            if (x / 3 + y / 3).is_multiple_of(2) {
                [0.8, 0.2, 0.1]
            } else {
                [0.1, 0.5, 0.9]
            }
        };
        let (film, features) = scene(40, 30, |x, y| check(x, y).map(|a| 0.7 * a), check, 0.0);
        let out = denoise(&film, &features);
        for (o, i) in out.pixels.iter().zip(&film.pixels) {
            for c in 0..3 {
                assert!((o[c] - i[c]).abs() <= 1e-5 * i[c], "{o:?} vs {i:?}");
            }
        }
    }

    #[test]
    fn noise_on_a_flat_wall_is_removed_and_its_mean_kept() {
        // Uniform noise of variance 0.3²/3 around 0.5 (the variance image says so).
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let noise: Vec<f32> = (0..64 * 48).map(|_| rng.random_range(-0.3..0.3f32)).collect();
        let var = 0.09 / 3.0;
        let (film, features) = scene(
            64,
            48,
            |x, y| [0.5 + noise[(y * 64 + x) as usize]; 3],
            |_, _| [1.0; 3],
            var,
        );
        let out = denoise(&film, &features);
        let n = out.pixels.len() as f64;
        let mean = out.pixels.iter().map(|p| f64::from(p[0])).sum::<f64>() / n;
        let mse = out
            .pixels
            .iter()
            .map(|p| (f64::from(p[0]) - 0.5).powi(2))
            .sum::<f64>()
            / n;
        let input_mean = film.pixels.iter().map(|p| f64::from(p[0])).sum::<f64>() / n;
        // The mean moves by far less than the noise (σ/√n ≈ 0.003 for the input itself).
        assert!((mean - input_mean).abs() < 0.002, "mean {mean} from {input_mean}");
        // Weighted averages over hundreds of pixels: the noise variance falls by over 20×.
        assert!(mse < f64::from(var) / 20.0, "mse {mse} against {var}");
    }

    #[test]
    fn an_edge_in_the_light_and_one_in_the_geometry_are_kept() {
        // Left half dark (0.1), right half bright (1.0), noise 100 times smaller than the step;
        // then the same with the two halves facing different ways and the colour equal.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let noise: Vec<f32> = (0..48 * 32).map(|_| rng.random_range(-0.01..0.01f32)).collect();
        let step = |x: u32| if x < 24 { 0.1 } else { 1.0 };
        let (film, features) = scene(
            48,
            32,
            |x, y| [step(x) + noise[(y * 48 + x) as usize]; 3],
            |_, _| [1.0; 3],
            1e-4 / 3.0,
        );
        let out = denoise(&film, &features);
        for y in 0..32 {
            for x in [22u32, 23, 24, 25] {
                let v = out.pixels[(y * 48 + x) as usize][0];
                assert!(
                    (v - step(x)).abs() < 0.02 * step(x).max(0.1) + 0.01,
                    "({x}, {y}): {v}"
                );
            }
        }
        // Geometry edge: noise as large as the step, so only the normals can keep the halves
        // apart; the left half faces +x, the right half +z.
        let noise: Vec<f32> = (0..48 * 32).map(|_| rng.random_range(-0.5..0.5f32)).collect();
        let (film, mut features) = scene(
            48,
            32,
            |x, y| [step(x) * (1.0 + noise[(y * 48 + x) as usize]); 3],
            |_, _| [1.0; 3],
            0.25 / 3.0,
        );
        for y in 0..32 {
            for x in 0..24 {
                features.normal[y * 48 + x] = [1.0, 0.0, 0.0];
            }
        }
        let out = denoise(&film, &features);
        let mean = |x0: usize, x1: usize| {
            let mut s = 0.0;
            for y in 0..32 {
                for x in x0..x1 {
                    s += out.pixels[y * 48 + x][0];
                }
            }
            s / (32 * (x1 - x0)) as f32
        };
        // The columns beside the edge keep their side's level (a blur across it would pull the
        // dark column up by a large part of the 0.9 step).
        assert!((mean(22, 24) - 0.1).abs() < 0.03, "dark side {}", mean(22, 24));
        assert!((mean(24, 26) - 1.0).abs() < 0.1, "bright side {}", mean(24, 26));
    }

    #[test]
    fn same_bytes_for_any_thread_count() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let noise: Vec<f32> = (0..50 * 37).map(|_| rng.random_range(0.0..2.0f32)).collect();
        let (film, features) = scene(
            50,
            37,
            |x, y| [noise[(y * 50 + x) as usize]; 3],
            |_, _| [0.6; 3],
            0.1,
        );
        let run = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| denoise(&film, &features))
        };
        let one = run(1);
        assert_eq!(one, run(3));
        // The filter is a function of its input: the same input gives the same frame.
        assert_eq!(one, denoise(&film, &features));
    }
}
