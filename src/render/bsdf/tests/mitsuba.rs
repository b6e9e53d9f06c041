//! icefall's rough glass against Mitsuba 3's `roughdielectric` (Walter et al. 2007 with
//! visible-normal sampling, the same model): `eval` and `pdf` on a grid of (distribution, α,
//! η, wo, wi), from tests/fixtures/mitsuba_roughdielectric.json, written by
//! tools/mitsuba_bsdf_reference.py. Mitsuba's eval includes |cos θi| and its `si.wi` is our
//! `wo` (see the script).
//!
//! Tolerance: GGX to a relative 1e-4 (f32 rounding; measured 1e-5). Beckmann to a relative 1%
//! (measured 0.55%): Mitsuba's Smith G1 for Beckmann is Walter's rational approximation,
//! icefall's the exact erf form that its visible-normal sampler inverts (so that the sampler
//! and the pdf agree). Values below 1e-4 (far tails) are compared absolutely to 1e-4.

use glam::Vec3A;

use super::{Distribution, rough_glass};

const FIXTURE: &str = include_str!("../../../../tests/fixtures/mitsuba_roughdielectric.json");

fn close(ours: f32, theirs: f32, rel: f32) -> bool {
    (ours - theirs).abs() <= rel * ours.abs().max(theirs.abs()) + 1e-4
}

#[test]
fn rough_glass_matches_mitsuba_roughdielectric() {
    let doc: serde_json::Value = serde_json::from_str(FIXTURE).expect("fixture is JSON");
    let rows = doc["rows"].as_array().expect("rows");
    assert!(rows.len() >= 600, "{} rows", rows.len());
    let (mut worst_beckmann, mut worst_ggx, mut nonzero) = (0.0f32, 0.0f32, 0);
    for row in rows {
        let num = |i: usize| row[i].as_f64().expect("number") as f32;
        let (distribution, rel) = match row[0].as_str() {
            Some("beckmann") => (Distribution::Beckmann, 1e-2),
            Some("ggx") => (Distribution::Ggx, 1e-4),
            other => panic!("distribution {other:?}"),
        };
        let (alpha, eta) = (num(1), num(2));
        let wo = Vec3A::new(num(3), num(4), num(5));
        let wi = Vec3A::new(num(6), num(7), num(8));
        let (eval_cos, pdf) = (num(9), num(10));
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
