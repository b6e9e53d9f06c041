//! icefall's rough glass and rough metal against Mitsuba 3's `roughdielectric` and
//! `roughconductor` (the same models: Walter et al. 2007, visible-normal sampling): `eval` and
//! `pdf` on a grid of (distribution, α, η, wo, wi), from tests/fixtures/mitsuba_*.json, written
//! by tools/mitsuba_bsdf_reference.py. Mitsuba's eval includes |cos θi| and its `si.wi` is our
//! `wo` (see the script).
//!
//! Tolerance: GGX to a relative 1.5e-5 (f32 rounding; measured 1e-5). Beckmann to a relative 1%
//! (measured 0.55%): Mitsuba's Smith G1 for Beckmann is Walter's rational approximation,
//! icefall's the exact erf form that its visible-normal sampler inverts (so that the sampler
//! and the pdf agree). Both plus 2e-7 absolute for the ill-conditioned far tails (`ABSOLUTE`).

use glam::Vec3A;

use super::{Distribution, gold, rough_glass};

/// GGX: both sides are the same formulas in f32, measured to agree within 1e-5.
const GGX_RELATIVE: f32 = 1.5e-5;
/// The far tails (values far below the median, about 6e-3): transmission within a degree of the
/// critical angle, where 1 - F has an infinite slope in cos θt, differs by up to 0.4 % relative
/// (2e-7 absolute) between the two f32 evaluations, each off a double-precision evaluation by a few
/// 0.1 %.
const ABSOLUTE: f32 = 2e-7;

const DIELECTRIC: &str = include_str!("../../../../tests/fixtures/mitsuba_roughdielectric.json");
const CONDUCTOR: &str = include_str!("../../../../tests/fixtures/mitsuba_roughconductor.json");

/// The rows of a fixture, each with its distribution and the relative tolerance for it.
fn rows(fixture: &str) -> Vec<(Distribution, f32, Vec<f32>)> {
    let doc: serde_json::Value = serde_json::from_str(fixture).expect("fixture is JSON");
    let rows = doc["rows"].as_array().expect("rows");
    rows.iter()
        .map(|row| {
            let row = row.as_array().expect("row");
            let (distribution, rel) = match row[0].as_str() {
                Some("beckmann") => (Distribution::Beckmann, 1e-2),
                Some("ggx") => (Distribution::Ggx, GGX_RELATIVE),
                other => panic!("distribution {other:?}"),
            };
            let nums = row[1..]
                .iter()
                .map(|v| v.as_f64().expect("number") as f32)
                .collect();
            (distribution, rel, nums)
        })
        .collect()
}

fn close(ours: f32, theirs: f32, rel: f32) -> bool {
    (ours - theirs).abs() <= rel * ours.abs().max(theirs.abs()) + ABSOLUTE
}

#[test]
fn rough_glass_matches_mitsuba_roughdielectric() {
    let rows = rows(DIELECTRIC);
    assert!(rows.len() >= 600, "{} rows", rows.len());
    let (mut worst_beckmann, mut worst_ggx, mut nonzero) = (0.0f32, 0.0f32, 0);
    for (distribution, rel, n) in rows {
        let (alpha, eta) = (n[0], n[1]);
        let wo = Vec3A::new(n[2], n[3], n[4]);
        let wi = Vec3A::new(n[5], n[6], n[7]);
        let (eval_cos, pdf) = (n[8], n[9]);
        let bsdf = rough_glass(eta, alpha, distribution);
        let ours_eval_cos = bsdf.eval(wo, wi).x * wi.z.abs();
        let ours_pdf = bsdf.pdf(wo, wi);
        let what = format!("{distribution:?} α={alpha} η={eta} wo={wo} wi={wi}");
        assert!(
            close(ours_eval_cos, eval_cos, rel),
            "{what}: f·cos {ours_eval_cos} vs Mitsuba {eval_cos}"
        );
        assert!(
            close(ours_pdf, pdf, rel),
            "{what}: pdf {ours_pdf} vs Mitsuba {pdf}"
        );
        if eval_cos > 1e-4 {
            nonzero += 1;
            let r = ((ours_eval_cos - eval_cos) / eval_cos)
                .abs()
                .max(((ours_pdf - pdf) / pdf.max(1e-30)).abs());
            match distribution {
                Distribution::Beckmann => worst_beckmann = worst_beckmann.max(r),
                Distribution::Ggx => worst_ggx = worst_ggx.max(r),
            }
        }
    }
    println!("worst relative difference: Beckmann {worst_beckmann:e}, GGX {worst_ggx:e}");
    // The grid must exercise the model, not only its zeros.
    assert!(nonzero > 200, "only {nonzero} nonzero reference values");
}

#[test]
fn gold_matches_mitsuba_roughconductor() {
    let rows = rows(CONDUCTOR);
    assert!(rows.len() >= 90, "{} rows", rows.len());
    let mut nonzero = 0;
    for (distribution, rel, n) in rows {
        let alpha = n[0];
        let wo = Vec3A::new(n[1], n[2], n[3]);
        let wi = Vec3A::new(n[4], n[5], n[6]);
        let (eval_cos, pdf) = (Vec3A::new(n[7], n[8], n[9]), n[10]);
        let bsdf = gold(alpha, distribution);
        let ours = bsdf.eval(wo, wi) * wi.z.abs();
        let ours_pdf = bsdf.pdf(wo, wi);
        let what = format!("gold {distribution:?} α={alpha} wo={wo} wi={wi}");
        for c in 0..3 {
            assert!(
                close(ours[c], eval_cos[c], rel),
                "{what}: f·cos {ours} vs Mitsuba {eval_cos}"
            );
        }
        assert!(
            close(ours_pdf, pdf, rel),
            "{what}: pdf {ours_pdf} vs Mitsuba {pdf}"
        );
        nonzero += usize::from(eval_cos.x > 1e-4);
    }
    assert!(nonzero > 60, "only {nonzero} nonzero reference values");
}
