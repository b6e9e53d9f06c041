//! Pieces colliding with each other: closed forms (a head-on hit exchanges momentum with
//! restitution e; a box on another presses with its weight), invariants (contacts add no
//! energy; nothing passes through; no piece ends inside another) and rest (a stack stands, a
//! pile sleeps).

mod cli_support;
mod sim_support;

use glam::{DMat4, DQuat, DVec3};
use icefall::sim::{Integrator, NarrowPhase, SimParams, Sweeps, World};
use sim_support::*;

/// A world of axis-aligned boxes (half-size, centre) with `params` and the floor at 0.
fn boxes(parts: &[(DVec3, DVec3)], params: SimParams) -> World {
    let scene = scene_of(
        parts
            .iter()
            .enumerate()
            .map(|(i, &(half, centre))| {
                (
                    format!("box_{i}"),
                    box_mesh(-half, half),
                    DMat4::from_translation(centre),
                )
            })
            .collect(),
    );
    World::from_scene(
        &scene,
        &SimParams {
            floor: Some(0.0),
            ..params
        },
    )
    .unwrap()
}

fn momentum(world: &World) -> DVec3 {
    world.bodies().iter().map(|b| b.mass * b.velocity()).sum()
}

#[test]
fn two_boxes_meeting_head_on_exchange_momentum_with_restitution_e() {
    // No gravity, high above the floor: boxes of masses m and 3.375 m approach along x at
    // 3 m/s. Newton's law of restitution for a central impact: momentum is kept and the
    // separation speed is e times the approach speed.
    for e in [0.0, 0.4, 0.8] {
        let params = SimParams {
            gravity: 0.0,
            restitution: e,
            friction: 0.5,
            ..SimParams::default()
        };
        let mut world = boxes(
            &[
                (DVec3::splat(0.1), DVec3::new(-0.5, 0.0, 5.0)),
                (DVec3::splat(0.15), DVec3::new(0.5, 0.0, 5.0)),
            ],
            params,
        );
        world.bodies_mut()[0].set_velocity(DVec3::new(2.0, 0.0, 0.0), DVec3::ZERO);
        world.bodies_mut()[1].set_velocity(DVec3::new(-1.0, 0.0, 0.0), DVec3::ZERO);
        world.release();
        let p0 = momentum(&world);
        for _ in 0..240 {
            world.step();
        }
        let (a, b) = (&world.bodies()[0], &world.bodies()[1]);
        assert!(
            (momentum(&world) - p0).length() < 1e-9 * p0.length().max(1.0),
            "e {e}"
        );
        let separation = b.velocity().x - a.velocity().x;
        assert!(
            (separation - 3.0 * e).abs() < 0.01 * 3.0,
            "e {e}: separation speed {separation}"
        );
        // A central hit of faces: no spin, no sideways motion (up to what the sweeps leave of
        // the order in which they visit the corners).
        for body in [a, b] {
            assert!(
                body.angular_velocity().length() < 1e-3,
                "e {e}: spin {}",
                body.angular_velocity()
            );
            assert!(
                body.velocity().y.abs() + body.velocity().z.abs() < 1e-4,
                "e {e}: {}",
                body.velocity()
            );
        }
        // Box 0 stays on the left of box 1: they never overlap.
        assert!(b.position().x - a.position().x >= 0.25 - 1e-3 * 0.25);
    }
}

