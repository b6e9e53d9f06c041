//! The error function (scaled complement) and its inverse in f32, for the Beckmann
//! distribution: its slopes are Gaussian, so its masking function and its visible-normal
//! sampler need erf and erf⁻¹.

/// e^(x²)·erfc(x) for x ≥ 0 (Abramowitz & Stegun 7.1.26: erf(x) = 1 − e^(−x²)·this, absolute
/// error below 1.5e-7), so that callers that also need e^(−x²) pay for one exponential.
#[inline]
pub fn erfc_scaled(x: f32) -> f32 {
    let t = 1.0 / (1.0 + 0.327_591_1 * x);
    t * (0.254_829_6 + t * (-0.284_496_74 + t * (1.421_413_8 + t * (-1.453_152 + t * 1.061_405_4))))
}

/// erf⁻¹(x) for x in (−1, 1), relative error about 1e-7 (M. Giles, "Approximating the erfinv
/// function", GPU Computing Gems, 2011). The argument is clamped to the largest f32 below 1
/// in magnitude, so the result stays finite (|erf⁻¹| ≤ 3.8).
#[inline]
pub fn erfinv(x: f32) -> f32 {
    const BELOW_ONE: f32 = 1.0 - f32::EPSILON / 2.0;
    let x = x.clamp(-BELOW_ONE, BELOW_ONE);
    let w = -((1.0 - x) * (1.0 + x)).ln();
    let p = if w < 5.0 {
        let w = w - 2.5;
        let mut p = 2.810_226_4e-8;
        p = 3.432_739_4e-7 + p * w;
        p = -3.523_387_7e-6 + p * w;
        p = -4.391_506_5e-6 + p * w;
        p = 2.185_808_7e-4 + p * w;
        p = -1.253_725e-3 + p * w;
        p = -4.177_681_6e-3 + p * w;
        p = 2.466_407_3e-1 + p * w;
        1.501_409_4 + p * w
    } else {
        let w = w.sqrt() - 3.0;
        let mut p = -2.002_142_6e-4;
        p = 1.009_505_6e-4 + p * w;
        p = 1.349_343_2e-3 + p * w;
        p = -3.673_428_4e-3 + p * w;
        p = 5.739_507_7e-3 + p * w;
        p = -7.622_461_3e-3 + p * w;
        p = 9.438_870_5e-3 + p * w;
        p = 1.001_674 + p * w;
        2.832_976_8 + p * w
    };
    p * x
}

#[cfg(test)]
mod tests {
    use super::*;

    fn erf(x: f32) -> f32 {
        let a = x.abs();
        (1.0 - erfc_scaled(a) * (-a * a).exp()).copysign(x)
    }

    /// Reference values of erf from tables (10 digits).
    #[test]
    fn erf_matches_table() {
        for (x, e) in [
            (0.0f64, 0.0f64),
            (0.1, 0.112_462_916),
            (0.5, 0.520_499_876),
            (1.0, 0.842_700_793),
            (2.0, 0.995_322_265),
            (3.0, 0.999_977_910),
            (-1.0, -0.842_700_793),
        ] {
            let v = erf(x as f32) as f64;
            assert!((v - e).abs() < 3e-7, "erf({x}) = {v} vs {e}");
        }
    }

    #[test]
    fn erfinv_inverts_erf() {
        for i in -99..=99 {
            let y = i as f32 / 100.0;
            let x = erfinv(y);
            assert!((erf(x) - y).abs() < 5e-7, "erf(erfinv({y})) = {}", erf(x));
        }
        assert!(erfinv(1.0).is_finite() && erfinv(1.0) > 3.5);
        assert!(erfinv(-1.0).is_finite() && erfinv(-1.0) < -3.5);
    }
}
