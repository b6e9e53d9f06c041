//! Properties every BSDF must have, checked numerically: consistency of `sample` with
//! `eval`/`pdf`, energy conservation (white furnace), the smooth limit of rough glass,
//! reciprocity, and finite values for degenerate inputs.

use glam::{Vec2, Vec3A};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::super::fresnel;
use super::{Bsdf, Distribution, ICE, dir_deg, gold, rough_glass};

const DISTRIBUTIONS: [Distribution; 2] = [Distribution::Beckmann, Distribution::Ggx];

/// Every non-delta BSDF the tests know, with a name.
fn rough_bsdfs() -> Vec<(String, Bsdf)> {
    let mut v = vec![(
        "lambert".to_string(),
        Bsdf::Lambert {
            reflectance: Vec3A::new(0.2, 0.5, 0.8),
        },
    )];
    for d in DISTRIBUTIONS {
        for alpha in [0.01, 0.05, 0.2, 0.6, 1.0] {
            for eta in [ICE, 1.0 / ICE, 1.5] {
                v.push((format!("{d:?} α={alpha} η={eta}"), rough_glass(eta, alpha, d)));
            }
            v.push((format!("gold {d:?} α={alpha}"), gold(alpha, d)));
        }
    }
    v
}

fn uniform_sphere(rng: &mut ChaCha8Rng) -> Vec3A {
    let z: f32 = 2.0 * rng.random::<f32>() - 1.0;
    let phi = std::f32::consts::TAU * rng.random::<f32>();
    let r = (1.0 - z * z).max(0.0).sqrt();
    Vec3A::new(r * phi.cos(), r * phi.sin(), z)
}

fn random_u(rng: &mut ChaCha8Rng) -> (f32, Vec2) {
    (rng.random(), Vec2::new(rng.random(), rng.random()))
}

/// `sample` returns what `eval` and `pdf` say: weight = f·|cos θi|/pdf and the same pdf.
/// Relative tolerance 1e-3 (f32: `eval`/`pdf` rebuild the half vector from wo and wi).
#[test]
fn sample_weight_is_eval_cos_over_pdf() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut worst = 0.0f32;
    for (name, bsdf) in rough_bsdfs() {
        let mut checked = 0;
        for _ in 0..4000 {
            let wo = uniform_sphere(&mut rng);
            let (ul, u) = random_u(&mut rng);
            let Some(s) = bsdf.sample(wo, ul, u) else {
                continue;
            };
            assert!(!s.specular, "{name}");
            assert!(
                (s.wi.length() - 1.0).abs() < 1e-4,
                "{name}: |wi| = {}",
                s.wi.length()
            );
            let pdf = bsdf.pdf(wo, s.wi);
            let f = bsdf.eval(wo, s.wi);
            // Skip grazing directions where f32 cannot reproduce the half vector.
            if s.wi.z.abs() < 1e-3 || wo.z.abs() < 1e-3 || pdf < 1e-4 {
                continue;
            }
            let expected = f * s.wi.z.abs() / pdf;
            let rel_pdf = (s.pdf - pdf).abs() / pdf;
            let rel_w = ((s.weight - expected).abs() / expected.max(Vec3A::splat(1e-6))).max_element();
            worst = worst.max(rel_pdf).max(rel_w);
            assert!(
                rel_pdf < 1e-3 && rel_w < 1e-3,
                "{name}: wo={wo} wi={} pdf {} vs {pdf}, weight {} vs {expected}",
                s.wi,
                s.pdf,
                s.weight
            );
            checked += 1;
        }
        assert!(checked > 1000, "{name}: only {checked} samples checked");
    }
    println!("worst relative mismatch {worst:e}");
}

/// The energy fraction reflected plus transmitted for light arriving along wo, estimated by
/// sampling (mean of the weights). Transmission weights are multiplied by η'² = (η_i/η_o)² to
/// undo the radiance scaling: radiance is not conserved across an interface, flux is. (By
/// reciprocity, ∫ f(wo, wi) η'² |cos θi| dωi = ∫ f(wi, wo) |cos θi| dωi, the albedo of light
/// arriving from wo.) Returns (reflected, transmitted, standard error of the sum).
fn albedo(bsdf: &Bsdf, eta: f32, wo: Vec3A, n: usize, seed: u64) -> (f64, f64, f64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut r, mut t, mut sq) = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..n {
        let (ul, u) = random_u(&mut rng);
        let Some(s) = bsdf.sample(wo, ul, u) else {
            continue;
        };
        let w = s.weight.x as f64;
        let e = if s.wi.z * wo.z > 0.0 {
            r += w;
            w
        } else {
            let etap = if wo.z > 0.0 { eta } else { 1.0 / eta } as f64;
            t += w * etap * etap;
            w * etap * etap
        };
        sq += e * e;
    }
    let n = n as f64;
    let mean = (r + t) / n;
    let var = (sq / n - mean * mean).max(0.0);
    (r / n, t / n, (var / n).sqrt())
}