#[test]
fn a_box_resting_on_another_presses_with_its_weight() {
    // Two boxes stacked on the floor, at rest: once settled, the impulses between them over a
    // step are the top box's weight times the step (m g dt), and those on the floor carry both.
    let params = SimParams {
        burst: 0.0,
        spin: 0.0,
        restitution: 0.0,
        ..SimParams::default()
    };
    let mut world = boxes(
        &[
            (DVec3::new(0.2, 0.2, 0.1), DVec3::new(0.0, 0.0, 0.1)),
            (DVec3::new(0.1, 0.15, 0.05), DVec3::new(0.02, -0.01, 0.25)),
        ],
        params,
    );
    let (m0, m1) = (world.bodies()[0].mass, world.bodies()[1].mass);
    let (g, h) = (9.81, world.dt());
    let mut checked = 0;
    for step in 0..240 {
        world.step();
        let impulses = world.contact_impulses();
        if step < 60 || impulses.is_empty() {
            continue;
        }
        let between: f64 = impulses.iter().filter(|c| c.1.is_some()).map(|c| c.2).sum();
        let floor: f64 = impulses.iter().filter(|c| c.1.is_none()).map(|c| c.2).sum();
        assert!(
            (between / h - m1 * g).abs() < 0.01 * m1 * g,
            "step {step}: {} vs {}",
            between / h,
            m1 * g
        );
        assert!(
            (floor / h - (m0 + m1) * g).abs() < 0.01 * (m0 + m1) * g,
            "step {step}"
        );
        checked += 1;
    }
    assert!(checked > 10, "{checked}");
}

/// A stack of `n` boxes standing on the floor, slightly different sizes and offsets.
fn stack(n: usize) -> Vec<(DVec3, DVec3)> {
    let mut z = 0.0;
    (0..n)
        .map(|i| {
            let f = i as f64;
            let half = DVec3::new(0.12 - 0.01 * f, 0.1 + 0.005 * f, 0.05);
            let centre = DVec3::new(0.01 * (f % 2.0), -0.005 * f, z + half.z);
            z += 2.0 * half.z;
            (half, centre)
        })
        .collect()
}

#[test]
fn a_stack_of_boxes_stands_for_five_seconds_within_a_centimetre() {
    let parts = stack(5);
    let params = SimParams {
        burst: 0.0,
        spin: 0.0,
        restitution: 0.0,
        ..SimParams::default()
    };
    let mut world = boxes(&parts, params);
    let start: Vec<DVec3> = world.bodies().iter().map(|b| b.position()).collect();
    let frames = (5.0 * world.params().fps) as usize;
    for frame in 0..frames {
        world.step_frame();
        for (b, &x) in world.bodies().iter().zip(&start) {
            let moved = (b.position() - x).length();
            assert!(moved < 0.01, "frame {frame}: {} moved {moved} m", b.name);
        }
    }
    assert!(
        world.bodies().iter().all(|b| b.is_asleep()),
        "the stack ends asleep"
    );
}

#[test]
fn a_fast_box_thrown_at_another_does_not_pass_through_it() {
    // A 2 cm thick plate standing still, a 4 cm box thrown at it at 60 m/s (25 cm per step, six
    // times the plate's thickness), no gravity: the box ends on its side of the plate.
    for speed in [20.0, 60.0, 200.0] {
        let params = SimParams {
            gravity: 0.0,
            restitution: 0.3,
            ..SimParams::default()
        };
        let mut world = boxes(
            &[
                (DVec3::new(0.01, 0.3, 0.3), DVec3::new(0.0, 0.0, 5.0)),
                (DVec3::splat(0.02), DVec3::new(-1.0, 0.05, 5.0)),
            ],
            params,
        );
        world.bodies_mut()[1].set_velocity(DVec3::new(speed, 0.0, 0.0), DVec3::new(0.0, 3.0, 1.0));
        world.release();
        for _ in 0..120 {
            world.step();
            let (plate, thrown) = (&world.bodies()[0], &world.bodies()[1]);
            assert!(
                thrown.position().x < plate.position().x - 0.01,
                "speed {speed}: passed through"
            );
        }
        // The plate was hit: it moves along +x.
        assert!(world.bodies()[0].velocity().x > 0.0, "speed {speed}");
    }
}

/// A cube of `n` Voronoi cells (edge `size`) dropped from `height`, with `params`.
fn dropped_cells(
    n: usize,
    size: f64,
    height: f64,
    seed: u64,
    params: SimParams,
) -> (World, Vec<icefall::scene::TriMesh>) {
    let lo = DVec3::new(-0.5 * size, -0.5 * size, height);
    let cells = fractured_cube(lo, lo + size, n, seed);
    let world = World::from_scene(
        &pieces_scene(cells.clone()),
        &SimParams {
            floor: Some(0.0),
            ..params
        },
    )
    .unwrap();
    (world, cells)
}

