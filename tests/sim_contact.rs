//! The floor: bounces never add energy, rest is rest, nothing sinks or tunnels, and the extreme
//! cases (dt, gravity, size, distance from the origin) stay sane.

mod sim_support;

use glam::{DMat4, DQuat, DVec3};
use icefall::sim::{Integrator, SimParams, World};
use sim_support::*;

/// A tilted box of half-size `half` whose centre is `height` above the floor at `floor`,
/// horizontally at `xy`.
fn dropped_box(half: DVec3, height: f64, floor: f64, xy: DVec3, params: SimParams) -> World {
    let world = DMat4::from_rotation_translation(
        DQuat::from_euler(glam::EulerRot::ZYX, 0.3, 0.5, 0.2),
        xy + DVec3::new(0.0, 0.0, floor + height),
    );
    let scene = scene_of(vec![("box".into(), box_mesh(-half, half), world)]);
    World::from_scene(
        &scene,
        &SimParams {
            floor: Some(floor),
            ..params
        },
    )
    .unwrap()
}

#[test]
fn a_floor_bounce_never_adds_energy() {
    // Many drops: random tilts, spins, restitutions and frictions, flown with RK4 (exact on the
    // parabola, so flight keeps energy to rounding and any gain would be the floor's). After
    // impact the total energy (kinetic + m·g·height) may only go down, step by step, except for
    // rounding: 1e-9 relative.
    let mut rng = Lcg(99);
    for case in 0..40 {
        let params = SimParams {
            integrator: Integrator::Rk4,
            restitution: 0.95 * rng.next(),
            friction: 1.5 * rng.next(),
            spin: 20.0 * rng.next(),
            burst: 3.0 * rng.next(),
            seed: case,
            ..SimParams::default()
        };
        let half = rng.vec(DVec3::splat(0.02), DVec3::splat(0.4));
        let mut world = dropped_box(half, 1.5 + rng.next(), 0.0, DVec3::ZERO, params);
        while world.impact().is_none() {
            world.step();
        }
        let mut energy = world.energy();
        let scale = energy.abs().max(world.bodies()[0].mass * 9.81 * half.length());
        for _ in 0..2400 {
            world.step();
            let e = world.energy();
            assert!(
                e <= energy + 1e-9 * scale,
                "case {case}: energy rose from {energy} to {e}"
            );
            energy = e;
            assert!(lowest(&world) >= -1e-12, "case {case}: below the floor");
        }
    }
}

#[test]
fn explicit_euler_gains_only_its_known_flight_drift() {
    // Explicit Euler adds exactly ½·m·g²·dt² per flight step (z' = z + dt·v, v' = v − dt·g), at
    // most that on a step that flies part of the way to the floor, and nothing on a step that
    // starts on the floor (the contact step is velocity-level: it only takes energy away). So
    // each step may gain at most the flight drift, and the whole run at most the drift of the
    // steps that began clear of the floor: the floor itself adds nothing, up to rounding.
    let params = SimParams {
        spin: 10.0,
        ..SimParams::default()
    };
    let mut world = dropped_box(DVec3::new(0.2, 0.1, 0.05), 2.0, 0.0, DVec3::ZERO, params.clone());
    while world.impact().is_none() {
        world.step();
    }
    let (e0, m, h) = (world.energy(), world.bodies()[0].mass, params.dt());
    let per_step = 0.5 * m * (params.gravity * h).powi(2);
    let rounding = 1e-12 * e0;
    let (mut energy, mut allowed, mut flying_steps) = (e0, 0.0, 0);
    for n in 1..=2400 {
        let clear = lowest(&world) > 1e-9;
        world.step();
        let now = world.energy();
        let may_gain = if clear { per_step } else { 0.0 };
        assert!(
            now <= energy + may_gain + rounding,
            "step {n} (clear of the floor: {clear}): gained {} J, allowed {may_gain} J",
            now - energy
        );
        allowed += may_gain;
        flying_steps += usize::from(clear);
        energy = now;
        assert!(now <= e0 + allowed + n as f64 * rounding, "step {n}");
    }
    assert!(world.bodies()[0].is_asleep());
    // The run did rest on the floor for most of it (so the floor's steps were checked).
    assert!(flying_steps < 1200, "{flying_steps} steps clear of the floor");
}

