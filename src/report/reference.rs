//! Closed-form references the measured runs are compared against.
//!
//! * Free flight of a centre of mass under constant gravity is a parabola,
//!   `x(t) = x₀ + v₀ t + ½ g t²`: exact, so every integrator's position error before impact is
//!   measured against it.
//! * A torque-free rigid body keeps its kinetic energy `½ ω·Iω` and its world angular momentum
//!   `L = I ω` (I the world inertia tensor `R I_body Rᵀ`): their drift measures an integrator.
//! * A torque-free *symmetric* body (two equal principal moments, I₁ = I₂ ≠ I₃) has a closed-form
//!   orientation: it turns about the fixed vector L at the rate |L|/I₁ while spinning about its own
//!   symmetry axis at the rate ω₃ (I₁ − I₃)/I₁. This is the exact reference for orientation error.

use glam::{DMat3, DQuat, DVec3};

/// Position at time `t` of a point thrown from `x0` with velocity `v0` under constant gravity `g`.
pub fn free_flight_position(x0: DVec3, v0: DVec3, g: DVec3, t: f64) -> DVec3 {
    x0 + v0 * t + 0.5 * g * t * t
}

/// Velocity at time `t` of the same free flight.
pub fn free_flight_velocity(v0: DVec3, g: DVec3, t: f64) -> DVec3 {
    v0 + g * t
}

/// Rotational kinetic energy `½ ω·Iω` (I and ω in the same frame).
pub fn rotational_energy(inertia: DMat3, omega: DVec3) -> f64 {
    0.5 * omega.dot(inertia * omega)
}

/// Angular momentum `Iω` about the centre of mass (I and ω in the same frame).
pub fn angular_momentum(inertia: DMat3, omega: DVec3) -> DVec3 {
    inertia * omega
}

/// World inertia tensor of a body whose body-frame tensor is `body` and orientation `r`: `R I Rᵀ`.
pub fn world_inertia(r: DMat3, body: DMat3) -> DMat3 {
    r * body * r.transpose()
}

/// How far a matrix is from a rotation's orthonormality: the largest entry of `|RᵀR − 1|`.
pub fn orthonormality_error(r: DMat3) -> f64 {
    let d = r.transpose() * r - DMat3::IDENTITY;
    d.to_cols_array().iter().fold(0.0_f64, |m, x| m.max(x.abs()))
}

/// The angle in radians of the rotation that takes orientation `a` to orientation `b`.
/// Unit quaternions cover rotations twice (q and −q are the same rotation): the absolute value of
/// the dot product picks the shorter way, so the result lies in [0, π].
pub fn rotation_angle_between(a: DQuat, b: DQuat) -> f64 {
    let a = a.normalize();
    let b = b.normalize();
    // For unit quaternions on the same hemisphere, |b − a| = 2 sin(θ/4). Unlike 2·acos(a·b), this
    // keeps all digits for tiny angles, and θ/4 ≤ π/4 keeps the arcsine well conditioned.
    let chord = (b - a * a.dot(b).signum()).length();
    4.0 * (0.5 * chord).min(1.0).asin()
}

/// Closed-form orientation at time `t` of a torque-free body with principal moments
/// (`i1`, `i1`, `i3`) about its body axes, starting at orientation `r0` with body-frame angular
/// velocity `omega0_body`.
///
/// With L = R I ω fixed in space and ω₃ (the body z component) constant, the world angular
/// velocity splits as ω = L/I₁ + ω₃ (1 − I₃/I₁) ê₃, hence R(t) = exp(t L/I₁) · R₀ · exp(t ψ̇ e₃)
/// with the body-frame spin rate ψ̇ = ω₃ (I₁ − I₃)/I₁.
pub fn symmetric_top_orientation(r0: DQuat, i1: f64, i3: f64, omega0_body: DVec3, t: f64) -> DQuat {
    let l_body = DVec3::new(i1 * omega0_body.x, i1 * omega0_body.y, i3 * omega0_body.z);
    let l_world = r0 * l_body;
    let precession = DQuat::from_scaled_axis(l_world * (t / i1));
    let spin = DQuat::from_rotation_z(omega0_body.z * (i1 - i3) / i1 * t);
    (precession * r0 * spin).normalize()
}

