//! The à-trous passes. Pass i averages each pixel with the 5×5 pixels around it spaced 2^i apart,
//! weighted by the B3-spline kernel (1, 4, 6, 4, 1)/16 in each axis times three edge-stopping
//! weights (SVGF, Schied et al. 2017, section 4.3):
//!
//! - normal: max(0, n_p·n_q)^σn, so surfaces facing other ways are not mixed, times
//!   exp(−| |N_p| − |N_q| | / σc), N being the pixel's mean normal before it is made unit: its
//!   length is the share of the pixel's paths that met a non-specular surface and how alike
//!   their normals were (1 inside a surface, less at a silhouette, at a lamp's edge or through
//!   cracked ice), so a pixel half on a lamp is not mixed with a dark one beside it whose mean
//!   normal points the same way;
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
//!
//! Before the passes, fireflies are split into a base and an excess (`firefly.rs`). The base is
//! what the passes above filter; the excess is spread by `spread_passes` passes of the same
//! kernel weighted by the distance and coverage weights alone (no colour weight: the excess is
//! exactly the light the colour weight would refuse to move; no normal weight: a firefly seen
//! through the ice has a mean normal that matches none of its neighbours'), and added back.

use rayon::prelude::*;

use super::fast_exp::exp_neg;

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
    /// σc of the coverage weight (the lengths of two pixels' mean normals).
    pub sigma_coverage: f32,
    /// A channel above this many times its neighbours' median, whose noise says it may be,
    /// is split into a base and an excess that is spread around (`firefly.rs`); infinity: off.
    pub firefly_factor: f32,
    /// Only a channel whose standard deviation is at least this share of its value is split.
    pub firefly_min_noise: f32,
    /// Passes that spread the fireflies' excess, the first ones of the `passes` (footprint
    /// 4·(2^spread_passes − 1) + 1 pixels).
    pub spread_passes: u32,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            passes: 5,
            sigma_normal: 128.0,
            sigma_distance: 1.0,
            sigma_colour: 4.0,
            sigma_coverage: 0.2,
            firefly_factor: 1.5,
            firefly_min_noise: 0.6,
            spread_passes: 3,
        }
    }
}

/// The B3-spline kernel's weights at offsets −2..=2.
const KERNEL: [f32; 5] = [1.0 / 16.0, 1.0 / 4.0, 3.0 / 8.0, 1.0 / 4.0, 1.0 / 16.0];

/// Albedo below this is taken as this when dividing it out (a black surface has no light to
/// filter; its colour is kept as it is, up to this scale).
const MIN_ALBEDO: f32 = 0.01;

/// Rec. 709 luminance weights.
pub(super) const LUMINANCE: [f32; 3] = [0.2126, 0.7152, 0.0722];

pub(super) fn luminance(c: [f32; 3]) -> f32 {
    LUMINANCE[0] * c[0] + LUMINANCE[1] * c[1] + LUMINANCE[2] * c[2]
}

/// Per-pixel guides that do not change between passes.
struct Guides {
    w: usize,
    h: usize,
    /// Unit normal, or zero where the pixel's paths met no non-specular surface.
    normal: Vec<[f32; 3]>,
    /// The length of the mean normal before it was made unit.
    coverage: Vec<f32>,
    distance: Vec<f32>,
    /// |∂z/∂x|, |∂z/∂y|: the smaller of the one-sided differences, so that a silhouette beside
    /// the pixel does not count as the surface's slope.
    gradient: Vec<[f32; 2]>,
}

impl Guides {
    fn new(features: &Features) -> Guides {
        let (w, h) = (features.width as usize, features.height as usize);
        let coverage: Vec<f32> = features
            .normal
            .iter()
            .map(|n| (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt())
            .collect();
        let normal = features
            .normal
            .iter()
            .zip(&coverage)
            .map(|(n, &len)| if len < 0.1 { [0.0; 3] } else { n.map(|c| c / len) })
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
            coverage,
            distance: z.clone(),
            gradient,
        }
    }

