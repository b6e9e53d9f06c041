//! Simulation step benchmark: 1,000 Voronoi pieces of a 1 m ice cube, 60 frames × 10 substeps,
//! falling from 1.2 m, bursting and landing (target: under 50 ms on one core; measured 86 ms on
//! an idle machine in session 4, see the README's Performance section). Run: `cargo bench --bench sim`.

#[path = "../tests/sim_support/mod.rs"]
mod sim_support;

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use glam::DVec3;
use icefall::sim::{SimParams, World};

fn thousand_pieces(floor: f64) -> World {
    // Seeds on a jittered 10×10×10 grid, so every cell is a sizeable convex piece.
    let mut rng = sim_support::Lcg(1);
    let lo = DVec3::new(-0.5, -0.5, 1.2);
    let seeds: Vec<DVec3> = (0..1000)
        .map(|i| {
            let cell = DVec3::new((i % 10) as f64, ((i / 10) % 10) as f64, (i / 100) as f64);
            lo + (cell + 0.2 + 0.6 * DVec3::new(rng.next(), rng.next(), rng.next())) * 0.1
        })
        .collect();
    let cells = sim_support::voronoi_cells_near(lo, lo + 1.0, &seeds, 0.25);
    // Impact 1 m above the floor; with the floor far below, the pieces only fall.
    let params = SimParams {
        floor: Some(floor),
        ..SimParams::default()
    };
    World::from_scene(&sim_support::pieces_scene(cells), &params).unwrap()
}

fn sixty_frames(c: &mut Criterion, name: &str, world: World) {
    c.bench_function(name, |b| {
        b.iter_batched(
            || world.clone(),
            |mut w| {
                for _ in 0..60 {
                    w.step_frame();
                }
                w
            },
            BatchSize::LargeInput,
        )
    });
}

fn bench(c: &mut Criterion) {
    // The target case: fall, burst, landing, sliding and settling on the floor.
    sixty_frames(
        c,
        "sim 1000 pieces x 60 frames x 10 substeps",
        thousand_pieces(0.0),
    );
    // For comparison, the same pieces never reaching a floor: fall and spin only.
    sixty_frames(
        c,
        "sim 1000 pieces x 60 frames x 10 substeps, free fall only",
        thousand_pieces(-1e6),
    );
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = bench
}
criterion_main!(benches);
