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
//! sees J's anisotropy), else Newton's method. The midpoint rule keeps every quadratic invariant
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
/// `inv_inertia` and world angular momentum `l` (unchanged: no torque) over time `h`.
pub fn free_rotation(q: DQuat, l: DVec3, inv_inertia: DVec3, h: f64) -> DQuat {
    let l_body = q.inverse() * l;
    let omega2 = (inv_inertia * l_body).length_squared();
    if omega2 == 0.0 {
        return q;
    }
    // The usual step turns by less than MAX_ANGLE and needs no split (nor a square root).
    let n = if h * h * omega2 <= MAX_ANGLE * MAX_ANGLE {
        1
    } else {
        (h * omega2.sqrt() / MAX_ANGLE).ceil().clamp(1.0, 1e6) as u32
    };
    let h = h / f64::from(n);
    let (mut q, mut l_body) = (q, l_body);
    for i in 0..n {
        let cayley = midpoint_cayley(l_body, inv_inertia, h);
        // |q| = 1, so normalising the product normalises the Cayley factor too: one square root.
        q = (q * cayley).normalize();
        if i + 1 < n {
            l_body = cayley.normalize().inverse() * l_body;
        }
    }
    q
}

/// One implicit-midpoint step of Euler's equations in the body frame: the body-frame rotation C
/// (as a quaternion) and the new body-frame angular momentum Cᵀ L₀.
pub fn midpoint_step(l0: DVec3, j: DVec3, h: f64) -> (DQuat, DVec3) {
    let rot = midpoint_cayley(l0, j, h).normalize();
    (rot, rot.inverse() * l0)
}

/// The rotation C of [`midpoint_step`] as the unnormalised quaternion (1, a/2).
fn midpoint_cayley(l0: DVec3, j: DVec3, h: f64) -> DQuat {
    let half = 0.5 * h;
    // L × J L does not change when a multiple of the identity is added to J (L × L = 0), so the
    // iteration uses J − c·I with c the mean of the extreme moments: only the body's anisotropy
    // enters, and a nearly round piece converges in a few passes even when it spins fast.
    let c = 0.5 * (j.max_element() + j.min_element());
    let jd = j - DVec3::splat(c);
    let residual = |lm: DVec3| lm - l0 - half * lm.cross(jd * lm);
    let tol2 = (4.0 * f64::EPSILON).powi(2) * l0.length_squared();
    // Explicit predictor, then iterate on L_m = L₀ + (h/2) L_m × J L_m. The map's Lipschitz
    // constant is at most k = h·|L|·max|J − c|; below 0.05 plain fixed-point iteration converges
    // fast (each pass gains more than a digit) and is cheaper than Newton. After a pass that moved
    // L_m by δ, the remaining error is at most δ·k/(1 − k): the loop stops once that is below the
    // tolerance, without a last pass that would only confirm it.
    let mut lm = l0 + half * l0.cross(jd * l0);
    let k2 = (h * (j.max_element() - c)).powi(2) * l0.length_squared();
    if k2 < 0.05 * 0.05 {
        // δ·k/(1 − k) ≤ tol holds once δ² ≤ 0.9·tol²/k², as (1 − k)² > 0.9 here (no square roots).
        let bound = 0.9 * tol2 / k2;
        for _ in 0..40 {
            let next = l0 + half * lm.cross(jd * lm);
            let done = (next - lm).length_squared() <= bound;
            lm = next;
            if done {
                break;
            }
        }
    } else {
        // Newton on F(L_m) = L_m − L₀ − (h/2) L_m × J L_m, dF = I − (h/2)([L_m]× J − [J L_m]×).
        for _ in 0..20 {
            let r = residual(lm);
            if r.length_squared() <= tol2 {
                break;
            }
            let jl = jd * lm;
            let jac = DMat3::IDENTITY - (skew(lm) * DMat3::from_diagonal(jd) - skew(jl)) * half;
            lm -= jac.inverse() * r;
        }
    }
    let a = h * (j * lm);
    DQuat::from_xyzw(0.5 * a.x, 0.5 * a.y, 0.5 * a.z, 1.0)
}

/// The matrix [a]× with [a]× b = a × b.
fn skew(a: DVec3) -> DMat3 {
    DMat3::from_cols(
        DVec3::new(0.0, a.z, -a.y),
        DVec3::new(-a.z, 0.0, a.x),
        DVec3::new(a.y, -a.x, 0.0),
    )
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
