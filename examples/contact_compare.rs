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

use icefall::sim::World;
use parry3d_f64::math::{Pose, Rotation, Vector};
use parry3d_f64::query;
use parry3d_f64::shape::ConvexPolyhedron;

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
        deepest_penetration(&end, &cells)
    );
}

/// The deepest penetration between two pieces (m): the hulls of the loaded meshes moved by
/// [`World::deltas`], pairs within 1 cm checked by parry's contact query.
fn deepest_penetration(world: &World, cells: &[icefall::scene::TriMesh]) -> f64 {
    let hulls: Vec<(Pose, ConvexPolyhedron, glam::DVec3, f64)> = world
        .deltas()
        .iter()
        .zip(cells)
        .map(|(&(_, delta), mesh)| {
            let (_, q, t) = delta.to_scale_rotation_translation();
            let points: Vec<Vector> = mesh
                .positions
                .iter()
                .map(|p| Vector::new(p.x, p.y, p.z))
                .collect();
            let hull = ConvexPolyhedron::from_convex_hull(&points).expect("a solid piece");
            let centre = delta.transform_point3(
                mesh.positions.iter().copied().sum::<glam::DVec3>() / mesh.positions.len() as f64,
            );
            let radius = mesh
                .positions
                .iter()
                .map(|&x| (delta.transform_point3(x) - centre).length())
                .fold(0.0, f64::max);
            let pose = Pose::from_parts(
                Vector::new(t.x, t.y, t.z),
                Rotation::from_xyzw(q.x, q.y, q.z, q.w),
            );
            (pose, hull, centre, radius)
        })
        .collect();
    let mut worst: f64 = 0.0;
    for i in 0..hulls.len() {
        for j in i + 1..hulls.len() {
            let (pi, hi, ci, ri) = &hulls[i];
            let (pj, hj, cj, rj) = &hulls[j];
            if (*ci - *cj).length() > ri + rj {
                continue;
            }
            if let Ok(Some(c)) = query::contact(pi, hi, pj, hj, 0.0) {
                worst = worst.max(-c.dist);
            }
        }
    }
    worst
}
