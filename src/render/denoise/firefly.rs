//! The firefly split. A firefly is a pixel one rare, bright path landed in (a caustic through
//! the ice onto a wall, light seen through the cracked ice): at a few samples per pixel its
//! value can be ten or a hundred times its neighbours', and the à-trous colour weight, which
//! judges a difference against the noise the variance predicts, cannot tell it from an edge in
//! the light, so it stays a speck. Its light is real, though: on average over many samples it
//! is the rare paths' share of the pixels around it. Dropping it (clamping) darkens every
//! region that has caustics; keeping it in place leaves the speck, which dominates the error.
//!
//! So each channel of each pixel (light, the albedo divided out) is split in two:
//!
//! - a *base*, at most `factor` times the median of the channel over the 8 neighbours, and
//!   never lower than the value less one standard deviation of the pixel's mean (a pixel is
//!   moved by no more than its own noise says it may be);
//! - the *excess* above it, which the filter spreads over the pixels around (`spread` passes in
//!   `atrous.rs`, weighted by the geometry alone), so its energy stays in the neighbourhood
//!   instead of being lost or left in one pixel.
//!
//! Only a channel whose standard deviation is at least `min_noise` times its value is split:
//! one sample far above the others gives a pixel a standard deviation about equal to its mean
//! whatever the sample count (one sample X among n zeros: mean X/n, standard deviation of the
//! mean X/n), while a bright feature the pixel only partly covers (the edge of a lamp seen
//! directly, half its samples on the lamp) has about √((1 − f)/(f n)) of it, 0.25 for half of
//! 16 samples, and keeps its light where it is.
//!
//! The base's variance, where a channel was split, is the median of the neighbours' (what the
//! pixel's would be without its firefly sample).

use super::atrous::{LUMINANCE, Sample};

/// The base (light and luminance variance) and the excess of each pixel; `light` and `sd` are
/// the albedo-divided light and its per-channel standard deviation, `w`×`h` pixels.
pub(super) fn split(
    light: &[[f32; 3]],
    sd: &[[f32; 3]],
    w: usize,
    h: usize,
    factor: f32,
    min_noise: f32,
) -> (Vec<Sample>, Vec<[f32; 3]>) {
    if !factor.is_finite() {
        let base = light
            .iter()
            .zip(sd)
            .map(|(l, s)| Sample {
                light: *l,
                variance: luminance_variance(*s),
            })
            .collect();
        return (base, vec![[0.0; 3]; w * h]);
    }
    (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            let mut values = [[0.0f32; 8]; 3];
            let mut noise = [[0.0f32; 8]; 3];
            let mut n = 0;
            for qy in y.saturating_sub(1)..=(y + 1).min(h - 1) {
                for qx in x.saturating_sub(1)..=(x + 1).min(w - 1) {
                    let q = qy * w + qx;
                    if q != i {
                        for c in 0..3 {
                            values[c][n] = light[q][c];
                            noise[c][n] = sd[q][c];
                        }
                        n += 1;
                    }
                }
            }
            let (mut base, mut excess, mut base_sd) = (light[i], [0.0f32; 3], sd[i]);
            for c in 0..3 {
                let (v, s) = (light[i][c], sd[i][c]);
                if n == 0 || s < min_noise * v {
                    continue;
                }
                let bound = (factor * median(&mut values[c][..n])).max(v - s);
                if v > bound {
                    base[c] = bound;
                    excess[c] = v - bound;
                    base_sd[c] = median(&mut noise[c][..n]);
                }
            }
            (
                Sample {
                    light: base,
                    variance: luminance_variance(base_sd),
                },
                excess,
            )
        })
        .unzip()
}

/// The variance of the luminance from the channels' standard deviations: their noise is
/// strongly correlated (one path carries all three), so the luminance's standard deviation is
/// the weighted sum of theirs.
pub(super) fn luminance_variance(sd: [f32; 3]) -> f32 {
    let s = LUMINANCE[0] * sd[0] + LUMINANCE[1] * sd[1] + LUMINANCE[2] * sd[2];
    s * s
}

/// The median of `v` (the mean of the two middle values for an even count); reorders `v`.
fn median(v: &mut [f32]) -> f32 {
    v.sort_unstable_by(f32::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_firefly_is_split_and_a_lamp_edge_kept() {
        // A 9×7 wall of 0.5 (standard deviation 0.05) with a firefly of 40 (standard deviation
        // 40, one sample) at (2, 3), a red-only firefly at (6, 5), and a bright pixel at (6, 2)
        // whose noise is a quarter of its value (a lamp's edge).
        let (w, h) = (9, 7);
        let mut light = vec![[0.5f32; 3]; w * h];
        let mut sd = vec![[0.05f32; 3]; w * h];
        light[3 * w + 2] = [40.0; 3];
        sd[3 * w + 2] = [40.0; 3];
        light[5 * w + 6] = [20.0, 0.5, 0.5];
        sd[5 * w + 6] = [19.0, 0.05, 0.05];
        light[2 * w + 6] = [30.0; 3];
        sd[2 * w + 6] = [7.5; 3];
        let (base, excess) = split(&light, &sd, w, h, 1.5, 0.6);
        // The firefly: base 1.5 × the neighbours' median (0.5), the rest is excess; the base's
        // variance is the neighbours'.
        let f = 3 * w + 2;
        assert!((base[f].light[0] - 0.75).abs() < 1e-6, "{:?}", base[f]);
        assert!((excess[f][0] - 39.25).abs() < 1e-4, "{:?}", excess[f]);
        assert!((base[f].variance - 0.05f32 * 0.05).abs() < 1e-7, "{:?}", base[f]);
        // The red firefly loses its red only.
        let r = 5 * w + 6;
        assert!(
            (base[r].light[0] - 1.0).abs() < 1e-6 && excess[r][0] > 18.0,
            "{:?}",
            base[r]
        );
        assert_eq!((base[r].light[1], excess[r][1]), (0.5, 0.0));
        // Nothing else moves: the lamp's edge and the wall keep their light.
        for i in (0..w * h).filter(|&i| i != f && i != r) {
            assert_eq!(base[i].light, light[i], "pixel {i}");
            assert_eq!(excess[i], [0.0; 3], "pixel {i}");
        }
        // Off (an infinite factor): nothing is split.
        let (base, excess) = split(&light, &sd, w, h, f32::INFINITY, 0.6);
        assert!(base.iter().zip(&light).all(|(b, l)| b.light == *l));
        assert!(excess.iter().all(|e| *e == [0.0; 3]));
    }

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), 2.5);
    }
}
