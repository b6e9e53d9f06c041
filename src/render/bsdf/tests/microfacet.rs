//! The microfacet distributions: normalisation of D, of the visible normals (which holds only
//! with the exact Smith Λ), and the meaning of α.

use std::f64::consts::{FRAC_PI_2, TAU};

use glam::Vec3A;

use super::super::microfacet::Microfacet;
use super::stats::simpson;
use super::{Distribution, dir_deg, sph};

const DISTRIBUTIONS: [Distribution; 2] = [Distribution::Beckmann, Distribution::Ggx];

/// ∫ g(θ, φ) sin θ dθ dφ over the upper hemisphere, cut into many θ pieces so that lobes as
/// narrow as α = 0.05 are resolved.
fn hemisphere_integral(g: &dyn Fn(f64, f64) -> f64) -> f64 {
    let pieces = 200;
    let mut total = 0.0;
    for i in 0..pieces {
        let (t0, t1) = (
            FRAC_PI_2 * i as f64 / pieces as f64,
            FRAC_PI_2 * (i + 1) as f64 / pieces as f64,
        );
        let mut over_theta = |t: f64| simpson(&mut |p: f64| g(t, p), 0.0, TAU, 1e-9, 6) * t.sin();
        total += simpson(&mut over_theta, t0, t1, 1e-9, 6);
    }
    total
}

/// The facets project onto the macro surface exactly: ∫ D(m) cos θm dωm = 1.
#[test]
fn projected_facet_area_is_one() {
    for d in DISTRIBUTIONS {
        for alpha in [0.05, 0.3, 1.0] {
            let mf = Microfacet::new(alpha, d);
            let i = hemisphere_integral(&|t, p| {
                let m = sph(t, p);
                mf.d(m) as f64 * m.z as f64
            });
            assert!((i - 1.0).abs() < 2e-4, "{d:?} α={alpha}: ∫D cos = {i}");
        }
    }
}

/// The visible normals are a distribution: ∫ G1(w, m) max(0, w·m) D(m) dωm = cos θw, the
/// projected area of the macro surface (Heitz 2014, eq. 16).
#[test]
fn visible_normals_integrate_to_one() {
    for d in DISTRIBUTIONS {
        for alpha in [0.05, 0.3, 1.0] {
            let mf = Microfacet::new(alpha, d);
            for theta in [0.0, 45.0, 80.0, 88.0] {
                let w = dir_deg(theta, 30.0);
                let i = hemisphere_integral(&|t, p| mf.visible_pdf(w, sph(t, p)) as f64);
                assert!((i - 1.0).abs() < 1e-3, "{d:?} α={alpha} θ={theta}°: ∫D_w = {i}");
            }
        }
    }
}

/// α keeps the seed paper's meaning for Beckmann: facet normals drawn as
/// θm = atan(α √(−ln(1 − u))) follow D(m) cos θm, i.e. P(θm < θ) = 1 − exp(−tan²θ / α²).
#[test]
fn beckmann_alpha_matches_the_seed() {
    let alpha = 0.3;
    let mf = Microfacet::new(alpha as f32, Distribution::Beckmann);
    for theta_max in [0.1, 0.3, 0.6, 1.0] {
        let mut g = |t: f64| mf.d(sph(t, 0.0)) as f64 * t.cos() * t.sin() * TAU;
        let cdf = simpson(&mut g, 0.0, theta_max, 1e-10, 10);
        let expected = 1.0 - (-theta_max.tan().powi(2) / (alpha * alpha)).exp();
        assert!(
            (cdf - expected).abs() < 1e-5,
            "θ={theta_max}: {cdf} vs {expected}"
        );
    }
}

/// Smith masking G1 in closed form at a few points: GGX 2/(1 + √(1 + α² tan²θ)); Beckmann
/// 1/(1 + Λ) with Λ(a) = (e^(−a²)/(a√π) − erfc(a))/2, a = 1/(α tan θ) (values from f64).
#[test]
fn smith_g1_known_values() {
    let w = dir_deg(60.0, 0.0);
    let ggx = Microfacet::new(0.5, Distribution::Ggx).g1(w, Vec3A::Z);
    let expected = 2.0 / (1.0 + (1.0 + 0.25 * 3.0f32).sqrt());
    assert!((ggx - expected).abs() < 1e-6, "{ggx} vs {expected}");
    // a = 1/(0.5·√3) = 1.1547: Λ = 0.0131619 → G1 = 0.987009.
    let beckmann = Microfacet::new(0.5, Distribution::Beckmann).g1(w, Vec3A::Z);
    assert!((beckmann - 0.987_009).abs() < 2e-6, "{beckmann}");
    // A facet seen from behind is masked entirely.
    assert_eq!(
        Microfacet::new(0.5, Distribution::Ggx).g1(w, dir_deg(80.0, 180.0)),
        0.0
    );
}
