//! The simulation benchmark's target case, for profilers and quick A/B timings: 1,000 pieces,
//! 60 frames of 10 substeps.
//!
//! `cargo run --release --example sim_profile` runs it once (callgrind counts one run exactly;
//! criterion's repetitions would blur it) and prints the wall time and a checksum of the final
//! state (a change meant to keep the physics bit for bit must keep the checksum);
//! `cargo run --release --example sim_profile -- 20` runs it 20 times, each from a copy of the
//! same world, and prints the best and the median time too (two builds compared best of N,
//! runs interleaved, tell differences of a percent on a noisy machine);
//! `cargo run --release --example sim_profile -- 5 contacts` runs the same world with the pieces
//! colliding with each other (without `contacts`: the floor only, piece contacts off);
//! `valgrind --tool=callgrind target/release/examples/sim_profile` profiles it (built with
//! `RUSTFLAGS="-C target-cpu=x86-64-v3"`: valgrind cannot run the native AVX-512 build).

#[path = "../tests/sim_support/mod.rs"]
mod sim_support;

use std::time::Instant;

use icefall::sim::World;

fn main() {
    let runs: usize = match std::env::args().nth(1).map(|a| a.parse()) {
        None => 1,
        Some(Ok(n)) if n > 0 => n,
        Some(_) => {
            eprintln!("usage: sim_profile [RUNS], RUNS a positive whole number");
            std::process::exit(1);
        }
    };
    let contacts = match std::env::args().nth(2).as_deref() {
        None => false,
        Some("contacts") => true,
        Some(_) => {
            eprintln!("usage: sim_profile [RUNS [contacts]]");
            std::process::exit(1);
        }
    };
    let world = sim_support::thousand_pieces(0.0, contacts);
    let mut times = Vec::with_capacity(runs);
    let mut last = None;
    for _ in 0..runs {
        let mut run = world.clone();
        let start = Instant::now();
        for _ in 0..60 {
            run.step_frame();
        }
        times.push(start.elapsed().as_secs_f64() * 1e3);
        last = Some(run);
    }
    let world = last.expect("at least one run");
    let asleep = world.bodies().iter().filter(|b| b.is_asleep()).count();
    println!(
        "60 frames of {} pieces in {:.1} ms ({asleep} asleep at the end); checksum {:.17e}",
        world.bodies().len(),
        times[runs - 1],
        checksum(&world)
    );
    if runs > 1 {
        times.sort_by(f64::total_cmp);
        println!(
            "{runs} runs: best {:.2} ms, median {:.2} ms",
            times[0],
            times[runs / 2]
        );
    }
}

/// Every state component, weighted so that swapped values still change the sum.
fn checksum(world: &World) -> f64 {
    world
        .bodies()
        .iter()
        .enumerate()
        .map(|(i, b)| {
            let (x, v, q) = (b.position(), b.velocity(), b.orientation());
            let w = 1.0 + i as f64 * 1e-3;
            w * (x.x + 2.0 * x.y + 3.0 * x.z + 5.0 * v.x + 7.0 * v.y + 11.0 * v.z)
                + w * (13.0 * q.x + 17.0 * q.y + 19.0 * q.z + 23.0 * q.w)
        })
        .sum()
}