/// What became of a pile of [`pile`]: the deepest overlap of two pieces from 0.25 s after the
/// impact on (m) and the first frame at which it exceeded 2 % of the smallest piece (time, the
/// two pieces, depth), the smallest piece's size (m), and the pieces awake after 8 s.
struct Pile {
    worst: f64,
    first_over: Option<(f64, usize, usize, f64)>,
    smallest: f64,
    awake: Vec<String>,
}

/// Drops `n` Voronoi cells of a 30 cm cube (cut with `seed`) from 1.5 m with the default burst
/// and spin for 8 s, measuring at every frame from 0.25 s after the impact on the deepest
/// overlap of two pieces.
fn pile(n: usize, seed: u64) -> Pile {
    let (mut world, cells) = dropped_cells(n, 0.3, 1.5, seed, SimParams::default());
    let smallest = world
        .bodies()
        .iter()
        .map(|b| b.volume.cbrt())
        .fold(f64::INFINITY, f64::min);
    let frames = (8.0 * world.params().fps) as u64;
    let mut worst: f64 = 0.0;
    let mut first_over = None;
    for _ in 0..frames {
        world.step_frame();
        let Some(impact) = world.impact() else { continue };
        if world.time() < impact.time + 0.25 {
            continue;
        }
        let (depth, i, j) = deepest_penetration(&world, &cells);
        if depth >= 0.02 * smallest && first_over.is_none() {
            first_over = Some((world.time(), i, j, depth));
        }
        worst = worst.max(depth);
    }
    let awake = world
        .bodies()
        .iter()
        .filter(|b| !b.is_asleep())
        .map(|b| b.name.clone())
        .collect();
    Pile {
        worst,
        first_over,
        smallest,
        awake,
    }
}

/// [`pile`]: from 0.25 s after the impact on, at every frame, no two pieces overlap by more than
/// 2 % of the smallest piece's size; after 8 s every piece is asleep.
fn pile_settles_and_sleeps(n: usize, seed: u64) {
    let p = pile(n, seed);
    if let Some((t, i, j, depth)) = p.first_over {
        panic!(
            "{n} cells, t = {t:.3} s: pieces {i} and {j} overlap by {depth} m (smallest piece {} m)",
            p.smallest
        );
    }
    eprintln!(
        "{n} cells: deepest penetration {} m, smallest piece {} m",
        p.worst, p.smallest
    );
    assert!(
        p.awake.is_empty(),
        "{n} cells: {} awake after 8 s: {:?}",
        p.awake.len(),
        p.awake
    );
}

/// The piles of 40 and 64 cells cut with seeds 1 to 20: how many overlap by more than 2 % of
/// the smallest piece at some frame from 0.25 s after the impact on, and how many have a piece
/// awake after 8 s: none of either (the README's claim). It prints a line per pile and the
/// counts; run by hand: `cargo test --release --test sim_piece_contacts -- --ignored --nocapture
/// seed_sweep`.
#[test]
#[ignore = "40 piles of 8 s (about 10 s on 2 cores)"]
fn seed_sweep_of_piles() {
    use rayon::prelude::*;
    let runs: Vec<(usize, u64)> = [40, 64]
        .into_iter()
        .flat_map(|n| (1..=20).map(move |seed| (n, seed)))
        .collect();
    let piles: Vec<Pile> = runs.par_iter().map(|&(n, seed)| pile(n, seed)).collect();
    let mut failed = 0;
    for n in [40, 64] {
        let (mut over, mut awake) = (0, 0);
        for (&(m, seed), p) in runs.iter().zip(&piles) {
            if m != n {
                continue;
            }
            over += usize::from(p.first_over.is_some());
            awake += usize::from(!p.awake.is_empty());
            eprintln!(
                "{n} cells, seed {seed:2}: deepest {:.3} mm ({:.2} % of the smallest piece){}, {} awake",
                p.worst * 1e3,
                100.0 * p.worst / p.smallest,
                p.first_over
                    .map(|(t, i, j, _)| format!(" over the bound at t = {t:.3} s (pieces {i}, {j})"))
                    .unwrap_or_default(),
                p.awake.len()
            );
        }
        eprintln!("{n} cells: {over} of 20 piles over the bound, {awake} with a piece awake after 8 s");
        failed += over + awake;
    }
    assert_eq!(failed, 0, "piles over the bound or not asleep");
}

