//! The simulation benchmark's 1,000-piece case in Rapier, from the state icefall writes at its
//! impact (`cargo run --release --example contact_compare -- STATE` in icefall's checkout): the
//! same hulls (convex-hull colliders of the same vertices), the same density and so the same
//! masses, the post-impact velocities, friction and restitution, dt, and a cuboid floor whose
//! top is z = 0. f32, one thread, 4 solver iterations.
//!
//! `cargo run --release -- STATE [RUNS] [floor-only]` times the state's number of steps RUNS
//! times (default 1), each from a fresh world, and prints the best and median wall time and the
//! deepest penetration between two pieces at the end (parry's contact query on the posed hulls,
//! the measure icefall's example prints). `floor-only` makes the pieces meet the floor only.

use std::time::Instant;

use rapier3d::parry::query;
use rapier3d::prelude::*;

struct Piece {
    v: [f32; 3],
    w: [f32; 3],
    vertices: Vec<[f32; 3]>,
}

struct State {
    dt: f32,
    gravity: f32,
    friction: f32,
    restitution: f32,
    density: f32,
    steps: usize,
    pieces: Vec<Piece>,
}

fn fail(message: String) -> ! {
    eprintln!("rapier_compare: {message}");
    std::process::exit(1);
}

fn read(path: &str) -> State {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| fail(format!("{path}: {e}")));
    let mut lines = text.lines().enumerate();
    let numbers = |line: &str, n: usize| -> Vec<f64> {
        line.split_whitespace()
            .skip(1)
            .map(|x| {
                x.parse()
                    .unwrap_or_else(|_| fail(format!("{path}: not a number: {x}")))
            })
            .take(n)
            .collect()
    };
    let (_, header) = lines.next().unwrap_or_else(|| fail(format!("{path}: empty")));
    let p = numbers(header, 6);
    if !header.starts_with("params ") || p.len() != 6 {
        fail(format!(
            "{path} line 1: expected `params dt gravity friction restitution density steps`"
        ));
    }
    let pieces = lines
        .map(|(i, line)| {
            let x = numbers(line, usize::MAX);
            let n = x.get(6).copied().unwrap_or(0.0) as usize;
            if !line.starts_with("piece ") || x.len() != 7 + 3 * n || n < 4 {
                fail(format!(
                    "{path} line {}: expected `piece vx vy vz wx wy wz n` and n vertices",
                    i + 1
                ));
            }
            let f = |k: usize| x[k] as f32;
            Piece {
                v: [f(0), f(1), f(2)],
                w: [f(3), f(4), f(5)],
                vertices: (0..n)
                    .map(|k| [f(7 + 3 * k), f(8 + 3 * k), f(9 + 3 * k)])
                    .collect(),
            }
        })
        .collect();
    State {
        dt: p[0] as f32,
        gravity: p[1] as f32,
        friction: p[2] as f32,
        restitution: p[3] as f32,
        density: p[4] as f32,
        steps: p[5] as usize,
        pieces,
    }
}

/// The world: one dynamic body a piece (at the centroid of its vertices, the hull relative to
/// it), a fixed cuboid floor. With `floor_only` the pieces are in one collision group that does
/// not collide with itself.
fn build(state: &State, floor_only: bool) -> (PhysicsWorld, Vec<RigidBodyHandle>) {
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::new(0.0, 0.0, -state.gravity);
    world.integration_parameters.dt = state.dt;
    world.integration_parameters.num_solver_iterations = 4;
    let floor_groups = InteractionGroups::new(
        Group::GROUP_1,
        Group::GROUP_1 | Group::GROUP_2,
        InteractionTestMode::And,
    );
    let piece_groups = if floor_only {
        InteractionGroups::new(Group::GROUP_2, Group::GROUP_1, InteractionTestMode::And)
    } else {
        InteractionGroups::new(
            Group::GROUP_2,
            Group::GROUP_1 | Group::GROUP_2,
            InteractionTestMode::And,
        )
    };
    let floor = world.insert_body(RigidBodyBuilder::fixed().translation(Vector::new(0.0, 0.0, -1.0)));
    world.insert_collider(
        ColliderBuilder::cuboid(100.0, 100.0, 1.0)
            .friction(state.friction)
            .restitution(state.restitution)
            .collision_groups(floor_groups),
        Some(floor),
    );
    let handles = state
        .pieces
        .iter()
        .map(|p| {
            let n = p.vertices.len() as f32;
            let c = p
                .vertices
                .iter()
                .fold(Vector::ZERO, |s, v| s + Vector::from_array(*v))
                / n;
            let local: Vec<Vector> = p.vertices.iter().map(|v| Vector::from_array(*v) - c).collect();
            let collider = ColliderBuilder::convex_hull(&local)
                .unwrap_or_else(|| fail("a piece without a hull".into()))
                .density(state.density)
                .friction(state.friction)
                .restitution(state.restitution)
                .collision_groups(piece_groups);
            let body = RigidBodyBuilder::dynamic()
                .translation(c)
                .linvel(Vector::from_array(p.v))
                .angvel(Vector::from_array(p.w));
            world.insert(body, collider).0
        })
        .collect();
    (world, handles)
}

/// The deepest penetration between two pieces (m), by parry's contact query on the posed hulls.
fn deepest_penetration(world: &PhysicsWorld, handles: &[RigidBodyHandle]) -> f32 {
    let posed: Vec<_> = handles
        .iter()
        .map(|&h| {
            let body = &world.bodies[h];
            let collider = &world.colliders[body.colliders()[0]];
            (
                *collider.position(),
                collider.shape(),
                collider.shape().compute_local_bounding_sphere().radius,
            )
        })
        .collect();
    let mut worst: f32 = 0.0;
    for i in 0..posed.len() {
        for j in i + 1..posed.len() {
            let (pi, si, ri) = &posed[i];
            let (pj, sj, rj) = &posed[j];
            if (pi.translation - pj.translation).length() > ri + rj + 0.1 {
                continue;
            }
            if let Ok(Some(c)) = query::contact(pi, *si, pj, *sj, 0.0) {
                worst = worst.max(-c.dist);
            }
        }
    }
    worst
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = || fail("usage: rapier_compare STATE [RUNS] [floor-only]".into());
    let Some(path) = args.first() else { usage() };
    let runs = match args.get(1).map(|a| a.parse::<usize>()) {
        None => 1,
        Some(Ok(n)) if n > 0 => n,
        Some(_) => usage(),
    };
    let floor_only = match args.get(2).map(String::as_str) {
        None => false,
        Some("floor-only") => true,
        Some(_) => usage(),
    };
    let state = read(path);
    let mut times = Vec::new();
    let mut end = None;
    for _ in 0..runs {
        let (mut world, handles) = build(&state, floor_only);
        let start = Instant::now();
        for _ in 0..state.steps {
            world.step();
        }
        times.push(start.elapsed().as_secs_f64());
        end = Some((world, handles));
    }
    times.sort_by(f64::total_cmp);
    let (world, handles) = end.expect("at least one run");
    let asleep = handles.iter().filter(|&&h| world.bodies[h].is_sleeping()).count();
    println!(
        "rapier3d 0.36 ({}): {} pieces, {} steps: best {:.3} s, median {:.3} s ({runs} runs); deepest penetration {:.2e} m; {} awake",
        if floor_only {
            "floor only"
        } else {
            "piece contacts"
        },
        handles.len(),
        state.steps,
        times[0],
        times[times.len() / 2],
        deepest_penetration(&world, &handles),
        handles.len() - asleep
    );
}
