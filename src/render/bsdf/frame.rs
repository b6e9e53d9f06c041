//! Trigonometry in the local shading frame, where the surface normal is +Z.
//!
//! Every angle a BSDF needs is read off the components of a unit vector: cos θ = z,
//! sin²θ = x² + y², tan²θ = sin²θ / cos²θ. No trigonometric function is called.

use glam::Vec3A;

/// cos θ of a unit vector: its component along the normal.
#[inline]
pub fn cos_theta(w: Vec3A) -> f32 {
    w.z
}

/// sin²θ = x² + y² (not 1 − z², which loses precision near the normal).
#[inline]
pub fn sin2_theta(w: Vec3A) -> f32 {
    w.x * w.x + w.y * w.y
}

/// tan²θ; infinite at grazing angles (cos θ = 0).
#[inline]
pub fn tan2_theta(w: Vec3A) -> f32 {
    sin2_theta(w) / (w.z * w.z)
}

/// Both directions on the same side of the surface (strictly: a direction in the tangent
/// plane is on neither side).
#[inline]
pub fn same_hemisphere(a: Vec3A, b: Vec3A) -> bool {
    a.z * b.z > 0.0
}

/// Mirror reflection of `wo` about the unit normal `n` (both pointing away from the surface).
#[inline]
pub fn reflect(wo: Vec3A, n: Vec3A) -> Vec3A {
    2.0 * wo.dot(n) * n - wo
}

/// Mirror reflection about the macro normal +Z.
#[inline]
pub fn reflect_z(wo: Vec3A) -> Vec3A {
    Vec3A::new(-wo.x, -wo.y, wo.z)
}

/// Refraction of `wo` through an interface with unit normal `n` (either side), by Snell's law
/// η₁ sin θ₁ = η₂ sin θ₂. `eta` is the IOR on the side `n` points away from over the IOR on the
/// side it points to. Returns the transmitted direction and the relative IOR η_t/η_i that the
/// ray actually saw (`eta` or `1/eta`), or `None` on total internal reflection.
#[inline]
pub fn refract(wo: Vec3A, n: Vec3A, eta: f32) -> Option<(Vec3A, f32)> {
    let mut cos_i = n.dot(wo);
    let (mut eta, mut n) = (eta, n);
    if cos_i < 0.0 {
        // Leaving through the side `n` points to: swap the media.
        eta = 1.0 / eta;
        cos_i = -cos_i;
        n = -n;
    }
    let sin2_i = (1.0 - cos_i * cos_i).max(0.0);
    let sin2_t = sin2_i / (eta * eta);
    if sin2_t >= 1.0 {
        return None;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    // The tangential component shrinks by 1/η, the normal one is what makes the vector unit.
    let wt = -wo / eta + (cos_i / eta - cos_t) * n;
    Some((wt, eta))
}

/// (sin φ, cos φ) of φ = 2π·`u` for `u` in [0, 1), to within 2e-7: the angle of a sampled
/// azimuth. No call into libm and no branch: the quarter turn containing φ is taken from `u`
/// exactly (u·4 is exact in binary), the rest, θ in [−π/4, π/4), goes into short Taylor series
/// (the first neglected terms, θ¹¹/11! and θ¹⁰/10!, are below 3e-8), and the result is rotated
/// by π/4 and the quarter turns.
#[inline]
pub fn sin_cos_turn(u: f32) -> (f32, f32) {
    let x = u * 4.0;
    let quarter = x.floor();
    let theta = (x - quarter - 0.5) * std::f32::consts::FRAC_PI_2;
    let t2 = theta * theta;
    let s = theta
        * (1.0 + t2 * (-1.0 / 6.0 + t2 * (1.0 / 120.0 + t2 * (-1.0 / 5040.0 + t2 * (1.0 / 362_880.0)))));
    let c = 1.0 + t2 * (-0.5 + t2 * (1.0 / 24.0 + t2 * (-1.0 / 720.0 + t2 * (1.0 / 40_320.0))));
    // Turn by π/4: the angle is now φ − quarter·π/2.
    let (s, c) = (
        (s + c) * std::f32::consts::FRAC_1_SQRT_2,
        (c - s) * std::f32::consts::FRAC_1_SQRT_2,
    );
    // Each quarter turn maps (sin, cos) to (cos, −sin).
    let q = quarter as i32 & 3;
    let (s, c) = if q & 1 == 1 { (c, -s) } else { (s, c) };
    if q & 2 == 2 { (-s, -c) } else { (s, c) }
}

#[cfg(test)]
mod trig_tests {
    use super::*;

    #[test]
    fn sin_cos_turn_matches_libm() {
        let mut worst = 0f64;
        for i in 0..=100_000u32 {
            let u = (i as f32 / 100_000.0).min(1.0 - f32::EPSILON / 2.0);
            let (s, c) = sin_cos_turn(u);
            let phi = std::f64::consts::TAU * u as f64;
            worst = worst
                .max((s as f64 - phi.sin()).abs())
                .max((c as f64 - phi.cos()).abs());
        }
        assert!(worst < 2e-7, "largest error {worst}");
    }
}
