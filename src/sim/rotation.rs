//! Free rotation of a rigid body: Euler's equations with a scheme that cannot gain energy.
//!
//! In the body's principal frame the angular momentum L obeys dL/dt = L × ω, ω = J L with
//! J = diag(1/I₁, 1/I₂, 1/I₃) (the gyroscopic term). Explicit Euler on this equation multiplies
//! |L| by √(1 + dt²|ω|²) every step, so a sliver spinning about its intermediate axis gains energy
//! and blows up. We use the implicit midpoint rule instead,
//!
//!   L₁ = L₀ + dt · L_m × (J L_m),   L_m = (L₀ + L₁)/2,
//!
//! solved for L_m by fixed-point iteration when h·|L|·(J_max − J_min)/2 is small (L × J L only
//! sees J's anisotropy: its components are (J_z − J_y) L_y L_z and its cyclic shifts, which is how
//! the solver evaluates it), else Newton's method. The midpoint rule keeps every quadratic invariant
//! of the flow, here both |L|² and the kinetic energy ½ L·J L, to the solver's tolerance, at any step.
//! Written out it says L₁ = Cᵀ L₀ with C the Cayley rotation of the vector a = dt·ω_m (angle
//! 2·atan(|a|/2) about a, quaternion ∝ (1, a/2)). Turning the body by the same C,
//! q₁ = q₀ ⊗ C, makes the world angular momentum R₁ L₁ = R₀ L₀ exactly: torque-free flight
//! conserves it by construction, and the body frame and the world frame stay consistent.
//! The orientation is a unit quaternion, renormalised every step, so it never drifts off
//! orthonormal. Steps whose rotation angle dt·|ω| exceeds [`MAX_ANGLE`] are split, which bounds
//! the Cayley angle error (|a|³/12 per step) and keeps Newton's method in its basin.

use glam::{DMat3, DQuat, DVec3};

/// Largest rotation per sub-step (radians).
pub const MAX_ANGLE: f64 = 0.1;

/// Advances orientation `q` (principal frame → world) of a body with inverse principal inertia
/// `inv_inertia` over time `h`; `l_body` is its angular momentum in the principal frame,
/// R(q)ᵀ·L (the world L is unchanged: no torque). A body that turns many times keeps a
/// [`Gyro`] and calls [`Gyro::rotate`] instead, which spares the per-body set-up.
pub fn free_rotation(q: DQuat, l_body: DVec3, inv_inertia: DVec3, h: f64) -> DQuat {
    Gyro::new(inv_inertia).rotate(q, l_body, h)
}

/// What the midpoint solve needs of a body, whatever the step: J (the inverse principal
/// moments), its anisotropy Δ = (J_z − J_y, J_x − J_z, J_y − J_x) (Euler's equations as usually
/// written: L × J L = Δ ∘ (L_y L_z, L_z L_x, L_x L_y), two products and no cancellation per
/// component) and its spread J_max − J_min.
#[derive(Debug, Clone, Copy)]
pub struct Gyro {
    j: DVec3,
    delta: DVec3,
    spread: f64,
}

impl Gyro {
    pub fn new(inv_inertia: DVec3) -> Gyro {
        let j = inv_inertia;
        Gyro {
            j,
            delta: DVec3::new(j.z - j.y, j.x - j.z, j.y - j.x),
            spread: j.max_element() - j.min_element(),
        }
    }

    /// Δ = (J_z − J_y, J_x − J_z, J_y − J_x).
    pub(crate) fn delta(&self) -> DVec3 {
        self.delta
    }
    /// J_max − J_min.
    pub(crate) fn spread(&self) -> f64 {
        self.spread
    }

    /// [`free_rotation`] of this body.
    #[inline]
    pub fn rotate(&self, q: DQuat, l_body: DVec3, h: f64) -> DQuat {
        let omega2 = (self.j * l_body).length_squared();
        if omega2 == 0.0 {
            return q;
        }
        // The usual step turns by less than MAX_ANGLE and needs no split (nor a square root).
        if h * h * omega2 <= MAX_ANGLE * MAX_ANGLE {
            // |q| = 1, so normalising the product normalises the Cayley factor too: one square
            // root.
            let (half_a, _) = self.solve(l_body, h);
            return (q * cayley(half_a)).normalize();
        }
        self.split(q, l_body, h, omega2)
    }