#[test]
fn a_pile_of_cells_settles_sleeps_and_no_piece_ends_inside_another() {
    // Measured: 0.12 mm deepest for 40 cells, 0.11 mm for 64 (pieces of ~3.7 cm).
    pile_settles_and_sleeps(40, 7);
    pile_settles_and_sleeps(64, 11);
}

#[test]
fn a_pile_of_64_cells_cut_with_seed_7() {
    // Pieces 10 and 32 fall touching at a single corner; 32 lands first and both spin at 30-70
    // rad/s, turning by 7-17 degrees in a step. A narrow phase with only the closest features'
    // points let 10 sink into 32 beside them (0.89 mm, with the island's substeps, where 2 % of
    // the smallest piece is 0.73 mm); the separating-axis test's whole face polygons and the
    // points of the second-best axis hold it off. Measured: 0.23 mm deepest.
    pile_settles_and_sleeps(64, 7);
}

#[test]
fn the_first_step_after_the_impact_finds_no_overlap_at_the_cracks() {
    // A cube of 64 Voronoi cells dropped from 1.5 m: at the impact every piece touches its
    // neighbours over whole coincident faces. Stopped there (no burst, so that the step takes no
    // substeps and its only narrow phase sees the pieces as they were cut), the narrow phase
    // finds them touching, not overlapping. With the burst, the position correction (which acts
    // on overlaps only) does not shove pieces into each other in the quarter second after it.
    for seed in [11, 7] {
        let (mut world, _) = dropped_cells(64, 0.3, 1.5, seed, SimParams::default());
        while world.impact().is_none() {
            world.step();
        }
        let smallest = world
            .bodies()
            .iter()
            .map(|b| b.volume.cbrt())
            .fold(f64::INFINITY, f64::min);
        let mut stopped = world.clone();
        for body in stopped.bodies_mut() {
            body.set_velocity(DVec3::ZERO, DVec3::ZERO);
        }
        stopped.step();
        let first = stopped.deepest_overlap();
        let mut worst: f64 = 0.0;
        for _ in 0..60 {
            world.step();
            worst = worst.max(world.deepest_overlap());
        }
        eprintln!(
            "seed {seed}: overlap {first} m at the cracks, {worst} m at most in the 60 steps after the impact (smallest piece {smallest} m)"
        );
        assert!(first < 1e-12, "seed {seed}: overlap {first} m at the cracks");
        assert!(
            worst < 0.02 * smallest,
            "seed {seed}: overlap {worst} m in the 60 steps after the impact (smallest piece {smallest} m)"
        );
    }
}

#[test]
fn contacts_between_pieces_never_add_energy() {
    // Semi-implicit Euler (which, unlike explicit Euler, gains no energy in flight): after the
    // impact the total energy may only go down, step by step, up to what the position
    // correction lifts (a few mm·m·g at most over the whole run) and rounding.
    let params = SimParams {
        integrator: Integrator::SemiImplicitEuler,
        ..SimParams::default()
    };
    let (mut world, _) = dropped_cells(30, 0.3, 1.2, 3, params);
    while world.impact().is_none() {
        world.step();
    }
    let mass: f64 = world.bodies().iter().map(|b| b.mass).sum();
    let allowance = 1e-6 * mass * 9.81;
    let mut energy = world.energy();
    let mut gained = 0.0;
    for step in 0..2400 {
        world.step();
        let now = world.energy();
        assert!(
            now <= energy + allowance,
            "step {step}: energy {energy} -> {now} J"
        );
        gained += (now - energy).max(0.0);
        energy = now;
    }
    assert!(gained < 1e-3 * mass * 9.81, "gained {gained} J in all");
}

