//! Path tracing throughput on the Cornell box with a cracked ice cube (smooth glass, IOR 1.31):
//! criterion times a 320x180 frame at 4 spp, then one full 320x180, 64 spp, max depth 16 frame
//! prints its Msamples/s (the figure compared with Mitsuba 3). Run: `cargo bench --bench render`.

use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use icefall::render::{RenderSettings, Renderer};
use icefall::scene::{self, Scene};

/// The benchmark scene named by the performance goal (a Blender 4.5 export of a Cornell box with
/// a cracked ice cube, kept in benches/scenes/ for the benchmark only) with its ice as smooth glass.
fn cornell_ice() -> Scene {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/scenes");
    scene::load(
        &dir.join("bench_cornell_ice.dae"),
        Some(&dir.join("bench_cornell_ice_glass.toml")),
    )
    .expect("fixture loads")
}

fn settings(spp: u32) -> RenderSettings {
    RenderSettings {
        width: 320,
        height: 180,
        spp,
        max_depth: 16,
        clamp_indirect: None,
        seed: 0,
        threads: None,
        show_lamps: true,
        caustic_paths: 0.0,
        caustic_guide: true,
    }
}

fn bench(c: &mut Criterion) {
    let renderer = Renderer::new(&cornell_ice()).expect("renderer");
    let full = settings(64);
    let start = Instant::now();
    black_box(renderer.render(&full, &|_| {}));
    let s = start.elapsed().as_secs_f64();
    let samples = (full.width * full.height * full.spp) as f64;
    println!(
        "cornell_ice 320x180 64 spp depth 16: {s:.2} s, {:.2} Msamples/s",
        samples / s / 1e6
    );

    let quick = settings(4);
    let mut group = c.benchmark_group("render");
    group.sample_size(10);
    group.throughput(Throughput::Elements(
        (quick.width * quick.height * quick.spp) as u64,
    ));
    group.bench_function("cornell_ice_320x180_4spp", |b| {
        b.iter(|| black_box(renderer.render(&quick, &|_| {})))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
