//! Rotation: the seed's 4×4 move equals our rotate-about-centre update; torque-free flight keeps
//! angular momentum and energy, even for slivers about their unstable axis and at 1000 rad/s.

mod sim_support;

use glam::{DMat3, DMat4, DQuat, DVec3, EulerRot};
use icefall::report::reference::{rotation_angle_between, symmetric_top_omega, symmetric_top_orientation};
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

/// Kinetic energy ½ L·I(q)⁻¹L depends on the orientation (L is kept exactly in torque-free
/// flight, so it measures nothing): its largest relative drift, and |ω| at the end (how far the
/// piece tumbled: Dzhanibekov flips).
fn drift(w: &mut World, seconds: f64) -> (f64, f64) {
    let e0 = w.bodies()[0].kinetic_energy();
    let frames = (seconds * w.params().fps).round() as u64;
    let mut worst_e: f64 = 0.0;
    for _ in 0..frames {
        w.step_frame();
        worst_e = worst_e.max((w.bodies()[0].kinetic_energy() / e0 - 1.0).abs());
    }
    (worst_e, w.bodies()[0].angular_velocity().length())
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
    let (e, omega) = drift(&mut w, 5.0);
    assert!(
        (omega / 100.0 - 1.0).abs() < 0.5,
        "|ω| stays near 100 rad/s: {omega}"
    );
    // Bound: the midpoint rule keeps energy to its Newton tolerance; 1e-9 over 12,000 steps.
    assert!(e < 1e-9, "energy drift {e}");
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
    let (e, omega) = drift(&mut w, 2.0);
    assert!(e < 1e-9, "{e}");
    assert!(omega < 1000.0 * 1.5, "{omega}");
}

/// A torque-free symmetric top: a 0.4 × 0.4 × 0.1 m box (I₁ = I₂ about x and y, I₃ about z)
/// loaded axis-aligned, so its loaded pose is a principal frame with the symmetry axis along z,
/// spun at `omega` (world = body at the start) and flown for `seconds` with `substeps`. Returns
/// its orientation and angular velocity against the closed form of `report::reference`.
fn symmetric_top(substeps: u32, omega: DVec3, seconds: f64) -> (f64, f64) {
    let scene = scene_of(vec![(
        "top".into(),
        box_mesh(DVec3::new(-0.2, -0.2, -0.05), DVec3::new(0.2, 0.2, 0.05)),
        DMat4::from_translation(DVec3::new(0.0, 0.0, 50.0)),
    )]);
    let params = SimParams {
        gravity: 0.0,
        substeps,
        floor: Some(-1e9),
        ..SimParams::default()
    };
    let mut w = World::from_scene(&scene, &params).unwrap();
    w.bodies_mut()[0].set_velocity(DVec3::ZERO, omega);
    // The moments from the box's own formula, m(b² + c²)/12 (independent of the mass code).
    let m = w.bodies()[0].mass;
    let (i1, i3) = (m * (0.16 + 0.01) / 12.0, m * (0.16 + 0.16) / 12.0);
    let steps = (seconds / w.dt()).round() as u64;
    for _ in 0..steps {
        w.step();
    }
    let t = w.time();
    let b = &w.bodies()[0];
    let angle = rotation_angle_between(
        b.orientation(),
        symmetric_top_orientation(DQuat::IDENTITY, i1, i3, omega, t),
    );
    let omega_error = (b.angular_velocity() - symmetric_top_omega(DQuat::IDENTITY, i1, i3, omega, t))
        .length()
        / omega.length();
    (angle, omega_error)
}

#[test]
fn a_symmetric_top_follows_the_closed_form() {
    // ω tilted 0.6 rad off the symmetry axis: it precesses about L at |L|/I₁ ≈ 11 rad/s while
    // spinning about its axis. After 2 s (about 3.5 turns of precession) at the default dt the
    // orientation is within 1e-3 rad of the exact one (6.7e-4 measured), ω within 5e-4.
    let omega = DVec3::new(3.0, 0.0, 5.0);
    let (angle, omega_error) = symmetric_top(10, omega, 2.0);
    eprintln!("orientation {angle} rad, ω {omega_error}");
    assert!(angle < 1e-3, "orientation off by {angle} rad");
    assert!(omega_error < 5e-4, "ω off by {omega_error} (relative)");
}

#[test]
fn rotation_converges_at_second_order_to_the_exact_top() {
    // The orientation error after 1 s against the closed form, at dt = 1/240, 1/480, 1/960 s:
    // the implicit midpoint rule is second order, so each halving divides it by 4.
    let omega = DVec3::new(3.0, 0.0, 5.0);
    let errors: Vec<f64> = [10, 20, 40]
        .iter()
        .map(|&s| symmetric_top(s, omega, 1.0).0)
        .collect();
    for pair in errors.windows(2) {
        let order = (pair[0] / pair[1]).log2();
        assert!((order - 2.0).abs() < 0.05, "order {order} ({errors:?})");
        eprintln!("order {order} ({errors:?})");
    }
}