#[test]
fn piece_contacts_leave_pieces_that_never_meet_as_they_were() {
    // Boxes far apart take the floor-only step: the same bits with piece contacts on and off.
    let parts: Vec<(DVec3, DVec3)> = (0..6)
        .map(|i| (DVec3::new(0.05, 0.07, 0.04), DVec3::new(2.0 * i as f64, 0.0, 1.5)))
        .collect();
    let on = boxes(&parts, SimParams::default());
    let off = boxes(
        &parts,
        SimParams {
            piece_contacts: false,
            ..SimParams::default()
        },
    );
    let (mut on, mut off) = (on, off);
    for _ in 0..200 {
        on.step_frame();
        off.step_frame();
    }
    for (a, b) in on.bodies().iter().zip(off.bodies()) {
        assert_eq!(
            a.position().to_array().map(f64::to_bits),
            b.position().to_array().map(f64::to_bits)
        );
        assert_eq!(
            a.orientation().to_array().map(f64::to_bits),
            b.orientation().to_array().map(f64::to_bits)
        );
    }
}

#[test]
fn a_box_dropped_on_a_resting_box_wakes_it_and_both_come_to_rest() {
    // A box dropped tilted from 1 m onto a box resting on the floor, which is asleep by the time
    // it is hit (the fall takes ~0.4 s, the sleep time is 0.3 s): the lower box is woken, then
    // both come to rest and sleep, neither inside the floor.
    let params = SimParams {
        burst: 0.0,
        spin: 0.0,
        ..SimParams::default()
    };
    let scene = scene_of(vec![
        (
            "base".into(),
            box_mesh(DVec3::splat(-0.1), DVec3::splat(0.1)),
            DMat4::from_translation(DVec3::new(0.0, 0.0, 0.1)),
        ),
        (
            "top".into(),
            box_mesh(DVec3::splat(-0.05), DVec3::splat(0.05)),
            DMat4::from_rotation_translation(DQuat::from_rotation_y(0.4), DVec3::new(0.06, 0.0, 1.0)),
        ),
    ]);
    let mut world = World::from_scene(
        &scene,
        &SimParams {
            floor: Some(0.0),
            ..params
        },
    )
    .unwrap();
    let (mut slept, mut woken) = (false, false);
    for _ in 0..(6.0 * world.params().fps) as usize * world.params().substeps as usize {
        world.step();
        let (base, top) = (&world.bodies()[0], &world.bodies()[1]);
        if top.position().z > 0.5 {
            slept |= base.is_asleep();
        } else {
            woken |= slept && !base.is_asleep();
        }
    }
    assert!(
        slept && woken,
        "asleep before the hit: {slept}, woken by it: {woken}"
    );
    assert!(world.bodies().iter().all(|b| b.is_asleep()));
    for b in world.bodies() {
        assert!(b.lowest_z() > -1e-3, "{}: {}", b.name, b.lowest_z());
    }
}

/// The total energy of `world`: kinetic (translation and rotation) and potential above the floor.
fn energy(world: &World) -> f64 {
    let g = world.params().gravity;
    world
        .bodies()
        .iter()
        .map(|b| {
            0.5 * b.mass * b.velocity().length_squared()
                + 0.5 * b.angular_momentum().dot(b.angular_velocity())
                + b.mass * g * b.position().z
        })
        .sum()
}

#[test]
fn the_fast_contact_sweeps_agree_with_the_plain_reference() {
    // The same drop solved by the plain sweeps and by the vector lanes: the two differ only in
    // rounding, which a tumbling pile could amplify, so the comparison is of what physics
    // fixes: every piece's rest position and the energy along the way (measured: 1.1e-8 m and
    // 5e-9; with the lanes' friction left out, 1.9 m and 0.2).
    let (fast, _) = dropped_cells(30, 0.3, 1.2, 5, SimParams::default());
    let mut plain = fast.clone();
    plain.set_contact_sweeps(Sweeps::Reference);
    let mut fast = fast;
    let mut worst_energy: f64 = 0.0;
    for _ in 0..(6.0 * fast.params().fps) as u64 {
        fast.step_frame();
        plain.step_frame();
        let (e1, e2) = (energy(&fast), energy(&plain));
        worst_energy = worst_energy.max((e1 - e2).abs() / e2.abs());
    }
    let moved = fast
        .bodies()
        .iter()
        .zip(plain.bodies())
        .map(|(a, b)| (a.position() - b.position()).length())
        .fold(0.0, f64::max);
    eprintln!("largest rest position difference {moved} m, energy difference {worst_energy}");
    assert!(moved < 1e-6, "rest positions differ by {moved} m");
    assert!(worst_energy < 1e-6, "energy differs by {worst_energy}");
    assert!(fast.bodies().iter().chain(plain.bodies()).all(|b| b.is_asleep()));
}

