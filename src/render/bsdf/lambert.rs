//! Ideal diffuse reflection: f = ρ/π on the side the viewer is on, sampled ∝ cos θ.
//!
//! Two-sided (a mesh seen from its back reflects the same way), as Mitsuba's `twosided`
//! `diffuse` does.

use std::f32::consts::FRAC_1_PI;

use glam::{Vec2, Vec3A};

use super::BsdfSample;
use super::frame::{same_hemisphere, sin_cos_turn};

#[inline]
pub fn eval(reflectance: Vec3A, wo: Vec3A, wi: Vec3A) -> Vec3A {
    if same_hemisphere(wo, wi) {
        reflectance * FRAC_1_PI
    } else {
        Vec3A::ZERO
    }
}

#[inline]
pub fn pdf(wo: Vec3A, wi: Vec3A) -> f32 {
    if same_hemisphere(wo, wi) {
        wi.z.abs() * FRAC_1_PI
    } else {
        0.0
    }
}

/// Cosine-weighted hemisphere (Malley's method: uniform on the unit disk, projected up).
/// The weight f·cos/pdf is exactly ρ.
#[inline]
pub fn sample(reflectance: Vec3A, wo: Vec3A, u: Vec2) -> Option<BsdfSample> {
    if wo.z == 0.0 {
        return None;
    }
    let r = u.x.sqrt();
    let (sin_phi, cos_phi) = sin_cos_turn(u.y);
    let z = (1.0 - u.x).max(0.0).sqrt();
    if z == 0.0 {
        return None;
    }
    let wi = Vec3A::new(r * cos_phi, r * sin_phi, z.copysign(wo.z));
    Some(BsdfSample {
        wi,
        weight: reflectance,
        pdf: z * FRAC_1_PI,
        specular: false,
        eta: 1.0,
    })
}
