//! Rotation: the seed's 4×4 move equals our rotate-about-centre update; torque-free flight keeps
//! angular momentum and energy, even for slivers about their unstable axis and at 1000 rad/s.

mod sim_support;

use glam::{DMat3, DMat4, DQuat, DVec3, EulerRot};
use icefall::sim::{SimParams, World};
use sim_support::*;

/// The seed's Algorithm 3 (f_move), transcribed: X is a node's 4×4 matrix, dX the displacement,
/// dTH the rotation angles. M = Xop·Rz·Ry·Rx·Xon·(D·X), Xop/Xon = ±translation of D·X.
fn seed_move(x: DMat4, dx: DVec3, dth: DVec3) -> DMat4 {
    let d = DMat4::from_translation(dx);
    let (cx, sx) = (dth.x.cos(), dth.x.sin());
    let (cy, sy) = (dth.y.cos(), dth.y.sin());
    let (cz, sz) = (dth.z.cos(), dth.z.sin());
    // Written row by row as in the seed, then transposed into glam's column-major storage.
    let rows = |r: [[f64; 4]; 4]| DMat4::from_cols_array_2d(&r).transpose();
    let rx = rows([
        [1., 0., 0., 0.],
        [0., cx, -sx, 0.],
        [0., sx, cx, 0.],
        [0., 0., 0., 1.],
    ]);
    let ry = rows([
        [cy, 0., sy, 0.],
        [0., 1., 0., 0.],
        [-sy, 0., cy, 0.],
        [0., 0., 0., 1.],
    ]);
    let rz = rows([
        [cz, -sz, 0., 0.],
        [sz, cz, 0., 0.],
        [0., 0., 1., 0.],
        [0., 0., 0., 1.],
    ]);
    let x = d * x;
    let t = x.w_axis.truncate();
    let xop = DMat4::from_translation(t);
    let xon = DMat4::from_translation(-t);
    xop * rz * ry * rx * xon * x
}

fn max_abs(m: DMat4) -> f64 {
    m.to_cols_array().iter().fold(0.0, |a, &b| a.max(b.abs()))
}

fn spinning_piece(omega: DVec3, mesh_half: DVec3) -> World {
    // The node's origin is the piece's centre (Blender's "origin to geometry"), which is what the
    // seed's form rotates about.
    let world = DMat4::from_rotation_translation(DQuat::from_rotation_z(0.4), DVec3::new(1.0, 2.0, 30.0));
    let scene = scene_of(vec![("p".into(), box_mesh(-mesh_half, mesh_half), world)]);
    let params = SimParams {
        gravity: 0.0,
        floor: Some(-1e9),
        impact_height: 0.0,
        ..SimParams::default()
    };
    let mut w = World::from_scene(&scene, &params).unwrap();
    // No gravity, no v0: the model never declares impact; give the piece its spin by hand.
    w.bodies_mut()[0].set_velocity(DVec3::new(0.2, -0.1, 0.05), omega);
    w
}

#[test]
fn each_step_is_the_seeds_move_about_the_centre() {
    let mut w = spinning_piece(DVec3::new(3.0, -1.0, 2.0), DVec3::new(0.3, 0.1, 0.05));
    let node_world =
        DMat4::from_rotation_translation(DQuat::from_rotation_z(0.4), DVec3::new(1.0, 2.0, 30.0));
    for _ in 0..50 {
        let before = w.bodies()[0].clone();
        w.step();
        let after = &w.bodies()[0];
        // The step's displacement and its rotation (world), as the seed's dX and dTH (Rz·Ry·Rx).
        let dx = after.position() - before.position();
        let dq = after.orientation() * before.orientation().inverse();
        let (z, y, x) = dq.to_euler(EulerRot::ZYX);
        let seed = seed_move(before.delta() * node_world, dx, DVec3::new(x, y, z));
        let ours = after.delta() * node_world;
        assert!(max_abs(seed - ours) < 1e-12, "{seed} vs {ours}");
    }
}

#[test]
fn orientation_stays_orthonormal() {
    let mut w = spinning_piece(DVec3::new(30.0, -10.0, 20.0), DVec3::new(0.3, 0.1, 0.02));
    for _ in 0..24 * 10 {
        w.step_frame();
    }
    let q = w.bodies()[0].orientation();
    assert!((q.length() - 1.0).abs() < 1e-14);
    let r = DMat3::from_quat(q);
    let err = r * r.transpose() - DMat3::IDENTITY;
    assert!(err.to_cols_array().iter().all(|e| e.abs() < 1e-14));
}