/// White furnace: rough glass (tint 1) never creates energy, from either side, for any
/// incidence: albedo ≤ 1 + 4 standard errors. The single-scattering model loses the energy of
/// light that would scatter between facets, so it is below 1, more so when rough and grazing;
/// at α = 0.05 and θ ≤ 60° the loss is below 2%.
#[test]
fn rough_glass_white_furnace() {
    let mut seed = 100;
    for d in DISTRIBUTIONS {
        for alpha in [0.05, 0.2, 0.6, 1.0] {
            for eta in [ICE, 1.0 / ICE] {
                for theta in [0.0, 30.0, 60.0, 80.0, 89.0, 100.0, 130.0, 170.0] {
                    let bsdf = rough_glass(eta, alpha, d);
                    let wo = dir_deg(theta, 10.0);
                    seed += 1;
                    let (r, t, se) = albedo(&bsdf, eta, wo, 20_000, seed);
                    let a = r + t;
                    let what = format!("{d:?} α={alpha} η={eta} θo={theta}°: R={r:.4} T={t:.4}");
                    assert!(a <= 1.0 + 4.0 * se + 1e-6, "{what}: albedo {a} > 1");
                    if alpha == 0.05 && (theta <= 60.0 || theta >= 120.0) {
                        assert!(a > 0.98, "{what}: albedo {a}");
                    }
                }
            }
        }
    }
}

/// As α → 0 rough glass becomes smooth glass: the reflected and transmitted energy fractions
/// converge to F(θo) and 1 − F(θo). At α = 0.005 they agree within 0.005, at α = 0.02 within
/// 0.02 (the rough error is O(α); sampling noise is ~0.001 with 40k samples). The angles stay
/// 15° away from the critical angle (49.8°), where F is steep and the O(α) constant large.
#[test]
fn rough_glass_tends_to_smooth_glass() {
    let mut seed = 1000;
    for d in DISTRIBUTIONS {
        for eta in [ICE, 1.0 / ICE] {
            for theta in [0.0, 20.0, 35.0, 70.0, 125.0, 155.0] {
                let wo = dir_deg(theta, 0.0);
                let f = fresnel::dielectric(wo.z, eta) as f64;
                for (alpha, tol) in [(0.02, 0.02), (0.005, 0.005)] {
                    seed += 1;
                    let (r, t, _) = albedo(&rough_glass(eta, alpha, d), eta, wo, 40_000, seed);
                    let err = (r - f).abs().max((t - (1.0 - f)).abs());
                    assert!(
                        err < tol,
                        "{d:?} η={eta} θo={theta}° α={alpha}: R={r} T={t}, Fresnel {f}"
                    );
                }
            }
        }
    }
}

/// Reciprocity of the radiance BSDF (Veach 1997, eq. 5.14): with η(w) the IOR of the medium on
/// w's side (1 above, η below),
///     f(wo, wi) / η(wo)² = f(wi, wo) / η(wi)²,
/// i.e. plain symmetry for reflection and a factor η'² between the two transmission directions.
/// Checked to a relative 1e-3 on pairs where f is not tiny: wo uniform, wi sampled.
#[test]
fn reciprocity_with_eta_squared() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for (name, bsdf) in rough_bsdfs() {
        let eta = match bsdf {
            Bsdf::RoughDielectric { eta, .. } => eta,
            _ => 1.0,
        };
        let ior = |w: Vec3A| if w.z > 0.0 { 1.0 } else { eta };
        let mut checked = 0;
        for _ in 0..2_000 {
            let wo = uniform_sphere(&mut rng);
            let (ul, u) = random_u(&mut rng);
            let Some(wi) = bsdf.sample(wo, ul, u).map(|s| s.wi) else {
                continue;
            };
            if wo.z.abs() < 1e-2 || wi.z.abs() < 1e-2 {
                continue;
            }
            let a = bsdf.eval(wo, wi) / (ior(wo) * ior(wo));
            let b = bsdf.eval(wi, wo) / (ior(wi) * ior(wi));
            let scale = a.max(b).max_element();
            if scale < 1e-3 {
                continue;
            }
            let rel = (a - b).abs().max_element() / scale;
            assert!(rel < 1e-3, "{name}: wo={wo} wi={wi}: {a} vs {b}");
            checked += 1;
        }
        assert!(checked > 200, "{name}: only {checked} pairs checked");
    }
}

fn assert_finite_sample(name: &str, bsdf: &Bsdf, wo: Vec3A, ul: f32, u: Vec2) {
    if let Some(s) = bsdf.sample(wo, ul, u) {
        assert!(
            s.wi.is_finite() && s.weight.is_finite() && s.pdf.is_finite(),
            "{name}: sample({wo}, {ul}, {u}) = {s:?}"
        );
        assert!(s.weight.min_element() >= 0.0 && s.pdf >= 0.0, "{name}: {s:?}");
        assert!((s.wi.length() - 1.0).abs() < 1e-3, "{name}: {s:?}");
    }
}

