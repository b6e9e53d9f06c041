//! Numerical helpers for the statistical tests: adaptive Simpson quadrature and the
//! chi-square tail probability.

/// ∫ f over [a, b] by adaptive Simpson quadrature to absolute tolerance `eps`. The interval is
/// first cut into `PRESPLIT` pieces so that a narrow peak cannot hide between the first samples.
pub fn simpson(f: &mut dyn FnMut(f64) -> f64, a: f64, b: f64, eps: f64, depth: u32) -> f64 {
    const PRESPLIT: usize = 4;
    let h = (b - a) / PRESPLIT as f64;
    let mut sum = 0.0;
    let mut fa = f(a);
    for i in 0..PRESPLIT {
        let (x0, x1) = (a + h * i as f64, a + h * (i + 1) as f64);
        let (fm, fb) = (f(0.5 * (x0 + x1)), f(x1));
        let whole = h / 6.0 * (fa + 4.0 * fm + fb);
        sum += simpson_rec(f, x0, x1, fa, fm, fb, whole, eps / PRESPLIT as f64, depth);
        fa = fb;
    }
    sum
}

#[allow(clippy::too_many_arguments)]
fn simpson_rec(
    f: &mut dyn FnMut(f64) -> f64,
    a: f64,
    b: f64,
    fa: f64,
    fm: f64,
    fb: f64,
    whole: f64,
    eps: f64,
    depth: u32,
) -> f64 {
    let m = 0.5 * (a + b);
    let (lm, rm) = (0.5 * (a + m), 0.5 * (m + b));
    let (flm, frm) = (f(lm), f(rm));
    let left = (m - a) / 6.0 * (fa + 4.0 * flm + fm);
    let right = (b - m) / 6.0 * (fm + 4.0 * frm + fb);
    let delta = left + right - whole;
    if depth == 0 || delta.abs() <= 15.0 * eps {
        return left + right + delta / 15.0;
    }
    simpson_rec(f, a, m, fa, flm, fm, left, 0.5 * eps, depth - 1)
        + simpson_rec(f, m, b, fm, frm, fb, right, 0.5 * eps, depth - 1)
}

/// ∫∫ f(x, y) over [x0, x1] × [y0, y1], nested adaptive Simpson.
pub fn simpson_2d(
    f: &mut dyn FnMut(f64, f64) -> f64,
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
    eps: f64,
) -> f64 {
    let inner_eps = eps / (x1 - x0).max(1e-300);
    let mut outer = |x: f64| simpson(&mut |y| f(x, y), y0, y1, inner_eps, 8);
    simpson(&mut outer, x0, x1, eps, 8)
}

/// ln Γ(x) for x > 0 (Lanczos, g = 7, 9 terms; relative error ~1e-15).
fn ln_gamma(x: f64) -> f64 {
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    let x = x - 1.0;
    let t = x + 7.5;
    let mut s = C[0];
    for (i, c) in C.iter().enumerate().skip(1) {
        s += c / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + s.ln()
}

/// Q(a, x) = Γ(a, x)/Γ(a), the regularised upper incomplete gamma function: a power series
/// below x = a + 1, a continued fraction (modified Lentz) above.
fn gamma_q(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 1.0;
    }
    let log_prefactor = -x + a * x.ln() - ln_gamma(a);
    if x < a + 1.0 {
        let (mut term, mut sum, mut ap) = (1.0 / a, 1.0 / a, a);
        for _ in 0..10_000 {
            ap += 1.0;
            term *= x / ap;
            sum += term;
            if term.abs() < sum.abs() * 1e-15 {
                break;
            }
        }
        1.0 - sum * log_prefactor.exp()
    } else {
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..10_000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let delta = d * c;
            h *= delta;
            if (delta - 1.0).abs() < 1e-15 {
                break;
            }
        }
        log_prefactor.exp() * h
    }
}

/// P(χ² ≥ `chi2`) for `dof` degrees of freedom.
pub fn chi2_tail(chi2: f64, dof: usize) -> f64 {
    gamma_q(0.5 * dof as f64, 0.5 * chi2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chi2_tail_matches_tables() {
        // Critical values from standard tables: P(χ²_k ≥ x).
        for (x, k, p) in [
            (3.841_459, 1, 0.05),
            (6.634_897, 1, 0.01),
            (18.307_04, 10, 0.05),
            (124.342_1, 100, 0.05),
            (135.806_7, 100, 0.01),
        ] {
            let q = chi2_tail(x, k);
            assert!(
                (q - p).abs() < 1e-5 * p.max(1e-3) * 100.0,
                "k={k} x={x}: {q} vs {p}"
            );
        }
    }

    #[test]
    fn simpson_integrates_a_peak() {
        // ∫∫ of a narrow Gaussian of total mass 1 (σ = 0.03) over the unit square around it.
        let s = 0.03f64;
        let mut g = |x: f64, y: f64| {
            (-((x - 0.3).powi(2) + (y - 0.6).powi(2)) / (2.0 * s * s)).exp()
                / (2.0 * std::f64::consts::PI * s * s)
        };
        let v = simpson_2d(&mut g, (0.0, 1.0), (0.0, 1.0), 1e-8);
        assert!((v - 1.0).abs() < 1e-5, "{v}");
    }
}