#[test]
fn a_piece_at_rest_stays_within_1e4_m_for_10_s() {
    // A box placed flat on the floor, no burst, no spin: it must not creep or jitter.
    let params = SimParams {
        burst: 0.0,
        spin: 0.0,
        floor: Some(0.0),
        ..SimParams::default()
    };
    let scene = scene_of(vec![(
        "box".into(),
        box_mesh(DVec3::new(-0.2, -0.1, 0.0), DVec3::new(0.2, 0.1, 0.15)),
        DMat4::IDENTITY,
    )]);
    let mut world = World::from_scene(&scene, &params).unwrap();
    let start = world.bodies()[0].position();
    for _ in 0..24 * 10 {
        world.step_frame();
        let moved = (world.bodies()[0].position() - start).length();
        assert!(moved < 1e-4, "moved {moved} m by t = {}", world.time());
        assert!(lowest(&world) >= 0.0);
    }
    assert!(world.bodies()[0].is_asleep());
}

#[test]
fn a_piece_fast_enough_to_cross_the_floor_in_one_step_bounces() {
    // 200 m/s down with dt = 1/24 s: 8.3 m per step, the piece is 0.1 m tall.
    let params = SimParams {
        v0: 200.0,
        substeps: 1,
        impact_height: 0.0,
        burst: 0.0,
        spin: 0.0,
        ..SimParams::default()
    };
    let mut world = dropped_box(DVec3::splat(0.05), 5.0, 0.0, DVec3::ZERO, params);
    let mut max_up: f64 = 0.0;
    for _ in 0..48 {
        world.step_frame();
        assert!(lowest(&world) >= -1e-12, "tunnelled: lowest {}", lowest(&world));
        max_up = max_up.max(world.bodies()[0].velocity().z);
    }
    assert!(world.impact().is_some());
    // It rebounds at no more than e·|v| (energy), and it did leave the floor.
    assert!(max_up > 1.0 && max_up <= 0.4 * 200.5, "{max_up}");
}

/// Drops a 12-piece fractured cube and checks the run end to end: nothing below the floor at any
/// frame, and every piece asleep by the end. Returns the world.
fn fractured_drop(params: SimParams, size: f64, origin: DVec3, seconds: f64) -> World {
    // Cut at the origin, then moved: the cells are the same wherever the object is.
    let lo = DVec3::new(-size / 2.0, -size / 2.0, 1.0 * size + params.impact_height);
    let mut cells = fractured_cube(lo, lo + size, 12, 17);
    cells
        .iter_mut()
        .for_each(|c| c.positions.iter_mut().for_each(|p| *p += origin));
    let mut world = World::from_scene(
        &pieces_scene(cells),
        &SimParams {
            floor: Some(origin.z),
            ..params.clone()
        },
    )
    .unwrap();
    let frames = (seconds * params.fps).round() as u64;
    let slack = 1e-12 * (origin.length() + size);
    for _ in 0..frames {
        world.step_frame();
        assert!(
            lowest(&world) >= origin.z - slack,
            "below the floor at t = {}: {}",
            world.time(),
            lowest(&world) - origin.z
        );
        assert!(world.bodies().iter().all(|b| b.position().is_finite()));
    }
    world
}

fn all_asleep(world: &World) -> bool {
    world.bodies().iter().all(|b| b.is_asleep())
}

#[test]
fn fractured_cube_settles() {
    let world = fractured_drop(SimParams::default(), 0.3, DVec3::ZERO, 12.0);
    assert!(world.impact().is_some());
    assert!(all_asleep(&world), "not all at rest after 12 s");
}

#[test]
fn dt_from_1e5_to_1_over_24() {
    // The same drop at dt = 1/24 s (1 substep) up to dt ≈ 1e-5 s (4167 substeps): always sane.
    for substeps in [1, 10, 100, 4167] {
        let seconds = if substeps > 1000 { 0.8 } else { 10.0 };
        let world = fractured_drop(
            SimParams {
                substeps,
                ..SimParams::default()
            },
            0.3,
            DVec3::ZERO,
            seconds,
        );
        assert!(world.impact().is_some());
        if substeps <= 100 {
            assert!(all_asleep(&world), "substeps {substeps}: not at rest");
        }
    }
}

