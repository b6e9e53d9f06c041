//! The fall before impact: integrators against closed forms, and the impact step the model defines.

mod sim_support;

use glam::{DMat4, DVec3};
use icefall::sim::{Integrator, SimParams, World};
use sim_support::*;

/// One 0.2 m cube whose centre starts at height z0, floor at 0.
fn cube_world(z0: f64, params: &SimParams) -> World {
    let mesh = box_mesh(DVec3::splat(-0.1), DVec3::splat(0.1));
    let scene = scene_of(vec![(
        "cube".into(),
        mesh,
        DMat4::from_translation(DVec3::new(0.3, -0.2, z0)),
    )]);
    World::from_scene(&scene, params).unwrap()
}

#[test]
fn explicit_euler_free_fall_is_its_discrete_closed_form() {
    // x_{n+1} = x_n + h v_n, v_{n+1} = v_n − h g  ⇒  z_n = z0 − v0 n h − g h² n(n−1)/2, v_n = −v0 − g n h.
    let params = SimParams {
        v0: 0.7,
        floor: Some(-1e6),
        ..SimParams::default()
    };
    let (z0, g, v0, h) = (50.0, params.gravity, params.v0, params.dt());
    let mut world = cube_world(z0, &params);
    for n in 1..=2400u64 {
        world.step();
        let nf = n as f64;
        let z = z0 - v0 * nf * h - g * h * h * nf * (nf - 1.0) / 2.0;
        let b = &world.bodies()[0];
        assert!(
            (b.position().z - z).abs() < 1e-12 * z0.max(1.0),
            "step {n}: {} vs {z}",
            b.position().z
        );
        assert!((b.velocity().z - (-v0 - g * nf * h)).abs() < 1e-12 * 100.0);
        assert_eq!(b.position().x, 0.3);
        assert!(world.impact().is_none());
    }
}

/// Largest error of the centre's height against the exact parabola over 1 s.
fn parabola_error(integrator: Integrator, substeps: u32) -> f64 {
    let params = SimParams {
        integrator,
        substeps,
        v0: 2.0,
        floor: Some(-1e6),
        ..SimParams::default()
    };
    let mut world = cube_world(0.0, &params);
    let mut worst: f64 = 0.0;
    for _ in 0..24 {
        world.step_frame();
        let t = world.time();
        let exact = -params.v0 * t - 0.5 * params.gravity * t * t;
        worst = worst.max((world.bodies()[0].position().z - exact).abs());
    }
    worst
}

#[test]
fn integrators_converge_at_their_orders_on_the_parabola() {
    // Explicit and semi-implicit Euler err by exactly g·h·t/2 (first order): halving dt halves
    // the error (ratio 2 within 1e-6). RK4 is exact on a parabola: error at rounding level.
    for integrator in [Integrator::ExplicitEuler, Integrator::SemiImplicitEuler] {
        let (e1, e2) = (parabola_error(integrator, 10), parabola_error(integrator, 20));
        let h = 1.0 / 240.0;
        assert!((e1 - 9.81 * h * 1.0 / 2.0).abs() < 1e-9, "{integrator:?}: {e1}");
        assert!((e1 / e2 - 2.0).abs() < 1e-6, "{integrator:?}: ratio {}", e1 / e2);
    }
    for substeps in [1, 10, 100] {
        assert!(parabola_error(Integrator::Rk4, substeps) < 1e-12);
    }
}

#[test]
fn impact_at_the_step_the_centre_reaches_impact_height() {
    // The centre starts at 3.0; impact height 1.0 above the floor at 0.5: the first step n with
    // z_n ≤ 1.5 (explicit Euler closed form) is the impact step.
    let params = SimParams {
        floor: Some(0.5),
        v0: 0.3,
        ..SimParams::default()
    };
    let mut world = cube_world(3.0, &params);
    let h = params.dt();
    let z = |n: f64| 3.0 - 0.3 * n * h - 9.81 * h * h * n * (n - 1.0) / 2.0;
    let n_expected = (1u64..).find(|&n| z(n as f64) <= 1.5).unwrap();
    while world.impact().is_none() {
        world.step();
    }
    let impact = world.impact().unwrap();
    assert_eq!(impact.step, n_expected);
    assert_eq!(impact.frame, n_expected.div_ceil(10));
    let speed = 0.3 + 9.81 * n_expected as f64 * h;
    assert!((impact.speed - speed).abs() < 1e-12);
    // A single piece is its own outermost piece: rebound e·|v| up plus a 1.5 m/s burst, ±10 %.
    let v = world.bodies()[0].velocity();
    let nominal = DVec3::new(0.0, 0.0, 0.4 * speed).length().hypot(1.5);
    assert!(v.length() >= 0.9 * nominal - 1e-12 && v.length() <= 1.1 * nominal + 1e-12);
    assert!(
        (v.z / v.truncate().length() - 0.4 * speed / 1.5).abs() < 1e-12,
        "direction kept"
    );
}

#[test]
fn touching_the_floor_first_is_an_impact_too() {
    // Impact height 0 and a tall thin piece: it touches the floor before its centre gets there.
    let params = SimParams {
        impact_height: 0.0,
        floor: Some(0.0),
        v0: 5.0,
        ..SimParams::default()
    };
    let mesh = box_mesh(DVec3::new(-0.05, -0.05, -1.0), DVec3::new(0.05, 0.05, 1.0));
    let scene = scene_of(vec![(
        "pole".into(),
        mesh,
        DMat4::from_translation(DVec3::new(0.0, 0.0, 1.5)),
    )]);
    let mut world = World::from_scene(&scene, &params).unwrap();
    while world.impact().is_none() {
        world.step();
        assert!(world.steps() < 10_000);
    }
    // Lifted back onto the floor at the impact step, not below it.
    let b = &world.bodies()[0];
    assert!(b.lowest_z() >= 0.0 && b.lowest_z() < 1e-12, "{}", b.lowest_z());
}

#[test]
fn burst_is_radial_and_spin_is_about_z_cross_r() {
    let cells = fractured_cube(DVec3::new(-0.5, -0.5, 2.0), DVec3::new(0.5, 0.5, 3.0), 20, 5);
    let params = SimParams {
        floor: Some(0.0),
        ..SimParams::default()
    };
    let mut world = World::from_scene(&pieces_scene(cells), &params).unwrap();
    while world.impact().is_none() {
        world.step();
    }
    let speed = world.impact().unwrap().speed;
    let bodies = world.bodies();
    let total: f64 = bodies.iter().map(|b| b.mass).sum();
    let centre = bodies.iter().map(|b| b.position() * b.mass).sum::<DVec3>() / total;
    let d = |b: &icefall::sim::Body| (b.position() - centre).truncate();
    let d_max = bodies.iter().map(|b| d(b).length()).fold(0.0, f64::max);
    for b in bodies {
        let r = d(b).normalize();
        let nominal = DVec3::new(0.0, 0.0, 0.4 * speed) + (1.5 * d(b).length() / d_max * r).extend(0.0);
        let v = b.velocity();
        let scale = v.length() / nominal.length();
        assert!((0.9 - 1e-12..=1.1 + 1e-12).contains(&scale), "{scale}");
        assert!(
            (v - nominal * scale).length() < 1e-12 * nominal.length(),
            "direction of v"
        );
        let w = b.angular_velocity();
        let axis = DVec3::Z.cross(r.extend(0.0));
        assert!((w.length() / 4.0 - 1.0).abs() <= 0.1 + 1e-12);
        assert!((w.normalize() - axis).length() < 1e-9);
    }
}
