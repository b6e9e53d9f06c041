//! BSDFs in a local shading frame where the surface normal is +Z. CONTRACT (the integrator uses
//! exactly these signatures; the owner of this folder implements them, one model per file):
//!
//! Conventions: `wo` points towards the viewer (the way light leaves), `wi` towards the light
//! (the way the path continues), both unit vectors in the local frame. `wo.z > 0` is the outside
//! (the side the normal points to). For dielectrics `eta` = IOR inside / IOR outside. Values are
//! for radiance transport from the camera (the 1/eta² factor on transmission is included).
//!
//! The models, one per file: `lambert` (two-sided diffuse), `mirror`, `dielectric` (smooth
//! glass), `rough_dielectric` (Walter et al. 2007), `conductor` (complex-IOR Fresnel, rough or
//! smooth, two-sided); their parts: `frame` (local-frame trigonometry), `fresnel`, `microfacet`
//! (Beckmann and GGX: D, Smith G, visible-normal sampling), `erf`. Further conventions:
//! - A dielectric's `tint` colours transmitted light only; its reflection is white, as in
//!   Mitsuba's `dielectric`/`roughdielectric` (`specular_transmittance`).
//! - Microfacet models with α < `SMOOTH_ALPHA` (1e-3) are their smooth (delta) limits, and so
//!   is a rough dielectric with eta = 1 (no interface); `is_specular` reports it.
//! - For a sampled delta lobe `pdf` is the probability of the lobe that was chosen (F or 1 − F
//!   for glass, 1 for a mirror).

mod conductor;
mod dielectric;
mod erf;
mod frame;
mod fresnel;
mod lambert;
mod microfacet;
mod mirror;
mod rough_dielectric;
#[cfg(test)]
mod tests;

use glam::{Vec2, Vec3A};

use crate::scene::Distribution;
use microfacet::{Microfacet, SMOOTH_ALPHA};

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bsdf {
    Lambert {
        reflectance: Vec3A,
    },
    Mirror {
        reflectance: Vec3A,
    },
    Dielectric {
        tint: Vec3A,
        eta: f32,
    },
    RoughDielectric {
        tint: Vec3A,
        eta: f32,
        alpha: f32,
        distribution: Distribution,
    },
    Conductor {
        eta: Vec3A,
        k: Vec3A,
        alpha: f32,
        distribution: Distribution,
    },
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BsdfSample {
    /// The sampled direction (towards the light), local frame.
    pub wi: Vec3A,
    /// f(wo, wi) · |cos θi| / pdf: what the path throughput is multiplied by.
    pub weight: Vec3A,
    /// Solid-angle pdf of `wi` (for MIS); meaningless when `specular`.
    pub pdf: f32,
    /// A delta lobe was chosen (mirror, smooth glass): no light sampling or MIS on this bounce.
    pub specular: bool,
    /// η' = η_t/η_i, the IOR the sampled direction goes into over the one `wo` comes from, for a
    /// refraction; 1 for a reflection. `weight` holds the 1/η'² of radiance transport through
    /// the interface; Russian roulette undoes it (pbrt-v4's `etaScale`).
    pub eta: f32,
}

impl Bsdf {
    /// f(wo, wi), without the cosine. Zero for delta lobes.
    #[inline]
    pub fn eval(&self, wo: Vec3A, wi: Vec3A) -> Vec3A {
        match *self {
            Bsdf::Lambert { reflectance } => lambert::eval(reflectance, wo, wi),
            Bsdf::Mirror { .. } | Bsdf::Dielectric { .. } => Vec3A::ZERO,
            Bsdf::RoughDielectric {
                tint,
                eta,
                alpha,
                distribution,
            } => {
                if rough_dielectric_is_delta(alpha, eta) {
                    return Vec3A::ZERO;
                }
                let mf = Microfacet::new(alpha, distribution);
                rough_dielectric::eval(tint, eta, &mf, wo, wi)
            }
            Bsdf::Conductor {
                eta,
                k,
                alpha,
                distribution,
            } => {
                if alpha < SMOOTH_ALPHA {
                    return Vec3A::ZERO;
                }
                conductor::eval(eta, k, &Microfacet::new(alpha, distribution), wo, wi)
            }
        }
    }

    /// Solid-angle density with which `sample` produces `wi`. Zero for delta lobes.
    #[inline]
    pub fn pdf(&self, wo: Vec3A, wi: Vec3A) -> f32 {
        match *self {
            Bsdf::Lambert { .. } => lambert::pdf(wo, wi),
            Bsdf::Mirror { .. } | Bsdf::Dielectric { .. } => 0.0,
            Bsdf::RoughDielectric {
                eta,
                alpha,
                distribution,
                ..
            } => {
                if rough_dielectric_is_delta(alpha, eta) {
                    return 0.0;
                }
                rough_dielectric::pdf(eta, &Microfacet::new(alpha, distribution), wo, wi)
            }
            Bsdf::Conductor {
                alpha, distribution, ..
            } => {
                if alpha < SMOOTH_ALPHA {
                    return 0.0;
                }
                conductor::pdf(&Microfacet::new(alpha, distribution), wo, wi)
            }
        }
    }

    /// Samples `wi` with one uniform number for the lobe choice and two for the direction.
    #[inline]
    pub fn sample(&self, wo: Vec3A, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        match *self {
            Bsdf::Lambert { reflectance } => lambert::sample(reflectance, wo, u),
            Bsdf::Mirror { reflectance } => mirror::sample(reflectance, wo),
            Bsdf::Dielectric { tint, eta } => dielectric::sample(tint, eta, wo, u_lobe),
            Bsdf::RoughDielectric {
                tint,
                eta,
                alpha,
                distribution,
            } => {
                if rough_dielectric_is_delta(alpha, eta) {
                    return dielectric::sample(tint, eta, wo, u_lobe);
                }
                let mf = Microfacet::new(alpha, distribution);
                rough_dielectric::sample(tint, eta, &mf, wo, u_lobe, u)
            }
            Bsdf::Conductor {
                eta,
                k,
                alpha,
                distribution,
            } => {
                if alpha < SMOOTH_ALPHA {
                    return conductor::sample_smooth(eta, k, wo);
                }
                conductor::sample(eta, k, &Microfacet::new(alpha, distribution), wo, u)
            }
        }
    }

    /// True when every lobe is a delta (no light sampling is worth doing). Microfacet models
    /// with α below `SMOOTH_ALPHA` are treated as smooth.
    pub fn is_specular(&self) -> bool {
        match *self {
            Bsdf::Lambert { .. } => false,
            Bsdf::Mirror { .. } | Bsdf::Dielectric { .. } => true,
            Bsdf::RoughDielectric { alpha, eta, .. } => rough_dielectric_is_delta(alpha, eta),
            Bsdf::Conductor { alpha, .. } => alpha < SMOOTH_ALPHA,
        }
    }
}

/// A rough dielectric is a delta lobe when smooth, and also when both sides have the same IOR:
/// then the interface does not exist optically (no reflection, light passes straight through
/// whatever the facets), and Walter's refraction Jacobian would divide by zero.
#[inline]
fn rough_dielectric_is_delta(alpha: f32, eta: f32) -> bool {
    alpha < SMOOTH_ALPHA || (eta - 1.0).abs() < 1e-4
}
