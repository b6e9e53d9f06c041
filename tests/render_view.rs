//! The view transforms against real Blender 4.5: tests/fixtures/blender/view_transforms.csv holds
//! what Blender's own "Khronos PBR Neutral" and "Standard" views (with exposure) write for known
//! linear colours (made by tools/blender_view_reference.py). Blender applies PBR Neutral through
//! a 3D lookup table, so it is matched to within 3/255 (1/255 on average); the plain sRGB curve to within 1/1000.

use icefall::render::{View, ViewTransform};

struct Row {
    linear: [f32; 3],
    view: View,
    exposure_ev: f32,
    blender: [f32; 3],
}

fn rows() -> Vec<Row> {
    let text = include_str!("fixtures/blender/view_transforms.csv");
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("r,"))
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let num = |i: usize| f[i].parse::<f32>().unwrap();
            Row {
                linear: [num(0), num(1), num(2)],
                view: match f[3] {
                    "Khronos PBR Neutral" => View::Neutral,
                    "Standard" => View::Standard,
                    other => panic!("unknown view {other}"),
                },
                exposure_ev: num(4),
                blender: [num(5), num(6), num(7)],
            }
        })
        .collect()
}

#[test]
fn views_match_blender_for_greys_colours_and_exposures() {
    let rows = rows();
    assert_eq!(rows.len(), 168);
    for view in [View::Neutral, View::Standard] {
        let tolerance = if view == View::Neutral { 3.0 / 255.0 } else { 1e-3 };
        let (mut worst, mut sum, mut n) = (0.0f32, 0.0f32, 0);
        for r in rows.iter().filter(|r| r.view == view) {
            let t = ViewTransform {
                view,
                exposure_ev: r.exposure_ev,
            };
            let ours = t.display(r.linear);
            for c in 0..3 {
                let e = (ours[c] - r.blender[c]).abs();
                worst = worst.max(e);
                sum += e;
                n += 1;
                assert!(
                    e <= tolerance,
                    "{view:?} {:?} at {} EV: ours {ours:?}, Blender {:?}",
                    r.linear,
                    r.exposure_ev,
                    r.blender
                );
            }
        }
        let mean = sum / n as f32;
        eprintln!(
            "{view:?}: difference from Blender {:.2}/255 at worst, {:.2}/255 on average",
            worst * 255.0,
            mean * 255.0
        );
        assert!(mean <= tolerance / 3.0, "{view:?}: mean difference {mean}");
    }
}

#[test]
fn neutral_keeps_highlights_off_white_where_standard_clips() {
    // The rows above 1 that Standard clips to 255 stay below 255 with PBR Neutral (up to 10).
    for r in rows()
        .iter()
        .filter(|r| r.exposure_ev == 0.0 && r.linear[0] > 1.0 && r.linear[0] <= 10.0)
    {
        let neutral = ViewTransform::default().display8(r.linear);
        assert!(neutral.iter().any(|&c| c < 255), "{:?} -> {neutral:?}", r.linear);
    }
}
