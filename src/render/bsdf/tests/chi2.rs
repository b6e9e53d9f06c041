//! Chi-square goodness-of-fit tests of the samplers against their pdfs (the method of pbrt-v4's
//! and Mitsuba 3's BSDF tests): the sphere of directions is cut into bins, equal in θ and in φ,
//! `sample` fills a histogram, `pdf` integrated over each bin (adaptive Simpson, dω = sin θ dθ dφ)
//! gives the expected counts, bins expecting fewer than 5 samples are pooled,
//! and Pearson's statistic is compared to the χ² distribution. Samples that `sample` rejects
//! form one more bin, expecting N·(1 − ∫pdf). The significance level 1% is shared by all cases
//! (Šidák: each case must have p > 1 − 0.99^(1/cases)). Each case also checks ∫pdf ≤ 1.
//! Bins equal in θ rather than cos θ resolve the nearly-delta lobes at the poles (rough glass at
//! normal incidence refracts into a cone 0.24α wide), which the rejected-sample bin needs.

use std::f64::consts::{PI, TAU};

use glam::{Vec2, Vec3A};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::stats::{chi2_tail, simpson_2d};
use super::{Bsdf, Distribution, ICE, dir_deg, gold, rough_glass, sph};

const THETA_BINS: usize = 32;
const PHI_BINS: usize = 64;
const SAMPLES: usize = 400_000;
const MIN_EXPECTED: f64 = 5.0;
const SIGNIFICANCE: f64 = 0.01;
/// Absolute accuracy of each bin's integrated pdf: 1e-7 · N = 0.04 samples, far below the
/// √(expected) statistical noise.
const INTEGRATION_EPS: f64 = 1e-7;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Group {
    Beckmann,
    Ggx,
    Other,
}

struct Case {
    name: String,
    group: Group,
    bsdf: Bsdf,
    wo: Vec3A,
}

fn cases() -> Vec<Case> {
    let mut cases = Vec::new();
    let mut push = |group, name: String, bsdf, wo| {
        cases.push(Case {
            name,
            group,
            bsdf,
            wo,
        })
    };
    for (group, dist) in [
        (Group::Beckmann, Distribution::Beckmann),
        (Group::Ggx, Distribution::Ggx),
    ] {
        for alpha in [0.05, 0.2, 0.6] {
            for eta in [ICE, 1.0 / ICE] {
                // Normal and grazing incidence on the side the normal points to. With
                // η = 1/1.31 that side is the denser one (the inside of an air bubble's wall
                // seen from the ice), and 80° is beyond the critical angle of 49.8°: (mostly)
                // total internal reflection.
                for theta in [0.0, 80.0] {
                    let name = format!("{dist:?} α={alpha} η={eta:.3} θo={theta}°");
                    push(group, name, rough_glass(eta, alpha, dist), dir_deg(theta, 30.0));
                }
            }
            // Total internal reflection just past the critical angle.
            let name = format!("{dist:?} α={alpha} η=1/1.31 θo=55° (TIR)");
            push(
                group,
                name,
                rough_glass(1.0 / ICE, alpha, dist),
                dir_deg(55.0, 100.0),
            );
            // Viewed from inside the ice (wo.z < 0), at 60°: past the critical angle too.
            let name = format!("{dist:?} α={alpha} η=1.31 θo=120° (inside, TIR)");
            push(group, name, rough_glass(ICE, alpha, dist), dir_deg(120.0, 200.0));
            let name = format!("{dist:?} α={alpha} η=1.31 θo=150° (inside)");
            push(group, name, rough_glass(ICE, alpha, dist), dir_deg(150.0, 200.0));
        }
        // Almost tangent views, where the visible-normal samplers are most stretched.
        for alpha in [0.2, 0.6] {
            let name = format!("{dist:?} α={alpha} η=1.31 θo=89°");
            push(group, name, rough_glass(ICE, alpha, dist), dir_deg(89.0, 300.0));
        }
        for alpha in [0.1, 0.5] {
            for theta in [0.0, 70.0, 160.0] {
                let name = format!("gold {dist:?} α={alpha} θo={theta}°");
                push(Group::Other, name, gold(alpha, dist), dir_deg(theta, 45.0));
            }
        }
    }
    for theta in [30.0, 135.0] {
        let bsdf = Bsdf::Lambert {
            reflectance: Vec3A::splat(0.7),
        };
        push(
            Group::Other,
            format!("lambert θo={theta}°"),
            bsdf,
            dir_deg(theta, 0.0),
        );
    }
    cases
}

fn bin_of(w: Vec3A) -> usize {
    let theta = (w.z as f64).clamp(-1.0, 1.0).acos();
    let c = ((theta / PI * THETA_BINS as f64) as usize).min(THETA_BINS - 1);
    let phi = (w.y as f64).atan2(w.x as f64).rem_euclid(TAU);
    let p = ((phi / TAU * PHI_BINS as f64) as usize).min(PHI_BINS - 1);
    c * PHI_BINS + p
}

