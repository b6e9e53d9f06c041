//! The denoiser's time per frame:
//!
//! `cargo run --release --example denoise_time -- SCENE MATERIALS|- WxH SPP RUNS`
//!
//! renders SCENE once with its feature images (the scene's camera; a scene without camera or
//! lights gets `icefall render`'s defaults), then denoises that frame RUNS times and prints
//! each run's wall time and CPU time (all the process's threads, from Linux's
//! /proc/self/task/*/schedstat) and the medians. Run it with `RAYON_NUM_THREADS=1` for one core.

mod common;
use std::time::Instant;

use icefall::render::Renderer;
use icefall::render::denoise::denoise;

/// CPU time of all the process's threads so far, in seconds (0 where /proc is missing).
fn cpu_seconds() -> f64 {
    let Ok(tasks) = std::fs::read_dir("/proc/self/task") else {
        return 0.0;
    };
    tasks
        .filter_map(|t| std::fs::read_to_string(t.ok()?.path().join("schedstat")).ok())
        .filter_map(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .sum::<f64>()
        * 1e-9
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [scene, materials, size, spp, runs] = args.as_slice() else {
        anyhow::bail!("usage: denoise_time SCENE MATERIALS|- WxH SPP RUNS");
    };
    let (scene, width, height) = common::load(scene, materials, size)?;
    let renderer = Renderer::new(&scene)?;
    let settings = common::settings(width, height, spp.parse()?, 1, false);
    let (film, features) = renderer.render_with_features(&settings, &|_| {});
    let (mut wall, mut cpu) = (Vec::new(), Vec::new());
    for _ in 0..runs.parse::<usize>()? {
        let (t, c) = (Instant::now(), cpu_seconds());
        let out = denoise(&film, &features);
        wall.push(t.elapsed().as_secs_f64());
        cpu.push(cpu_seconds() - c);
        std::hint::black_box(out);
    }
    let show = |v: &[f64]| {
        v.iter()
            .map(|t| format!("{:.0}", 1e3 * t))
            .collect::<Vec<_>>()
            .join(" ")
    };
    println!(
        "{width}x{height} wall ms: {}; CPU ms: {}",
        show(&wall),
        show(&cpu)
    );
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        1e3 * v[v.len() / 2]
    };
    println!(
        "median wall {:.1} ms, CPU {:.1} ms",
        median(&mut wall),
        median(&mut cpu)
    );
    Ok(())
}
