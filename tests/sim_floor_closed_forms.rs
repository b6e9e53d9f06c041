//! The floor against closed forms, for both contact models: the floor-only step (a piece near no
//! other) and the pipeline's island solve (two pieces side by side, touching, so they form an
//! island and the floor is one more contact of the sequential-impulse solver).
//!
//! * Restitution: a box dropped flat from rest leaves the floor at e times its impact speed, so it
//!   climbs back to e² of the height it fell (Newton's law of restitution, v_out = e·v_in).
//! * Friction: a box sliding flat at v on the floor decelerates at μg and stops after v²/(2μg).

mod sim_support;

use glam::{DMat4, DVec3};
use icefall::sim::{Integrator, SimParams, World};
use sim_support::*;

/// Axis-aligned boxes of half-size `half`, bottoms at `bottom`, side by side along y (touching:
/// no gap between neighbours), floor at 0. One box takes the floor-only step; two form an island.
fn boxes_side_by_side(n: usize, half: DVec3, bottom: f64, params: SimParams) -> World {
    let parts = (0..n)
        .map(|i| {
            let centre = DVec3::new(0.0, 2.0 * half.y * i as f64, bottom + half.z);
            (
                format!("box_{i}"),
                box_mesh(-half, half),
                DMat4::from_translation(centre),
            )
        })
        .collect();
    World::from_scene(
        &scene_of(parts),
        &SimParams {
            floor: Some(0.0),
            ..params
        },
    )
    .unwrap()
}

/// Drops the boxes flat from `drop` (bottom above the floor), with restitution `e`. Returns the
/// speed at which the bottom meets the floor, the speed at which it leaves it, and the apex of the
/// first rebound (bottom above the floor).
///
/// The two speeds come from the states of the last step before the bounce and the first after
/// it, carried to the floor along the exact parabola (v² + 2g·height, energy in flight): so they
/// measure the floor's rule, whatever the flight integrator does between steps (an island's
/// pieces fly by the velocity-level step, first order).
fn bounce(n: usize, drop: f64, e: f64) -> (f64, f64, f64) {
    // The impact (where the model starts its after-impact stages) is declared at once, without
    // its rebound and burst. RK4 flies a lone piece's parabola exactly.
    let params = SimParams {
        integrator: Integrator::Rk4,
        restitution: e,
        ..SimParams::default()
    };
    let g = params.gravity;
    let half = DVec3::new(0.1, 0.08, 0.05);
    let mut world = boxes_side_by_side(n, half, drop, params);
    world.release();
    let at_floor = |w: &World| {
        let b = &w.bodies()[0];
        (b.velocity().z.powi(2) + 2.0 * g * b.lowest_z()).sqrt()
    };
    let (mut v_in, mut v_out, mut apex) = (0.0, None, 0.0_f64);
    for _ in 0..(4.0 / world.dt()) as usize {
        let before = at_floor(&world);
        world.step();
        let vz = world.bodies()[0].velocity().z;
        if v_out.is_none() && vz > 0.0 {
            (v_in, v_out) = (before, Some(at_floor(&world)));
        }
        if v_out.is_some() {
            apex = apex.max(lowest(&world));
            if vz < 0.0 {
                break;
            }
        }
    }
    let v_out = v_out.unwrap_or_else(|| panic!("{n} boxes, e {e}: never left the floor"));
    (v_in, v_out, apex)
}

#[test]
fn a_flat_drop_leaves_the_floor_at_e_times_its_impact_speed() {
    // Fall from 0.5 m: the impact speed is √(2g·0.5) = 3.1 m/s, far above the resting threshold
    // (2g·dt = 0.08 m/s). Both contact models: v_out = e·v_in to 1e-3.
    let drop = 0.5;
    for n in [1, 2] {
        for e in [0.3, 0.6, 0.9] {
            let (v_in, v_out, apex) = bounce(n, drop, e);
            assert!(
                (v_out / v_in - e).abs() < 1e-3 * e,
                "{n} boxes, e {e}: left at {v_out} m/s after meeting the floor at {v_in} m/s"
            );
            // A lone piece flies the exact parabola: it climbs back to e² of its height (found
            // to a step: ½g·dt² = 1e-4 m); a restitution on the energy would give e, not e².
            if n == 1 {
                let want = e * e * drop;
                assert!(
                    (apex - want).abs() < 2e-3 * want,
                    "e {e}: apex {apex} m, closed form e²·h = {want} m"
                );
            }
        }
    }
}

/// Slides the boxes along x at `v` on the floor and returns the distance until they stop, and
/// the most any box turned (rad).
fn sliding_distance(n: usize, v: f64, mu: f64, integrator: Integrator) -> (f64, f64) {
    let params = SimParams {
        integrator,
        friction: mu,
        restitution: 0.0,
        burst: 0.0,
        spin: 0.0,
        ..SimParams::default()
    };
    // Flat and low (3 cm tall, 20 cm long): friction's tipping moment μ·m·g·h/2 is far below the
    // weight's restoring moment m·g·l/2, so the box slides without rocking.
    let half = DVec3::new(0.1, 0.08, 0.015);
    let mut world = boxes_side_by_side(n, half, 0.0, params);
    let start = world.bodies()[0].position();
    let q0: Vec<_> = world.bodies().iter().map(|b| b.orientation()).collect();
    for b in world.bodies_mut() {
        b.set_velocity(DVec3::new(v, 0.0, 0.0), DVec3::ZERO);
    }
    world.release();
    let mut stopped = false;
    for _ in 0..(3.0 / world.dt()) as usize {
        world.step();
        if world.bodies().iter().all(|b| b.velocity().length() < 1e-9) {
            stopped = true;
            break;
        }
    }
    assert!(stopped, "{n} boxes, μ {mu}: still sliding after 3 s");
    let turned = world
        .bodies()
        .iter()
        .zip(&q0)
        .map(|(b, &q)| b.orientation().angle_between(q))
        .fold(0.0, f64::max);
    for b in world.bodies() {
        let d = b.position() - world.bodies()[0].position();
        assert!((d.x).abs() < 1e-6, "the boxes slid apart: {d}");
    }
    (world.bodies()[0].position().x - start.x, turned)
}

#[test]
fn a_sliding_box_stops_after_v_squared_over_2_mu_g() {
    // 2 m/s with μ = 0.3 and 0.8: 0.68 m and 0.25 m. A velocity-level step takes the speed
    // down by μg·dt and then moves, so it stops up to half a step's travel short (v·dt/2 =
    // 4 mm at dt = 1/240 s): allowed, plus 0.2 % of the distance. A friction 2 % off μg, or a
    // cone |j_t| ≤ μ j_n with the wrong j_n, misses by more.
    let (v, g) = (2.0, 9.81);
    let dt = SimParams::default().dt();
    for n in [1, 2] {
        for integrator in [Integrator::ExplicitEuler, Integrator::SemiImplicitEuler] {
            for mu in [0.3, 0.8] {
                let (d, turned) = sliding_distance(n, v, mu, integrator);
                let want = v * v / (2.0 * mu * g);
                assert!(
                    (d - want).abs() < 0.5 * v * dt + 2e-3 * want,
                    "{n} boxes, {integrator:?}, μ {mu}: slid {d} m, closed form v²/2μg = {want} m"
                );
                assert!(turned < 1e-3, "{n} boxes, μ {mu}: turned {turned} rad");
            }
        }
    }
}
