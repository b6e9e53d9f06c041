//! e^−x for x ≥ 0, for the filter's weights: a few multiplications instead of a call to `expf`.
//!
//! e^−x = 2^y with y = −x·log2(e). Split y = n + f with n the nearest whole number and
//! |f| ≤ 1/2: 2^n is put straight into the float's exponent bits, and 2^f = e^(f ln 2) is its
//! Taylor series to the sixth power, whose first left-out term is at most (ln 2 / 2)^7 / 7! ≈
//! 1.2·10⁻⁷ of the result, about the rounding of an f32. Rounding y itself costs about x·2⁻²⁴
//! relative (5·10⁻⁶ at the top of the range), far below what a weight needs.

/// e^−x for x ≥ 0 (and 0 for x beyond f32's normal range, or NaN).
#[inline(always)]
pub fn exp_neg(x: f32) -> f32 {
    // Below 2^−126 the result would be a subnormal number; the filter's weights lose nothing
    // by its being 0.
    if x.is_nan() || x >= 87.0 {
        return 0.0;
    }
    let y = -x * std::f32::consts::LOG2_E;
    let n = y.round();
    let f = (y - n) * std::f32::consts::LN_2;
    // e^f, Horner form of 1 + f + f²/2 + … + f⁶/720.
    let p = 1.0
        + f * (1.0
            + f * (1.0 / 2.0 + f * (1.0 / 6.0 + f * (1.0 / 24.0 + f * (1.0 / 120.0 + f * (1.0 / 720.0))))));
    // 2^n for n in −126..=0: the biased exponent n + 127 in bits 23..31.
    p * f32::from_bits(((n as i32 + 127) as u32) << 23)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn agrees_with_the_library_exponential() {
        // Every 1/1000 from 0 to 87, against f64: the error is the rounding of y = −x·log2(e)
        // in f32, about x·2⁻²⁴ relative (5·10⁻⁶ at x = 87), plus the series' 10⁻⁷.
        let mut worst = 0.0f64;
        for i in 0..87_000 {
            let x = i as f32 * 1e-3;
            let exact = (-f64::from(x)).exp();
            let got = f64::from(exp_neg(x));
            worst = worst.max((got - exact).abs() / exact);
        }
        assert!(worst < 1e-5, "worst relative error {worst}");
        assert_eq!(exp_neg(0.0), 1.0);
        assert_eq!(exp_neg(100.0), 0.0);
        assert_eq!(exp_neg(f32::INFINITY), 0.0);
        assert_eq!(exp_neg(f32::NAN), 0.0);
    }
}