/// Energy and |L| in the body frame both depend on the orientation: their drift measures it.
fn drift(w: &mut World, seconds: f64) -> (f64, f64, f64) {
    let b0 = w.bodies()[0].clone();
    let (e0, l0) = (b0.kinetic_energy(), b0.angular_momentum());
    let frames = (seconds * w.params().fps).round() as u64;
    let mut worst_e: f64 = 0.0;
    let mut worst_l: f64 = 0.0;
    for _ in 0..frames {
        w.step_frame();
        let b = &w.bodies()[0];
        worst_e = worst_e.max((b.kinetic_energy() / e0 - 1.0).abs());
        // L recomputed from the state: I(q)·ω, with ω from the orientation.
        let l = b.inertia() * b.angular_velocity();
        worst_l = worst_l.max((l - l0).length() / l0.length());
    }
    // |ω| about the intermediate axis: how far it tumbled (Dzhanibekov flips).
    (worst_e, worst_l, w.bodies()[0].angular_velocity().length())
}

#[test]
fn sliver_about_its_intermediate_axis_neither_gains_energy_nor_momentum() {
    // A 1 × 0.01 × 0.001 m sliver: principal moments ∝ b²+c², a²+c², a²+b², ratio ≈ 1e4.
    let half = DVec3::new(0.5, 0.005, 0.0005);
    let mut w = spinning_piece(DVec3::ZERO, half);
    let m = w.bodies()[0].principal_moments();
    let (lo, hi) = (m.min_element(), m.max_element());
    assert!(hi / lo > 0.99e4, "ratio {}", hi / lo);
    // 100 rad/s about the intermediate axis (world y after the node's z rotation), plus a 1e-6 nudge.
    let axis = DQuat::from_rotation_z(0.4) * DVec3::Y;
    let omega = axis * 100.0 + DVec3::splat(1e-4);
    w.bodies_mut()[0].set_velocity(DVec3::ZERO, omega);
    let (e, l, omega) = drift(&mut w, 5.0);
    assert!(
        (omega / 100.0 - 1.0).abs() < 0.5,
        "|ω| stays near 100 rad/s: {omega}"
    );
    // Bounds: the midpoint rule keeps energy to its Newton tolerance; 1e-9 over 12,000 steps.
    assert!(e < 1e-9, "energy drift {e}");
    assert!(l < 1e-9, "momentum drift {l}");
}

#[test]
fn explicit_euler_on_eulers_equations_would_gain_energy() {
    // The trap the stable update avoids: ω ← ω + dt·I⁻¹(Iω × ω) on the same sliver.
    let i = DVec3::new(0.0001 + 0.01, 1.0 + 0.0001, 1.0 + 0.01) / 12.0;
    let mut w = DVec3::new(1.0, 100.0, 1.0);
    let e0 = 0.5 * w.dot(i * w);
    let mut gain: f64 = 1.0;
    for _ in 0..240 {
        w += (1.0 / 240.0) * ((i * w).cross(w) / i);
        gain = gain.max(0.5 * w.dot(i * w) / e0);
    }
    // It either overflows (NaN) or gains more than 50 %.
    assert!(
        gain.is_nan() || gain >= 1.5,
        "explicit Euler gained only {gain} in 1 s"
    );
}

#[test]
fn spin_1000_rad_per_s_stays_bounded() {
    let mut w = spinning_piece(DVec3::new(600.0, 700.0, -400.0), DVec3::new(0.1, 0.07, 0.02));
    let (e, l, omega) = drift(&mut w, 2.0);
    assert!(e < 1e-9 && l < 1e-9, "{e} {l}");
    assert!(omega < 1000.0 * 1.5, "{omega}");
}

#[test]
fn rotation_converges_at_second_order() {
    // Orientation after 0.5 s of asymmetric tumbling against a 4x finer run: error ratio ≈ 4.
    let run = |substeps: u32| {
        let world = DMat4::IDENTITY;
        let scene = scene_of(vec![(
            "p".into(),
            box_mesh(DVec3::ZERO, DVec3::new(0.6, 0.2, 0.1)),
            world,
        )]);
        let params = SimParams {
            gravity: 0.0,
            substeps,
            floor: Some(-1e9),
            ..SimParams::default()
        };
        let mut w = World::from_scene(&scene, &params).unwrap();
        w.bodies_mut()[0].set_velocity(DVec3::ZERO, DVec3::new(0.3, 1.0, 0.2));
        for _ in 0..12 {
            w.step_frame();
        }
        w.bodies()[0].orientation()
    };
    let angle = |a: DQuat, b: DQuat| a.angle_between(b);
    let reference = run(640);
    let (e1, e2) = (angle(run(10), reference), angle(run(20), reference));
    let order = (e1 / e2).log2();
    assert!((order - 2.0).abs() < 0.2, "order {order} ({e1}, {e2})");
}
