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