/// World angular velocity of the same symmetric top at time `t` (for checks and initial states).
pub fn symmetric_top_omega(r0: DQuat, i1: f64, i3: f64, omega0_body: DVec3, t: f64) -> DVec3 {
    let r = symmetric_top_orientation(r0, i1, i3, omega0_body, t);
    let l_world = r0 * DVec3::new(i1 * omega0_body.x, i1 * omega0_body.y, i3 * omega0_body.z);
    let axis = r * DVec3::Z;
    l_world / i1 + omega0_body.z * (1.0 - i3 / i1) * axis
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parabola_matches_kinematics() {
        let g = DVec3::new(0.0, 0.0, -9.81);
        let x0 = DVec3::new(1.0, 2.0, 10.0);
        let v0 = DVec3::new(0.5, 0.0, -1.0);
        // Dropped from rest, a body falls ½ g t² = 4.905 m in 1 s.
        let drop = free_flight_position(DVec3::ZERO, DVec3::ZERO, g, 1.0);
        assert!((drop.z + 4.905).abs() < 1e-15);
        // Finite differences of the position reproduce the velocity to O(h²).
        let (t, h) = (0.7, 1e-4);
        let fd =
            (free_flight_position(x0, v0, g, t + h) - free_flight_position(x0, v0, g, t - h)) / (2.0 * h);
        assert!((fd - free_flight_velocity(v0, g, t)).length() < 1e-9);
    }

    #[test]
    fn energy_and_momentum_of_a_principal_spin() {
        let inertia = DMat3::from_diagonal(DVec3::new(1.0, 2.0, 3.0));
        let omega = DVec3::new(0.0, 5.0, 0.0);
        assert_eq!(rotational_energy(inertia, omega), 25.0);
        assert_eq!(angular_momentum(inertia, omega), DVec3::new(0.0, 10.0, 0.0));
        // The energy is a scalar: the same in the world frame as in the body frame.
        let r = DMat3::from_quat(DQuat::from_euler(glam::EulerRot::ZYX, 0.3, -1.1, 2.0));
        let e_world = rotational_energy(world_inertia(r, inertia), r * omega);
        assert!((e_world - 25.0).abs() < 1e-12);
    }

    #[test]
    fn orthonormality_error_sees_scaling_and_not_rotation() {
        let r = DMat3::from_quat(DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), 1.3));
        assert!(orthonormality_error(r) < 1e-15);
        // Scaling one column by (1 + ε) makes the diagonal entry (1 + ε)² − 1 ≈ 2ε.
        let s = DMat3::from_cols(r.x_axis * (1.0 + 1e-6), r.y_axis, r.z_axis);
        assert!((orthonormality_error(s) - 2e-6).abs() < 1e-11);
    }

    #[test]
    fn rotation_angle_is_double_cover_safe_and_accurate_when_small() {
        let a = DQuat::from_rotation_x(0.4);
        let b = a * DQuat::from_rotation_y(1e-9);
        assert!((rotation_angle_between(a, b) - 1e-9).abs() < 1e-20);
        assert!((rotation_angle_between(a, -b) - 1e-9).abs() < 1e-20);
        let c = a * DQuat::from_rotation_z(2.5);
        assert!((rotation_angle_between(a, c) - 2.5).abs() < 1e-12);
        assert!((rotation_angle_between(-a, c) - 2.5).abs() < 1e-12);
    }

    /// Euler's equations integrated by a tiny-step RK4 in the body frame must agree with the closed
    /// form of the symmetric top, and the closed form must keep L and the energy.
    #[test]
    fn symmetric_top_closed_form_solves_eulers_equations() {
        let (i1, i3) = (2.0, 0.5);
        let inertia = DVec3::new(i1, i1, i3);
        let r0 = DQuat::from_rotation_x(0.3);
        let w0 = DVec3::new(1.0, -0.5, 7.0);
        // State: orientation q and body angular velocity w; q̇ = ½ q (0, w), I ẇ = (I w) × w.
        let deriv = |q: DQuat, w: DVec3| {
            let dq = q * DQuat::from_xyzw(w.x, w.y, w.z, 0.0) * 0.5;
            let dw = (inertia * w).cross(w) / inertia;
            (dq, dw)
        };
        let (mut q, mut w) = (r0, w0);
        let (h, steps) = (1e-4, 20_000);
        for _ in 0..steps {
            let (q1, w1) = deriv(q, w);
            let (q2, w2) = deriv(q + q1 * (0.5 * h), w + w1 * (0.5 * h));
            let (q3, w3) = deriv(q + q2 * (0.5 * h), w + w2 * (0.5 * h));
            let (q4, w4) = deriv(q + q3 * h, w + w3 * h);
            q = (q + (q1 + q2 * 2.0 + q3 * 2.0 + q4) * (h / 6.0)).normalize();
            w += (w1 + 2.0 * w2 + 2.0 * w3 + w4) * (h / 6.0);
        }
        let t = h * steps as f64;
        let exact = symmetric_top_orientation(r0, i1, i3, w0, t);
        assert!(
            rotation_angle_between(q, exact) < 1e-9,
            "{}",
            rotation_angle_between(q, exact)
        );
        let omega_exact = symmetric_top_omega(r0, i1, i3, w0, t);
        assert!((q * w - omega_exact).length() < 1e-9);
        // Invariants of the closed form itself.
        let body = DMat3::from_diagonal(inertia);
        let i_world = |t: f64| {
            world_inertia(
                DMat3::from_quat(symmetric_top_orientation(r0, i1, i3, w0, t)),
                body,
            )
        };
        let l0 = angular_momentum(i_world(0.0), symmetric_top_omega(r0, i1, i3, w0, 0.0));
        let l1 = angular_momentum(i_world(t), omega_exact);
        assert!((l1 - l0).length() < 1e-12 * l0.length());
        let e0 = rotational_energy(body, w0);
        assert!((rotational_energy(i_world(t), omega_exact) - e0).abs() < 1e-12 * e0);
    }
}