    /// The normal and distance weights of q seen from p, q at pixel offset (dx, dy), as written
    /// in the module's comment: the plain version the fast one ([`Guides::tap_weights`]) is
    /// tested against, and the weight of the one-sample variance estimate ([`spatial_sd`]).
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
        w_normal
            * (-self.coverage_term(p, q, params)).exp()
            * (-self.distance_term(p, q, dx, dy, params)).exp()
    }

    /// The weight of q seen from p in the passes that spread the fireflies' excess, as written
    /// in the module's comment: the plain version of the second weight of [`Guides::tap_weights`].
    #[cfg(test)]
    fn spread_weight_plain(&self, p: usize, q: usize, dx: f32, dy: f32, params: &Params) -> f32 {
        let p_none = self.normal[p] == [0.0; 3];
        let q_none = self.normal[q] == [0.0; 3];
        if p_none || q_none {
            return if p_none && q_none { 1.0 } else { 0.0 };
        }
        (-self.coverage_term(p, q, params)).exp() * (-self.distance_term(p, q, dx, dy, params)).exp()
    }

    /// | |N_p| − |N_q| | / σc: the exponent of the coverage weight.
    #[inline(always)]
    fn coverage_term(&self, p: usize, q: usize, params: &Params) -> f32 {
        (self.coverage[p] - self.coverage[q]).abs() / params.sigma_coverage
    }

    /// |z_p − z_q| / (σz |∇z·(p − q)| + ε): the exponent of the distance weight.
    #[inline(always)]
    fn distance_term(&self, p: usize, q: usize, dx: f32, dy: f32, params: &Params) -> f32 {
        let (gp, gq) = (self.gradient[p], self.gradient[q]);
        let expected = (gp[0].max(gq[0]) * dx).abs() + (gp[1].max(gq[1]) * dy).abs();
        let dz = (self.distance[p] - self.distance[q]).abs();
        // ε relative to the distance: a flat surface facing the camera has zero gradient.
        let eps = 1e-3 * self.distance[p].abs().max(self.distance[q].abs()) + 1e-6;
        dz / (params.sigma_distance * expected + eps)
    }

    /// The product of the normal, coverage, distance and colour weights, `colour_term` being the
    /// colour weight's exponent |l_p − l_q| / σ_l, and (if `spread`) the spread weight. The same
    /// values as the plain products (to rounding), computed with one exponential each instead
    /// of three and two (e^−a·e^−b = e^−(a+b), by `fast_exp`), the cosine raised to an integer
    /// σn by repeated squaring instead of `powf`, and no exponential at all where the normal
    /// weight is zero.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn tap_weights(
        &self,
        p: usize,
        q: usize,
        dx: f32,
        dy: f32,
        colour_term: f32,
        spread: bool,
        params: &Params,
    ) -> (f32, f32) {
        let (np, nq) = (self.normal[p], self.normal[q]);
        let p_none = np == [0.0; 3];
        let q_none = nq == [0.0; 3];
        if p_none || q_none {
            return if p_none && q_none {
                (exp_neg(colour_term), 1.0)
            } else {
                (0.0, 0.0)
            };
        }
        let geometry = self.coverage_term(p, q, params) + self.distance_term(p, q, dx, dy, params);
        let w_spread = if spread { exp_neg(geometry) } else { 0.0 };
        let cos = (np[0] * nq[0] + np[1] * nq[1] + np[2] * nq[2]).max(0.0);
        let w_normal = params.normal_power(cos);
        if w_normal == 0.0 {
            return (0.0, w_spread);
        }
        (w_normal * exp_neg(geometry + colour_term), w_spread)
    }
}

impl Params {
    /// cos^σn: by repeated squaring when σn is a whole number (the default, 128 = 2^7, is seven
    /// multiplications), by `powf` otherwise.
    #[inline(always)]
    fn normal_power(&self, cos: f32) -> f32 {
        let s = self.sigma_normal;
        if s.fract() == 0.0 && (0.0..=65536.0).contains(&s) {
            let (mut base, mut e, mut out) = (cos, s as u32, 1.0f32);
            while e > 0 {
                if e & 1 == 1 {
                    out *= base;
                }
                base *= base;
                e >>= 1;
            }
            out
        } else {
            cos.powf(s)
        }
    }
}

