//! Tests of the BSDFs against their own definitions (chi-square tests of the samplers, energy,
//! reciprocity, limits, robustness) and against Mitsuba 3 (`mitsuba.rs`).

mod chi2;
mod microfacet;
mod mitsuba;
mod properties;
mod stats;

use glam::Vec3A;

use super::Bsdf;
use crate::scene::Distribution;

/// The unit vector at polar angle θ (from +Z) and azimuth φ, in degrees.
pub fn dir_deg(theta_deg: f32, phi_deg: f32) -> Vec3A {
    let (t, p) = (theta_deg.to_radians(), phi_deg.to_radians());
    Vec3A::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos())
}

/// The unit vector at polar angle θ and azimuth φ, in radians (f64, for quadrature).
pub fn sph(theta: f64, phi: f64) -> Vec3A {
    Vec3A::new(
        (theta.sin() * phi.cos()) as f32,
        (theta.sin() * phi.sin()) as f32,
        theta.cos() as f32,
    )
}

pub fn rough_glass(eta: f32, alpha: f32, distribution: Distribution) -> Bsdf {
    Bsdf::RoughDielectric {
        tint: Vec3A::ONE,
        eta,
        alpha,
        distribution,
    }
}

/// Gold at about 650/550/450 nm.
pub fn gold(alpha: f32, distribution: Distribution) -> Bsdf {
    Bsdf::Conductor {
        eta: Vec3A::new(0.143, 0.374, 1.442),
        k: Vec3A::new(3.983, 2.385, 1.603),
        alpha,
        distribution,
    }
}

pub const ICE: f32 = 1.31;
