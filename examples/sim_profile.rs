//! The simulation benchmark's target case run once, for profilers (callgrind counts one run
//! exactly; criterion's repetitions would blur it): 1,000 pieces, 60 frames of 10 substeps.
//!
//! `cargo run --release --example sim_profile` prints the wall time and a checksum of the final
//! state (a change meant to keep the physics bit for bit must keep the checksum);
//! `valgrind --tool=callgrind target/release/examples/sim_profile` profiles it (built with
//! `RUSTFLAGS="-C target-cpu=x86-64-v3"`: valgrind cannot run the native AVX-512 build).

#[path = "../tests/sim_support/mod.rs"]
mod sim_support;

use std::time::Instant;

fn main() {
    let mut world = sim_support::thousand_pieces(0.0);
    let start = Instant::now();
    for _ in 0..60 {
        world.step_frame();
    }
    let elapsed = start.elapsed();
    // Every state component, weighted so that swapped values still change the sum.
    let checksum: f64 = world
        .bodies()
        .iter()
        .enumerate()
        .map(|(i, b)| {
            let (x, v, q) = (b.position(), b.velocity(), b.orientation());
            let w = 1.0 + i as f64 * 1e-3;
            w * (x.x + 2.0 * x.y + 3.0 * x.z + 5.0 * v.x + 7.0 * v.y + 11.0 * v.z)
                + w * (13.0 * q.x + 17.0 * q.y + 19.0 * q.z + 23.0 * q.w)
        })
        .sum();
    let asleep = world.bodies().iter().filter(|b| b.is_asleep()).count();
    println!(
        "60 frames of {} pieces in {:.1} ms ({asleep} asleep at the end); checksum {checksum:.17e}",
        world.bodies().len(),
        elapsed.as_secs_f64() * 1e3
    );
}
