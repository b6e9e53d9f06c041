//! Simulation step benchmark: 1,000 Voronoi pieces of a 1 m ice cube, 60 frames × 10 substeps,
//! falling from 1.2 m, bursting and landing, with the floor only (piece contacts off) and with
//! the pieces colliding with each other. Measurements are in `docs/performance.md`.
//! Run: `cargo bench --bench sim`.

#[path = "../tests/sim_support/mod.rs"]
mod sim_support;

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use icefall::sim::World;
use sim_support::thousand_pieces;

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
    // The floor-only case: fall, burst, landing, sliding and settling on the floor.
    sixty_frames(
        c,
        "sim 1000 pieces x 60 frames x 10 substeps",
        thousand_pieces(0.0, false),
    );
    // For comparison, the same pieces never reaching a floor: fall and spin only.
    sixty_frames(
        c,
        "sim 1000 pieces x 60 frames x 10 substeps, free fall only",
        thousand_pieces(-1e6, false),
    );
    // The pieces colliding with each other and with the floor.
    sixty_frames(
        c,
        "sim 1000 pieces x 60 frames x 10 substeps, piece contacts",
        thousand_pieces(0.0, true),
    );
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = bench
}
criterion_main!(benches);
