//! The firefly pre-pass. A firefly is a pixel one rare, bright path landed in (a caustic through
//! the ice onto a wall): at a few samples per pixel its value can be a hundred times its
//! neighbours', and the à-trous colour weight, which judges a difference against the noise the
//! variance predicts, cannot tell it from an edge in the light, so it stays a white speck.
//!
//! A light feature a picture keeps is wider than a pixel: a highlight or caustic covers several
//! pixels, so at least one neighbour of each of its pixels is about as bright. A lone pixel far
//! brighter than every one of its eight neighbours is taken for a firefly, and its (albedo-
//! divided) light is scaled down to `factor` times the brightest neighbour's luminance, with its
//! variance set to the largest of theirs (what it would be with its firefly sample removed).
//! The scaling keeps its colour. This is biased: the energy above the bound is dropped, which is
//! the rare caustic light the pixel would have shown only on average over many more samples.

use super::atrous::{Sample, luminance};

/// The samples with lone fireflies scaled down (see the module's comment); `w`×`h` pixels.
pub(super) fn suppress(samples: &[Sample], w: usize, h: usize, factor: f32) -> Vec<Sample> {
    if !factor.is_finite() {
        return samples.to_vec();
    }
    (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            let s = samples[i];
            let (mut brightest, mut noisiest) = (0.0f32, 0.0f32);
            let mut neighbours = 0;
            for qy in y.saturating_sub(1)..=(y + 1).min(h - 1) {
                for qx in x.saturating_sub(1)..=(x + 1).min(w - 1) {
                    let q = qy * w + qx;
                    if q != i {
                        brightest = brightest.max(luminance(samples[q].light));
                        noisiest = noisiest.max(samples[q].variance);
                        neighbours += 1;
                    }
                }
            }
            let bound = factor * brightest;
            let l = luminance(s.light);
            if neighbours == 0 || l <= bound {
                return s;
            }
            let scale = bound / l;
            Sample {
                light: s.light.map(|c| c * scale),
                variance: noisiest,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grey(l: f32, variance: f32) -> Sample {
        Sample {
            light: [l; 3],
            variance,
        }
    }

    #[test]
    fn a_lone_spike_is_brought_down_and_a_wider_feature_kept() {
        // A 9×7 wall of 0.5 with a lone spike of 40 at (2, 3) and a 2×2 patch of 40 at (6, 2).
        let (w, h) = (9, 7);
        let mut s = vec![grey(0.5, 0.01); w * h];
        s[3 * w + 2] = grey(40.0, 50.0);
        for (x, y) in [(6, 2), (7, 2), (6, 3), (7, 3)] {
            s[y * w + x] = grey(40.0, 50.0);
        }
        let out = suppress(&s, w, h, 4.0);
        // The spike: at most 4 × its brightest neighbour (0.5), variance that of its neighbours.
        let spike = out[3 * w + 2];
        assert!((spike.light[0] - 2.0).abs() < 1e-6, "{spike:?}");
        assert!((spike.variance - 0.01).abs() < 1e-9, "{spike:?}");
        // The patch and the wall are untouched.
        for (i, (a, b)) in out.iter().zip(&s).enumerate() {
            if i != 3 * w + 2 {
                assert_eq!(a.light, b.light, "pixel {i}");
            }
        }
        // Off (an infinite factor): nothing changes.
        let off = suppress(&s, w, h, f32::INFINITY);
        assert!(off.iter().zip(&s).all(|(a, b)| a.light == b.light));
    }
}