/// Sampled and expected counts per bin; the last entry is the rejected samples.
fn histograms(case: &Case, seed: u64) -> (Vec<f64>, Vec<f64>, f64) {
    let nbins = THETA_BINS * PHI_BINS;
    let mut observed = vec![0.0; nbins + 1];
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for _ in 0..SAMPLES {
        let u_lobe: f32 = rng.random();
        let u = Vec2::new(rng.random(), rng.random());
        match case.bsdf.sample(case.wo, u_lobe, u) {
            Some(s) if s.pdf > 0.0 => observed[bin_of(s.wi)] += 1.0,
            _ => observed[nbins] += 1.0,
        }
    }
    let mut expected = vec![0.0; nbins + 1];
    let mut total = 0.0;
    for c in 0..THETA_BINS {
        let t0 = PI * c as f64 / THETA_BINS as f64;
        let t1 = PI * (c + 1) as f64 / THETA_BINS as f64;
        for p in 0..PHI_BINS {
            let p0 = TAU * p as f64 / PHI_BINS as f64;
            let p1 = TAU * (p + 1) as f64 / PHI_BINS as f64;
            // pdf is per solid angle and dω = sin θ dθ dφ.
            let mut pdf = |t: f64, phi: f64| case.bsdf.pdf(case.wo, sph(t, phi)) as f64 * t.sin();
            let integral = simpson_2d(&mut pdf, (t0, t1), (p0, p1), INTEGRATION_EPS);
            expected[c * PHI_BINS + p] = integral * SAMPLES as f64;
            total += integral;
        }
    }
    expected[nbins] = ((1.0 - total) * SAMPLES as f64).max(0.0);
    (observed, expected, total)
}

/// Pearson's χ² with low-expectation bins pooled (as pbrt-v4 does). Returns (χ², dof), or an
/// error when samples land where the pdf is zero.
fn pearson(observed: &[f64], expected: &[f64]) -> Result<(f64, usize), String> {
    let mut order: Vec<usize> = (0..observed.len()).collect();
    order.sort_by(|&a, &b| expected[a].total_cmp(&expected[b]));
    let (mut pooled_obs, mut pooled_exp) = (0.0, 0.0);
    let (mut chi2, mut cells) = (0.0, 0usize);
    for &i in &order {
        let (o, e) = (observed[i], expected[i]);
        if e == 0.0 {
            if o > SAMPLES as f64 * 1e-5 {
                return Err(format!("{o} samples in bin {i} where the pdf is 0"));
            }
            pooled_obs += o;
        } else if e < MIN_EXPECTED || (pooled_exp > 0.0 && pooled_exp < MIN_EXPECTED) {
            pooled_obs += o;
            pooled_exp += e;
        } else {
            chi2 += (o - e) * (o - e) / e;
            cells += 1;
        }
    }
    if pooled_exp > 0.0 {
        chi2 += (pooled_obs - pooled_exp) * (pooled_obs - pooled_exp) / pooled_exp;
        cells += 1;
    }
    Ok((chi2, cells.saturating_sub(1)))
}

fn run_group(group: Group) {
    let all = cases();
    // Šidák-corrected level for each of the cases, so the whole suite fails by chance 1% of runs.
    let level = 1.0 - (1.0 - SIGNIFICANCE).powf(1.0 / all.len() as f64);
    let mut failures = Vec::new();
    for (index, case) in all.iter().enumerate().filter(|(_, c)| c.group == group) {
        let (observed, expected, total) = histograms(case, 0x5eed_0000 + index as u64);
        // The pdf integrates to at most 1 (less where the sampler rejects, e.g. reflections
        // below the surface), up to the quadrature error of 1e-7 per bin.
        if total > 1.0 + 1e-3 {
            failures.push(format!("{}: ∫pdf = {total}", case.name));
        }
        match pearson(&observed, &expected) {
            Ok((chi2, dof)) => {
                let p = chi2_tail(chi2, dof);
                println!(
                    "{}: ∫pdf = {total:.5}, χ² = {chi2:.1}, dof = {dof}, p = {p:.4}",
                    case.name
                );
                if p.is_nan() || p <= level {
                    failures.push(format!("{}: p = {p:.2e} < {level:.2e}", case.name));
                }
            }
            Err(e) => failures.push(format!("{}: {e}", case.name)),
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn chi2_rough_glass_beckmann() {
    run_group(Group::Beckmann);
}

#[test]
fn chi2_rough_glass_ggx() {
    run_group(Group::Ggx);
}

#[test]
fn chi2_conductor_and_lambert() {
    run_group(Group::Other);
}