    /// [`Gyro::rotate`] of a step that turns by more than [`MAX_ANGLE`] (|ω|² = `omega2`), as
    /// sub-steps that each turn by less. Between sub-steps the body-frame momentum is
    /// L₁ = 2 L_m − L₀ (the midpoint's definition; it equals Cᵀ L₀ to the solver's tolerance).
    #[cold]
    #[inline(never)]
    fn split(&self, q: DQuat, l_body: DVec3, h: f64, omega2: f64) -> DQuat {
        let n = (h * omega2.sqrt() / MAX_ANGLE).ceil().clamp(1.0, 1e6) as u32;
        let h = h / f64::from(n);
        let (mut q, mut l_body) = (q, l_body);
        for _ in 0..n {
            let (half_a, lm) = self.solve(l_body, h);
            q = (q * cayley(half_a)).normalize();
            l_body = 2.0 * lm - l_body;
        }
        q
    }

    /// The implicit-midpoint solve from L₀ = `l0` over `h`: half the rotation vector,
    /// a/2 = (h/2)·J·L_m, and L_m.
    ///
    /// Fixed-point iteration on L_m = L₀ + f(L_m), f(L) = (h/2) L × J L = D ∘ pairs(L) with
    /// D = (h/2)·Δ, from the explicit predictor L₀ + f(L₀). Since L × J L = L × (J − c·I) L for
    /// any c (L × L = 0), |f(L)| ≤ (k/2)·|L|²/|L₀| and f is k-Lipschitz on the ball |L| ≤ |L₀|,
    /// with c the mean of the extreme moments and k = h·|L₀|·(J_max − J_min)/2. The solution
    /// lies in that ball (L_m·L_m = L₀·L_m, as f(L_m) ⊥ L_m), and so do the iterates up to
    /// O(k²)·|L₀|. Hence |f(L_m)| ≤ |f(L₀)|/(1 − k), the predictor's error is at most
    /// e₀ = k·|f(L₀)|/(1 − k), and each pass multiplies the error bound by k (times 1 + O(k²),
    /// covered by a 6 % margin). Below k = 0.05 this converges fast (each pass gains more than a
    /// digit) and is cheaper than Newton: the passes run until the bound is below the tolerance,
    /// which costs one multiplication per pass instead of measuring each pass's change. Above,
    /// Newton's method.
    #[inline(always)]
    fn solve(&self, l0: DVec3, h: f64) -> (DVec3, DVec3) {
        let half = 0.5 * h;
        let d = half * self.delta;
        let l2 = l0.length_squared();
        let k2 = (half * self.spread).powi(2) * l2;
        let f0 = d * pairs(l0);
        let mut lm = l0 + f0;
        if k2 < 0.05 * 0.05 {
            // Squared error bound after the predictor (1/(1 − k)² < 1.11 and the margin), and
            // the tolerance on it.
            let mut error2 = 1.18 * k2 * f0.length_squared();
            let contraction2 = 1.06 * k2;
            let tolerance2 = TOLERANCE * TOLERANCE * l2;
            // The loop ends whatever L_m does: the bound is a scalar sequence, finite here
            // (|f(L₀)| ≤ (k/2)·|L₀|, and |L₀|² is finite, else k² is not below 0.05²), that
            // falls by 1.06·k² < 0.003 a pass (about ten passes at most, near k = 0.05).
            while error2 > tolerance2 {
                lm = l0 + d * pairs(lm);
                error2 *= contraction2;
            }
        } else {
            lm = newton(d, l0, lm, l2);
        }
        (half * self.j * lm, lm)
    }
}

/// The Cayley rotation of the rotation vector a, from a/2: the unnormalised quaternion (1, a/2)
/// (angle 2·atan(|a|/2) about a).
#[inline(always)]
fn cayley(half_a: DVec3) -> DQuat {
    DQuat::from_xyzw(half_a.x, half_a.y, half_a.z, 1.0)
}

/// One implicit-midpoint step of Euler's equations in the body frame: the body-frame rotation C
/// (as a quaternion) and the new body-frame angular momentum Cᵀ L₀.
pub fn midpoint_step(l0: DVec3, j: DVec3, h: f64) -> (DQuat, DVec3) {
    let rot = cayley(Gyro::new(j).solve(l0, h).0).normalize();
    (rot, rot.inverse() * l0)
}

/// Relative tolerance of the solve for L_m (a few ulps of |L|).
pub(crate) const TOLERANCE: f64 = 4.0 * f64::EPSILON;