#[test]
fn the_fast_narrow_phase_gives_the_plain_ones_trajectory_to_the_bit() {
    // The same drop with the fast separating-axis test (which keeps the pairs near without a
    // point, and skips the faces it shows no better) and the plain one: the same contact
    // points, so every pose is the same bits at every frame.
    let (fast, _) = dropped_cells(40, 0.3, 1.2, 9, SimParams::default());
    let mut plain = fast.clone();
    plain.set_narrow_phase(NarrowPhase::Reference);
    let mut fast = fast;
    let poses = |w: &World| -> Vec<[u64; 7]> {
        w.bodies()
            .iter()
            .map(|b| {
                let (x, q) = (b.position(), b.orientation());
                [x.x, x.y, x.z, q.x, q.y, q.z, q.w].map(f64::to_bits)
            })
            .collect()
    };
    let mut solved = 0;
    for frame in 0..(3.0 * fast.params().fps) as u64 {
        fast.step_frame();
        plain.step_frame();
        assert!(poses(&fast) == poses(&plain), "frame {frame}");
        solved += fast.contact_impulses().iter().filter(|c| c.1.is_some()).count();
    }
    assert!(
        fast.impact().is_some() && solved > 1000,
        "{solved} piece contacts solved"
    );
}

#[test]
fn a_cube_cut_by_the_fracture_command_lands_without_pieces_inside_each_other() {
    // `icefall fracture` writes cells whose faces are triangulated finely and rounded to the
    // file's digits, so their hulls have faces all but coplanar. The separating-axis test took
    // an edge pair between such faces for a Minkowski face and measured pieces 20 and 35 apart
    // while they sank 4 cm into each other right after the impact (exact booleans of the
    // exported frames: 24-31 % of the smaller piece inside the other).
    let dir = tempfile::tempdir().unwrap();
    let (ok, _, err) = cli_support::icefall(
        dir.path(),
        &[
            "fracture", "--cube", "0.3", "--pieces", "64", "--seed", "1", "-o", "cube.dae",
        ],
    );
    assert!(ok, "{err}");
    let scene = icefall::scene::load(&dir.path().join("cube.dae"), None).unwrap();
    let params = SimParams {
        floor: Some(-1.65),
        ..SimParams::default()
    };
    let mut world = World::from_scene(&scene, &params).unwrap();
    let meshes: Vec<icefall::scene::TriMesh> = world
        .piece_nodes()
        .iter()
        .map(|&n| {
            let node = &scene.nodes[n];
            let geometry = node.instance.as_ref().unwrap().geometry;
            let icefall::scene::Shape::Mesh(mesh) = &scene.geometries[geometry].shape else {
                panic!("a piece is a mesh")
            };
            let mut mesh = mesh.clone();
            mesh.positions
                .iter_mut()
                .for_each(|p| *p = node.world.transform_point3(*p));
            mesh
        })
        .collect();
    let smallest = world
        .bodies()
        .iter()
        .map(|b| b.volume.cbrt())
        .fold(f64::INFINITY, f64::min);
    let mut worst: f64 = 0.0;
    for _ in 0..(3.0 * world.params().fps) as u64 {
        world.step_frame();
        if world.impact().is_some() {
            worst = worst.max(deepest_penetration(&world, &meshes).0);
        }
    }
    eprintln!("deepest penetration {worst} m (smallest piece {smallest} m)");
    assert!(worst < 0.02 * smallest, "pieces overlap by {worst} m");
}
