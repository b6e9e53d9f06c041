//! The 1,000-piece benchmark case from its impact on, with piece contacts, for a side-by-side
//! timing with another engine (`tools/rapier_compare`).
//!
//! `cargo run --release --example contact_compare -- STATE [STEPS] [RUNS]` steps the benchmark's
//! world to its impact, writes the state just after the burst to the file STATE (the other
//! engine starts from it: every piece's world hull vertices, velocity and angular velocity, and
//! the parameters), then times STEPS steps (default 600, 2.5 s) from that state RUNS times
//! (default 1), each from a copy, and prints the best and median wall time and the deepest
//! penetration between two pieces at the end (the hulls' signed distance, parry's contact query).
//!
//! STATE's format, one record a line: `params dt gravity friction restitution density steps`,
//! then per piece `piece vx vy vz wx wy wz n x1 y1 z1 … xn yn zn`.

#[path = "../tests/sim_support/mod.rs"]
mod sim_support;

use std::fmt::Write as _;
use std::time::Instant;

fn usage() -> ! {
    eprintln!("usage: contact_compare STATE [STEPS [RUNS]]");
    std::process::exit(1);
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(state) = args.first() else { usage() };
    let number = |i: usize, default: usize| match args.get(i).map(|a| a.parse::<usize>()) {
        None => default,
        Some(Ok(n)) if n > 0 => n,
        Some(_) => usage(),
    };
    let (steps, runs) = (number(1, 600), number(2, 1));
    let cells = sim_support::thousand_cells();
    let mut world = sim_support::thousand_pieces(0.0, true);
    while world.impact().is_none() {
        world.step();
    }
    let p = world.params().clone();
    let mut out = format!(
        "params {} {} {} {} {} {steps}\n",
        world.dt(),
        p.gravity,
        p.friction,
        p.restitution,
        p.density
    );
    for ((body, (_, delta)), mesh) in world.bodies().iter().zip(world.deltas()).zip(&cells) {
        let (v, w) = (body.velocity(), body.angular_velocity());
        write!(
            out,
            "piece {} {} {} {} {} {} {}",
            v.x,
            v.y,
            v.z,
            w.x,
            w.y,
            w.z,
            mesh.positions.len()
        )
        .unwrap();
        for &x in &mesh.positions {
            let x = delta.transform_point3(x);
            write!(out, " {} {} {}", x.x, x.y, x.z).unwrap();
        }
        out.push('\n');
    }
    let tmp = format!("{state}.tmp");
    std::fs::write(&tmp, out)
        .and_then(|_| std::fs::rename(&tmp, state))
        .unwrap_or_else(|e| {
            eprintln!("contact_compare: cannot write {state}: {e}");
            std::process::exit(1);
        });
    // CONTACT_COMPARE_NARROW=reference: the plain separating-axis test, to compare with the fast.
    if std::env::var("CONTACT_COMPARE_NARROW").is_ok_and(|v| v == "reference") {
        world.set_narrow_phase(icefall::sim::NarrowPhase::Reference);
    }
    let mut times = Vec::new();
    let mut end = None;
    for _ in 0..runs {
        let mut w = world.clone();
        let start = Instant::now();
        for _ in 0..steps {
            w.step();
        }
        times.push(start.elapsed().as_secs_f64());
        end = Some(w);
    }
    times.sort_by(f64::total_cmp);
    let end = end.expect("at least one run");
    let awake = end.bodies().iter().filter(|b| !b.is_asleep()).count();
    println!(
        "icefall: {} pieces, {steps} steps: best {:.3} s, median {:.3} s ({runs} runs); deepest penetration {:.2e} m; {awake} awake",
        end.bodies().len(),
        times[0],
        times[times.len() / 2],
        sim_support::deepest_penetration(&end, &cells).0
    );
    // A digest of every piece's final pose (FNV-1a over the bits), to tell two builds' runs
    // apart to the last bit.
    let mut digest = 0xcbf2_9ce4_8422_2325_u64;
    for b in end.bodies() {
        let q = b.orientation();
        for x in b.position().to_array().into_iter().chain(q.to_array()) {
            for byte in x.to_bits().to_le_bytes() {
                digest = (digest ^ u64::from(byte)).wrapping_mul(0x0100_0000_01b3);
            }
        }
    }
    println!("final poses digest {digest:016x}");
}
