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
/// R(q)ᵀ·L (the world L is unchanged: no torque).
pub fn free_rotation(q: DQuat, l_body: DVec3, inv_inertia: DVec3, h: f64) -> DQuat {
    let omega2 = (inv_inertia * l_body).length_squared();
    if omega2 == 0.0 {
        return q;
    }
    // The usual step turns by less than MAX_ANGLE and needs no split (nor a square root).
    if h * h * omega2 <= MAX_ANGLE * MAX_ANGLE {
        // |q| = 1, so normalising the product normalises the Cayley factor too: one square root.
        return (q * Midpoint::new(inv_inertia, h).cayley(l_body)).normalize();
    }
    split_rotation(q, l_body, inv_inertia, h, omega2)
}

/// [`free_rotation`] of a step that turns by more than [`MAX_ANGLE`] (|ω|² = `omega2`), as
/// sub-steps that each turn by less.
#[cold]
#[inline(never)]
fn split_rotation(q: DQuat, l_body: DVec3, inv_inertia: DVec3, h: f64, omega2: f64) -> DQuat {
    let n = (h * omega2.sqrt() / MAX_ANGLE).ceil().clamp(1.0, 1e6) as u32;
    let solver = Midpoint::new(inv_inertia, h / f64::from(n));
    let (mut q, mut l_body) = (q, l_body);
    for i in 0..n {
        let cayley = solver.cayley(l_body);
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
    let rot = Midpoint::new(j, h).cayley(l0).normalize();
    (rot, rot.inverse() * l0)
}

/// The implicit-midpoint solve for one body and step length h: what does not depend on L.
///
/// In components the gyroscopic term is L × J L = Δ ∘ (L_y L_z, L_z L_x, L_x L_y) with
/// Δ = (J_z − J_y, J_x − J_z, J_y − J_x) (Euler's equations as usually written): two products
/// and no cancellation per component, and only the body's anisotropy enters, so a nearly round
/// piece converges in a few passes even when it spins fast.
struct Midpoint {
    /// (h/2)·J, J the inverse principal moments: half the rotation vector is (h/2)·J·L_m.
    half_j: DVec3,
    /// (h/2)·Δ.
    half_delta: DVec3,
    /// (h·(J_max − J_min)/2)²: the fixed-point map's Lipschitz constant k is at most
    /// √(this·|L|²).
    spread2: f64,
    /// The fixed-point loop's stopping bound on δ² (see [`Midpoint::cayley`]).
    bound: f64,
}

/// Relative tolerance of the solve for L_m (a few ulps of |L|).
const TOLERANCE: f64 = 4.0 * f64::EPSILON;

/// (L_y L_z, L_z L_x, L_x L_y): L × J L = Δ ∘ this.
#[inline(always)]
fn pairs(l: DVec3) -> DVec3 {
    DVec3::new(l.y * l.z, l.z * l.x, l.x * l.y)
}

impl Midpoint {
    #[inline(always)]
    fn new(j: DVec3, h: f64) -> Midpoint {
        let half = 0.5 * h;
        let spread2 = (half * (j.max_element() - j.min_element())).powi(2);
        Midpoint {
            half_j: half * j,
            half_delta: half * DVec3::new(j.z - j.y, j.x - j.z, j.y - j.x),
            spread2,
            // δ·k/(1 − k) ≤ tol·|L| holds once δ² ≤ 0.9·tol²·|L|²/k², as (1 − k)² > 0.9 when
            // k < 0.05 (no square roots); |L|² cancels against k².
            bound: 0.9 * TOLERANCE * TOLERANCE / spread2,
        }
    }

    /// The rotation C of [`midpoint_step`] from L₀ = `l0`, as the unnormalised quaternion
    /// (1, a/2), a = h·J·L_m.
    #[inline(always)]
    fn cayley(&self, l0: DVec3) -> DQuat {
        // Explicit predictor, then iterate on L_m = L₀ + (h/2) L_m × J L_m. Since
        // L × J L = L × (J − c·I) L for any c (L × L = 0), the map's Lipschitz constant is at most
        // h·|L|·max|J − c|, so with c the mean of the extreme moments at most
        // k = h·|L|·(J_max − J_min)/2. Below 0.05 plain fixed-point iteration converges fast
        // (each pass gains more than a digit) and is cheaper than Newton. After a pass that
        // moved L_m by δ, the remaining error is at most δ·k/(1 − k): the loop stops once that is
        // below the tolerance, without a last pass that would only confirm it.
        let mut lm = l0 + self.half_delta * pairs(l0);
        let l2 = l0.length_squared();
        if self.spread2 * l2 < 0.05 * 0.05 {
            // The first pass is not tested: it rarely ends the loop (about one solve in ten in
            // the benchmark), and the test costs nearly as much as a pass.
            lm = l0 + self.half_delta * pairs(lm);
            for _ in 0..40 {
                let next = l0 + self.half_delta * pairs(lm);
                let done = (next - lm).length_squared() <= self.bound;
                lm = next;
                if done {
                    break;
                }
            }
        } else {
            lm = newton(self.half_delta, l0, lm, l2);
        }
        let half_a = self.half_j * lm;
        DQuat::from_xyzw(half_a.x, half_a.y, half_a.z, 1.0)
    }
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