/// One pixel's colour (albedo divided out) and the variance of its luminance.
#[derive(Debug, Clone, Copy)]
pub(super) struct Sample {
    pub light: [f32; 3],
    pub variance: f32,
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

/// The weights of a tap: (guides, p, q, dx, dy, colour exponent, whether the spread weight is
/// wanted, params) -> (edge-stopping weight, spread weight or 0).
trait TapWeight: Fn(&Guides, usize, usize, f32, f32, f32, bool, &Params) -> (f32, f32) + Sync + Copy {}
impl<F: Fn(&Guides, usize, usize, f32, f32, f32, bool, &Params) -> (f32, f32) + Sync + Copy> TapWeight for F {}

/// Where a pass spreading `excess` with hole spacing `step` has work: the pixels some tap of
/// which holds excess (it is zero but around fireflies; elsewhere the spread sum is zero).
fn spread_active(excess: &[[f32; 3]], w: usize, h: usize, step: usize) -> Vec<bool> {
    let offsets = |i: usize, n: usize| {
        (0..5i64)
            .map(move |k| i as i64 + (k - 2) * step as i64)
            .filter(move |&j| j >= 0 && j < n as i64)
            .map(|j| j as usize)
    };
    // Whether any of the 5 taps in x holds excess, then any of the 5 rows in y.
    let row_any: Vec<bool> = (0..w * h)
        .map(|i| offsets(i % w, w).any(|qx| excess[(i / w) * w + qx] != [0.0; 3]))
        .collect();
    (0..w * h)
        .map(|i| offsets(i / w, h).any(|qy| row_any[qy * w + i % w]))
        .collect()
}

/// One à-trous pass with hole spacing `step`; with `excess`, also one pass spreading it (the
/// same kernel times the spread weight, normalised).
fn pass(
    input: &[Sample],
    excess: Option<&[[f32; 3]]>,
    guides: &Guides,
    step: usize,
    params: &Params,
    weight: impl TapWeight,
) -> (Vec<Sample>, Option<Vec<[f32; 3]>>) {
    let (w, h) = (guides.w, guides.h);
    let mut out = vec![
        (
            Sample {
                light: [0.0; 3],
                variance: 0.0
            },
            [0.0f32; 3]
        );
        w * h
    ];
    // Per pixel once, not per tap: the luminance and the prefiltered standard deviation
    // (√ is monotonic, so √min(a, b) = min(√a, √b)).
    let sd: Vec<f32> = prefiltered_variance(input, w, h)
        .iter()
        .map(|v| v.sqrt())
        .collect();
    let lum: Vec<f32> = input.iter().map(|s| luminance(s.light)).collect();
    let active = excess.map(|e| spread_active(e, w, h, step));
    out.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
        for (x, o) in row.iter_mut().enumerate() {
            let p = y * w + x;
            let lp = lum[p];
            let spread = active.as_ref().is_some_and(|a| a[p]);
            let (mut sum, mut wsum, mut var_sum) = ([0.0f32; 3], 0.0f32, 0.0f32);
            let (mut excess_sum, mut excess_wsum) = ([0.0f32; 3], 0.0f32);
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
                    let (weight, spread_weight) = if q == p {
                        (kx * ky, kx * ky)
                    } else {
                        let (dx, dy) = ((qx - x as i64) as f32, (qy - y as i64) as f32);
                        // The smaller of the two pixels' noise: the weight is the same seen from p
                        // or from q, so light taken from one pixel is given back by the other, and
                        // a pixel far noisier than its neighbours is neither spread over them
                        // (which raises the error of the dark pixels around it) nor averaged away
                        // alone (which loses its energy).
                        let dl = (lp - lum[q]).abs();
                        let sigma_l = params.sigma_colour * sd[p].min(sd[q]) + 1e-6;
                        let (e, s) = weight(guides, p, q, dx, dy, dl / sigma_l, spread, params);
                        (kx * ky * e, kx * ky * s)
                    };
                    if let (true, Some(excess)) = (spread, excess) {
                        for (s, e) in excess_sum.iter_mut().zip(excess[q]) {
                            *s += spread_weight * e;
                        }
                        excess_wsum += spread_weight;
                    }
                    if weight == 0.0 {
                        continue;
                    }
                    for (s, l) in sum.iter_mut().zip(sq.light) {
                        *s += weight * l;
                    }
                    wsum += weight;
                    var_sum += weight * weight * sq.variance;
                }
            }
            // wsum ≥ the centre's kernel weight > 0, and so is excess_wsum.
            o.0 = Sample {
                light: sum.map(|s| s / wsum),
                variance: var_sum / (wsum * wsum),
            };
            if spread {
                o.1 = excess_sum.map(|s| s / excess_wsum);
            }
        }
    });
    let excess_out = excess.map(|_| out.iter().map(|o| o.1).collect());
    (out.into_iter().map(|o| o.0).collect(), excess_out)
}

