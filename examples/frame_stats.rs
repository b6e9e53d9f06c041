//! Statistics of rendered frames that say whether they look right: how many pixels are clipped
//! to white (all three channels 255) or have any channel clipped, and how much the still top
//! third of the picture (the background) changes from one frame to the next (mean absolute
//! difference per channel, in 1/255 steps).
//!
//! ```sh
//! cargo run --release --example frame_stats -- anim/cube_cracked/frames        # every frame
//! cargo run --release --example frame_stats -- anim/cube_cracked/frames 40 50  # frames 40..=50
//! ```

use std::path::{Path, PathBuf};

fn frame(dir: &Path, k: u32) -> PathBuf {
    dir.join(format!("frame_{k:04}.png"))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(dir) = args.first().map(PathBuf::from) else {
        eprintln!("usage: frame_stats FRAMES_DIR [FIRST LAST]");
        std::process::exit(2);
    };
    let (first, last) = match (args.get(1), args.get(2)) {
        (Some(a), Some(b)) => (a.parse()?, b.parse()?),
        _ => (
            1,
            (1..)
                .take_while(|&k| frame(&dir, k).is_file())
                .last()
                .unwrap_or(0),
        ),
    };
    if last < first || !frame(&dir, first).is_file() {
        return Err(format!("{}: no frames {first}..={last}", dir.display()).into());
    }
    let mut previous: Option<image::RgbImage> = None;
    let (mut worst_white, mut worst_any, mut diffs) = (0.0f64, 0.0f64, Vec::new());
    println!("frame  size      white %  any channel %  top third change (1/255)");
    for k in first..=last {
        let img = image::open(frame(&dir, k))?.into_rgb8();
        let n = (img.width() * img.height()) as f64;
        let white = img.pixels().filter(|p| p.0 == [255; 3]).count() as f64 / n * 100.0;
        let any = img.pixels().filter(|p| p.0.contains(&255)).count() as f64 / n * 100.0;
        worst_white = worst_white.max(white);
        worst_any = worst_any.max(any);
        let change = previous.as_ref().map(|prev| {
            let rows = img.height() / 3;
            let mut sum = 0u64;
            for y in 0..rows {
                for x in 0..img.width() {
                    let (a, b) = (img.get_pixel(x, y).0, prev.get_pixel(x, y).0);
                    sum += (0..3).map(|c| a[c].abs_diff(b[c]) as u64).sum::<u64>();
                }
            }
            sum as f64 / (rows * img.width() * 3) as f64
        });
        let shown = change.map_or("-".to_string(), |c| format!("{c:.3}"));
        println!(
            "{k:5}  {:>4}x{:<4}  {white:7.2}  {any:13.2}  {shown}",
            img.width(),
            img.height()
        );
        diffs.extend(change);
        previous = Some(img);
    }
    let mean = diffs.iter().sum::<f64>() / diffs.len().max(1) as f64;
    println!(
        "frames {first}..={last}: worst white {worst_white:.2} %, worst any channel {worst_any:.2} %, \
         mean top-third change {mean:.3}/255"
    );
    Ok(())
}