/// No NaN or Inf, and nothing negative, for grazing and degenerate directions: wo or wi in the
/// tangent plane, wi = ±wo, wo along the normal, directions a hair off the plane, and the
/// extreme random numbers.
#[test]
fn degenerate_inputs_give_finite_values() {
    let mut bsdfs = rough_bsdfs();
    for d in DISTRIBUTIONS {
        bsdfs.push(("smooth rough glass".into(), rough_glass(ICE, 1e-4, d)));
        bsdfs.push(("smooth gold".into(), gold(0.0, d)));
        bsdfs.push(("rough glass α=3".into(), rough_glass(ICE, 3.0, d)));
        bsdfs.push(("rough index-matched".into(), rough_glass(1.0, 0.3, d)));
    }
    bsdfs.push((
        "glass".into(),
        Bsdf::Dielectric {
            tint: Vec3A::ONE,
            eta: ICE,
        },
    ));
    bsdfs.push((
        "mirror".into(),
        Bsdf::Mirror {
            reflectance: Vec3A::ONE,
        },
    ));
    let mut dirs = vec![
        Vec3A::Z,
        -Vec3A::Z,
        Vec3A::X,
        Vec3A::new(0.6, 0.8, 0.0),
        Vec3A::new(1.0, 0.0, 1e-7).normalize(),
        Vec3A::new(1.0, 0.0, -1e-7).normalize(),
        Vec3A::new(1e-7, 0.0, 1.0).normalize(),
        Vec3A::new(0.0, 1e-4, -1.0).normalize(),
    ];
    for t in [1.0, 45.0, 89.9, 90.1, 135.0, 179.0] {
        dirs.push(dir_deg(t, 37.0));
    }
    let us = [0.0, 0.5, 1.0 - f32::EPSILON / 2.0];
    for (name, bsdf) in &bsdfs {
        for &wo in &dirs {
            let mut wis = dirs.clone();
            wis.extend([wo, -wo, Vec3A::new(-wo.x, -wo.y, wo.z)]);
            for wi in wis {
                let f = bsdf.eval(wo, wi);
                let p = bsdf.pdf(wo, wi);
                assert!(
                    f.is_finite() && f.min_element() >= 0.0,
                    "{name}: f({wo}, {wi}) = {f}"
                );
                assert!(p.is_finite() && p >= 0.0, "{name}: pdf({wo}, {wi}) = {p}");
            }
            for ul in us {
                for ux in us {
                    for uy in us {
                        assert_finite_sample(name, bsdf, wo, ul, Vec2::new(ux, uy));
                    }
                }
            }
        }
    }
}

/// Smooth glass: reflection with probability F and weight 1; refraction obeys Snell's law with
/// weight 1/η'²; total internal reflection past the critical angle.
#[test]
fn smooth_glass_splits_by_fresnel() {
    let glass = Bsdf::Dielectric {
        tint: Vec3A::new(1.0, 0.9, 0.8),
        eta: ICE,
    };
    let wo = dir_deg(40.0, 0.0);
    let f = fresnel::dielectric(wo.z, ICE);
    let r = glass.sample(wo, f * 0.999, Vec2::ZERO).unwrap();
    assert!(r.specular && (r.wi - Vec3A::new(-wo.x, -wo.y, wo.z)).length() < 1e-6);
    assert_eq!(r.weight, Vec3A::ONE);
    let t = glass.sample(wo, f * 1.001, Vec2::ZERO).unwrap();
    // Snell: sin θt = sin θo / η, on the other side, in the plane of incidence.
    assert!(t.wi.z < 0.0 && t.wi.x < 0.0 && t.wi.y.abs() < 1e-6);
    assert!((t.wi.x.abs() - wo.x / ICE).abs() < 1e-6);
    assert!((t.weight - Vec3A::new(1.0, 0.9, 0.8) / (ICE * ICE)).length() < 1e-6);
    // From inside at 60° (critical angle 49.8°): always reflected.
    let inside = dir_deg(120.0, 0.0);
    let s = glass.sample(inside, 0.999, Vec2::ZERO).unwrap();
    assert!(s.wi.z < 0.0 && s.weight == Vec3A::ONE);
    // From inside at 30°: refraction out, radiance scaled by η² (η' = 1/1.31).
    let inside = dir_deg(150.0, 0.0);
    let s = glass.sample(inside, 0.999, Vec2::ZERO).unwrap();
    assert!(s.wi.z > 0.0 && (s.weight.x - ICE * ICE).abs() < 1e-5);
    assert!(glass.is_specular() && glass.eval(wo, t.wi) == Vec3A::ZERO);
    // Index-matched rough glass is no interface at all: straight through, as a delta.
    let matched = rough_glass(1.0, 0.3, Distribution::Ggx);
    let s = matched.sample(wo, 0.5, Vec2::new(0.3, 0.7)).unwrap();
    assert!(matched.is_specular() && s.specular && (s.wi + wo).length() < 1e-6);
    assert_eq!(s.weight, Vec3A::ONE);
}