/// Denoises `film` guided by `features` (the same size).
pub fn filter(film: &Film, features: &Features, params: &Params) -> Film {
    filter_with(film, features, params, |g, p, q, dx, dy, c, spread, params| {
        g.tap_weights(p, q, dx, dy, c, spread, params)
    })
}

/// [`filter`] with each weight the plain product of the three weights of the module's comment.
#[cfg(test)]
fn filter_reference(film: &Film, features: &Features, params: &Params) -> Film {
    filter_with(film, features, params, |g, p, q, dx, dy, c, spread, params| {
        (
            g.geometry_weight(p, q, dx, dy, params) * (-c).exp(),
            if spread {
                g.spread_weight_plain(p, q, dx, dy, params)
            } else {
                0.0
            },
        )
    })
}

/// Per-channel standard deviation of one-sample pixels, from their neighbours (as SVGF does where
/// a pixel has no history): the pixels of the 5×5 window around p that see the same surface
/// (the geometry weight) are samples of about the same integrand, so their weighted spread is
/// the spread of one sample, which at one sample per pixel is that of the pixel's value.
fn spatial_sd(light: &[[f32; 3]], guides: &Guides, params: &Params) -> Vec<[f32; 3]> {
    const R: i64 = 2;
    let (w, h) = (guides.w, guides.h);
    (0..w * h)
        .into_par_iter()
        .map(|p| {
            let (px, py) = ((p % w) as i64, (p / w) as i64);
            let (mut wsum, mut m1, mut m2) = (0.0f32, [0.0f32; 3], [0.0f32; 3]);
            for qy in (py - R).max(0)..=(py + R).min(h as i64 - 1) {
                for qx in (px - R).max(0)..=(px + R).min(w as i64 - 1) {
                    let q = qy as usize * w + qx as usize;
                    let (dx, dy) = ((qx - px) as f32, (qy - py) as f32);
                    let wq = guides.geometry_weight(p, q, dx, dy, params);
                    wsum += wq;
                    for c in 0..3 {
                        m1[c] += wq * light[q][c];
                        m2[c] += wq * light[q][c] * light[q][c];
                    }
                }
            }
            // p itself has weight 1, so wsum ≥ 1.
            std::array::from_fn(|c| {
                let mean = m1[c] / wsum;
                let spread = (m2[c] / wsum - mean * mean).max(0.0).sqrt();
                // A lone sample far from what its neighbours saw is its own evidence of noise.
                let others = if wsum > 1.0 {
                    (m1[c] - light[p][c]) / (wsum - 1.0)
                } else {
                    mean
                };
                spread.max((light[p][c] - others).abs())
            })
        })
        .collect()
}