#[test]
fn gravity_0_and_1000() {
    // No gravity and no v0: nothing happens at all.
    let world = fractured_drop(
        SimParams {
            gravity: 0.0,
            ..SimParams::default()
        },
        0.3,
        DVec3::ZERO,
        2.0,
    );
    assert!(world.impact().is_none());
    // With v0 it hits and flies apart forever (no gravity to bring it down): energy never rises.
    let mut world = fractured_drop(
        SimParams {
            gravity: 0.0,
            v0: 2.0,
            ..SimParams::default()
        },
        0.3,
        DVec3::ZERO,
        1.0,
    );
    assert!(world.impact().is_some());
    let e = world.energy();
    for _ in 0..48 {
        world.step_frame();
    }
    assert!(world.energy() <= e * (1.0 + 1e-9));
    // 1000 m/s²: hard impacts, still above the floor and at rest.
    let world = fractured_drop(
        SimParams {
            gravity: 1000.0,
            ..SimParams::default()
        },
        0.3,
        DVec3::ZERO,
        5.0,
    );
    assert!(all_asleep(&world));
}

#[test]
fn pieces_of_1_mm_and_of_100_m() {
    let tiny = SimParams {
        impact_height: 0.002,
        burst: 0.01,
        ..SimParams::default()
    };
    let world = fractured_drop(tiny, 0.001, DVec3::ZERO, 5.0);
    assert!(all_asleep(&world), "1 mm pieces not at rest");
    let huge = SimParams {
        impact_height: 100.0,
        burst: 10.0,
        spin: 0.2,
        ..SimParams::default()
    };
    // Rocking on the floor takes ~√(L/g) a swing: 3 s for 100 m pieces (0.2 s at 30 cm), so
    // they are given 40 s, a dozen swings, to come to rest.
    let world = fractured_drop(huge, 100.0, DVec3::ZERO, 40.0);
    assert!(all_asleep(&world), "100 m pieces not at rest");
}

#[test]
fn an_object_1e5_m_from_the_origin() {
    let far = DVec3::new(1e5, -1e5, 1e5);
    let world = fractured_drop(SimParams::default(), 0.3, far, 10.0);
    assert!(all_asleep(&world));
    // In flight (fall, burst, up to 0.3 s after impact, before any piece lands) the far run
    // follows the run at the origin to 1e-9 m: mass properties and integration lose nothing to
    // the offset beyond the 1.5e-11 m spacing of doubles at 1e5 m. (After landing, contact
    // sequences are chaotic, so later poses are compared only for sanity.)
    // The comparison is of the flight, so the pieces do not meet each other here (contacts
    // between pieces after the impact are as chaotic as landings).
    let flight = SimParams {
        piece_contacts: false,
        ..SimParams::default()
    };
    let (mut a, mut b) = (
        fractured_drop(flight.clone(), 0.3, far, 0.0),
        fractured_drop(flight, 0.3, DVec3::ZERO, 0.0),
    );
    while a.impact().is_none() || a.time() < a.impact().unwrap().time + 0.3 {
        a.step();
        b.step();
    }
    assert_eq!(a.impact().unwrap().step, b.impact().unwrap().step);
    for (p, q) in a.bodies().iter().zip(b.bodies()) {
        let d = (p.position() - far) - q.position();
        assert!(d.length() < 1e-9, "{d}");
        let (r, s) = (p.orientation(), q.orientation());
        assert!((r - s).length().min((r + s).length()) < 1e-9, "{r} vs {s}");
    }
}

/// Long sweep (not in the normal suite): the 12-piece drop over seeds × integrators × substeps,
/// 20 s each, never below the floor and always at rest at the end.
/// Run: `cargo test --release --test sim_contact -- --ignored`
#[test]
#[ignore]
fn long_sweep_seeds_integrators_substeps() {
    for seed in 0..10 {
        for integrator in [
            Integrator::ExplicitEuler,
            Integrator::SemiImplicitEuler,
            Integrator::Rk4,
        ] {
            for substeps in [1, 3, 10, 40] {
                let params = SimParams {
                    seed,
                    integrator,
                    substeps,
                    spin: 2.0 * seed as f64,
                    ..SimParams::default()
                };
                let world = fractured_drop(params, 0.3, DVec3::ZERO, 20.0);
                assert!(
                    all_asleep(&world),
                    "seed {seed} {integrator:?} substeps {substeps}"
                );
            }
        }
    }
}
