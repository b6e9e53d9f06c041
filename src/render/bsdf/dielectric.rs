//! A smooth dielectric interface (glass, ice, water): specular reflection with probability F
//! and specular refraction with probability 1 − F, F the Fresnel reflectance.
//!
//! Choosing the lobe with probability equal to its share of the energy makes the Fresnel
//! factor cancel in the weight. Refracted radiance is scaled by 1/η'², η' = η_t/η_i the
//! relative IOR the ray sees: radiance is concentrated (η'>1, entering) or spread out
//! (leaving) by the change of solid angle across the interface (Veach 1997, §5.2). The tint
//! colours transmitted light only, like Mitsuba's `specular_transmittance`.

use glam::Vec3A;

use super::frame::{reflect_z, refract};
use super::{BsdfSample, fresnel};

#[inline]
pub fn sample(tint: Vec3A, eta: f32, wo: Vec3A, u_lobe: f32) -> Option<BsdfSample> {
    if wo.z == 0.0 {
        return None;
    }
    let r = fresnel::dielectric(wo.z, eta);
    if u_lobe < r {
        return Some(BsdfSample {
            wi: reflect_z(wo),
            weight: Vec3A::ONE,
            pdf: r,
            specular: true,
            eta: 1.0,
        });
    }
    let (wi, etap) = refract(wo, Vec3A::Z, eta)?;
    Some(BsdfSample {
        wi,
        weight: tint / (etap * etap),
        pdf: 1.0 - r,
        specular: true,
        eta: etap,
    })
}