fn filter_with(film: &Film, features: &Features, params: &Params, weight: impl TapWeight) -> Film {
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
    let light: Vec<[f32; 3]> = film
        .pixels
        .iter()
        .zip(&albedo)
        .map(|(c, a)| [c[0] / a[0], c[1] / a[1], c[2] / a[2]])
        .collect();
    let sd: Vec<[f32; 3]> = if features.spp == 1 {
        spatial_sd(&light, &guides, params)
    } else {
        features
            .variance
            .iter()
            .zip(&albedo)
            .map(|(v, a)| [v[0].sqrt() / a[0], v[1].sqrt() / a[1], v[2].sqrt() / a[2]])
            .collect()
    };
    let (mut samples, mut excess) = super::firefly::split(
        &light,
        &sd,
        film.width as usize,
        film.height as usize,
        params.firefly_factor,
        params.firefly_min_noise,
    );
    // The excess is spread in the first `spread_passes` passes, beside the base.
    let any_excess = excess.iter().any(|e| *e != [0.0; 3]);
    for i in 0..params.passes {
        let spread = any_excess && i < params.spread_passes;
        let (s, e) = pass(
            &samples,
            spread.then_some(&excess[..]),
            &guides,
            1 << i,
            params,
            weight,
        );
        samples = s;
        if let Some(e) = e {
            excess = e;
        }
    }
    Film {
        width: film.width,
        height: film.height,
        pixels: samples
            .iter()
            .zip(&excess)
            .zip(&albedo)
            .map(|((s, e), a)| {
                [
                    (s.light[0] + e[0]) * a[0],
                    (s.light[1] + e[1]) * a[1],
                    (s.light[2] + e[2]) * a[2],
                ]
            })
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
    fn a_firefly_is_spread_and_its_energy_kept() {
        // A wall of 0.5 (little noise) with one firefly of 60 (one sample of 16 carrying it: a
        // standard deviation about its value): after the filter its light is spread over the
        // 29 pixels of three passes, whose kernel peaks at about 5 % (3 here, from 60), and it
        // is still in the image (clamping it would lose 60 / 3072 of the total, 3.7 %).
        let (w, h) = (64u32, 48u32);
        let (mut film, mut features) = scene(w, h, |_, _| [0.5; 3], |_, _| [1.0; 3], 1e-4);
        let f = (20 * w + 30) as usize;
        film.pixels[f] = [60.0; 3];
        features.variance[f] = [60.0f32 * 60.0 * 0.9; 3];
        let out = denoise(&film, &features);
        let total = |px: &[[f32; 3]]| px.iter().map(|p| f64::from(p[0])).sum::<f64>();
        let (before, after) = (total(&film.pixels), total(&out.pixels));
        assert!(
            (after - before).abs() < 2e-3 * before,
            "total {after} from {before}"
        );
        let brightest = out.pixels.iter().map(|p| p[0]).fold(0.0f32, f32::max);
        assert!(brightest < 4.5, "brightest pixel {brightest}");
        // Without the split (factor infinite) the firefly stays a speck (a third of it).
        let kept = filter(
            &film,
            &features,
            &Params {
                firefly_factor: f32::INFINITY,
                ..Params::default()
            },
        );
        assert!(kept.pixels[f][0] > 15.0, "{:?}", kept.pixels[f]);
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
    fn the_fast_weights_agree_with_the_plain_ones() {
        // Noisy light over a scene with edges in all three guides: normals turning along x,
        // distances stepping along y, pixels that met no surface in one corner; σn whole (the
        // default, by squaring) and not (by powf).
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let (w, h) = (48u32, 40u32);
        let noise: Vec<f32> = (0..w * h).map(|_| rng.random_range(0.0..3.0f32)).collect();
        let (film, mut features) = scene(
            w,
            h,
            |x, y| {
                [
                    noise[(y * w + x) as usize],
                    0.5,
                    0.2 * noise[(y * w + x) as usize],
                ]
            },
            |x, _| [0.2 + 0.01 * x as f32; 3],
            0.3,
        );
        for y in 0..h as usize {
            for x in 0..w as usize {
                let i = y * w as usize + x;
                let a = x as f32 * 0.05;
                // Mean normals shorter in a band of rows (the coverage weight).
                let len = if (10..14).contains(&y) { 0.6 } else { 1.0 };
                features.normal[i] = if x < 6 && y < 6 {
                    [0.0; 3]
                } else {
                    [len * a.sin(), 0.0, len * a.cos()]
                };
                features.distance[i] = if y < 20 { 2.0 + 0.01 * x as f32 } else { 3.0 };
            }
        }
        // Fireflies (one sample far above the rest: standard deviation about the value), one of
        // them red only, so that the excess is split and spread.
        let mut film = film;
        for (x, y, c) in [
            (20usize, 8usize, [30.0f32, 20.0, 25.0]),
            (30, 30, [40.0, 0.5, 0.5]),
            (3, 3, [9.0; 3]),
        ] {
            let i = y * w as usize + x;
            film.pixels[i] = c;
            features.variance[i] = c.map(|v| v * v * 0.9);
        }
        for params in [
            Params::default(),
            Params {
                sigma_normal: 37.5,
                ..Params::default()
            },
        ] {
            let fast = filter(&film, &features, &params);
            let plain = filter_reference(&film, &features, &params);
            let mut worst = 0.0f32;
            for (a, b) in fast.pixels.iter().zip(&plain.pixels) {
                for c in 0..3 {
                    worst = worst.max((a[c] - b[c]).abs() / (b[c].abs() + 1e-3));
                }
            }
            // The two differ by rounding only: a weight wrong by a factor (e.g. e^−a instead of
            // e^−a·e^−b) moves pixels by far more than this.
            assert!(
                worst < 1e-4,
                "σn {}: worst relative difference {worst}",
                params.sigma_normal
            );
        }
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