/// (L_y L_z, L_z L_x, L_x L_y): L × J L = Δ ∘ this.
#[inline(always)]
fn pairs(l: DVec3) -> DVec3 {
    DVec3::new(l.y * l.z, l.z * l.x, l.x * l.y)
}

/// Newton's method on F(L_m) = L_m − L₀ − D ∘ (L_y L_z, L_z L_x, L_x L_y), D = (h/2)·Δ =
/// `half_delta`, from `lm`, for fast anisotropic spins (k ≥ 0.05), where fixed-point iteration is
/// slow or diverges; `l2` = |L₀|². Out of line: the usual step never takes it.
#[cold]
#[inline(never)]
fn newton(half_delta: DVec3, l0: DVec3, mut lm: DVec3, l2: f64) -> DVec3 {
    let d = half_delta;
    let tol2 = TOLERANCE * TOLERANCE * l2;
    for _ in 0..20 {
        let r = lm - l0 - d * pairs(lm);
        if r.length_squared() <= tol2 {
            break;
        }
        // dF = I − ∂(D ∘ pairs)/∂L, whose row i is D_i times the gradient of pairs_i.
        let jac = DMat3::from_cols(
            DVec3::new(1.0, -d.y * lm.z, -d.z * lm.y),
            DVec3::new(-d.x * lm.z, 1.0, -d.z * lm.x),
            DVec3::new(-d.x * lm.y, -d.y * lm.x, 1.0),
        );
        lm -= jac.inverse() * r;
    }
    lm
}

/// Principal moments and the rotation from the principal frame to the tensor's frame, for a
/// symmetric positive inertia tensor; the rotation has determinant +1.
pub fn principal_axes(inertia: DMat3) -> (DVec3, DQuat) {
    let m = nalgebra::Matrix3::from_fn(|r, c| inertia.col(c)[r]);
    let eig = nalgebra::SymmetricEigen::new(m);
    let col = |k: usize| {
        let v = eig.eigenvectors.column(k);
        DVec3::new(v[0], v[1], v[2])
    };
    let (e0, e1) = (col(0).normalize(), col(1).normalize());
    // Rebuild the third axis so the frame is exactly right-handed and orthonormal.
    let e1 = (e1 - e0 * e0.dot(e1)).normalize();
    let e2 = e0.cross(e1);
    let moments = DVec3::new(eig.eigenvalues[0], eig.eigenvalues[1], e2.dot(inertia * e2));
    (
        moments,
        DQuat::from_mat3(&DMat3::from_cols(e0, e1, e2)).normalize(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn midpoint_step_keeps_momentum_and_energy() {
        let j = DVec3::new(1.0, 1e-2, 1e-4);
        let mut l = DVec3::new(1e-3, 100.0, 1e-3);
        let (m0, e0) = (l.length(), l.dot(j * l));
        for _ in 0..1000 {
            l = midpoint_step(l, j, 0.01).1;
        }
        assert!((l.length() / m0 - 1.0).abs() < 1e-12);
        assert!((l.dot(j * l) / e0 - 1.0).abs() < 1e-10);
    }

    #[test]
    fn huge_momenta_end_in_a_unit_quaternion() {
        // |L|² near the top of the f64 range with a tiny anisotropy: the fixed-point branch,
        // whose products are near overflow; its pass count must still be bounded.
        let j = DVec3::new(1e-160, 2e-160, 3e-160);
        let l = DVec3::new(3e153, -2e153, 1e153);
        let start = DQuat::from_rotation_x(0.3);
        let q = free_rotation(start, l, j, 1.0 / 240.0);
        assert!(q.is_finite() && (q.length() - 1.0).abs() < 1e-15, "{q}");
        assert_ne!(q, start, "it turns (by about 3e-9 rad)");
    }

    #[test]
    fn principal_axes_diagonalise() {
        let r = DMat3::from_quat(DQuat::from_euler(glam::EulerRot::XYZ, 0.3, -1.1, 2.0));
        let d = DMat3::from_diagonal(DVec3::new(1.0, 2.0, 5.0));
        let inertia = r * d * r.transpose();
        let (moments, q) = principal_axes(inertia);
        let back = DMat3::from_quat(q) * DMat3::from_diagonal(moments) * DMat3::from_quat(q).transpose();
        assert!((back - inertia).to_cols_array().iter().all(|x| x.abs() < 1e-12));
        let mut sorted = moments.to_array();
        sorted.sort_by(f64::total_cmp);
        assert!((DVec3::from_array(sorted) - DVec3::new(1.0, 2.0, 5.0)).length() < 1e-12);
    }
}
