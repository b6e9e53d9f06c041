//! A metal: a rough conductor (Cook–Torrance microfacet reflection, f = F D G / (4 cos θo cos θi)
//! with F the Fresnel reflectance of the complex IOR η + iκ at the facet), or a smooth one when
//! α is below `SMOOTH_ALPHA` (a mirror whose colour is F(θ)). Two-sided.
//!
//! Sampling picks a visible facet normal and reflects about it; the weight f cos θi / pdf is
//! F·G1(wi, m).

use glam::{Vec2, Vec3A};

use super::frame::{reflect, reflect_z, same_hemisphere};
use super::microfacet::Microfacet;
use super::{BsdfSample, fresnel};

/// Both directions mirrored into the upper hemisphere when the viewer is below (two-sided).
#[inline]
fn to_upper(wo: Vec3A, wi: Vec3A) -> (Vec3A, Vec3A) {
    if wo.z < 0.0 { (-wo, -wi) } else { (wo, wi) }
}

#[inline]
pub fn eval(eta: Vec3A, k: Vec3A, mf: &Microfacet, wo: Vec3A, wi: Vec3A) -> Vec3A {
    if !same_hemisphere(wo, wi) {
        return Vec3A::ZERO;
    }
    let (wo, wi) = to_upper(wo, wi);
    let Some(wm) = (wo + wi).try_normalize() else {
        return Vec3A::ZERO;
    };
    let f = fresnel::conductor(wo.dot(wm), eta, k);
    f * (mf.d(wm) * mf.g(wo, wi, wm) / (4.0 * wo.z * wi.z))
}

#[inline]
pub fn pdf(mf: &Microfacet, wo: Vec3A, wi: Vec3A) -> f32 {
    if !same_hemisphere(wo, wi) {
        return 0.0;
    }
    let (wo, wi) = to_upper(wo, wi);
    let Some(wm) = (wo + wi).try_normalize() else {
        return 0.0;
    };
    // Jacobian of the reflection map: dωi = 4 |wo·m| dωm.
    mf.visible_pdf(wo, wm) / (4.0 * wo.dot(wm))
}

#[inline]
pub fn sample(eta: Vec3A, k: Vec3A, mf: &Microfacet, wo: Vec3A, u: Vec2) -> Option<BsdfSample> {
    if wo.z == 0.0 {
        return None;
    }
    let sign = wo.z.signum();
    let wo_up = wo * sign;
    let wm = mf.sample_visible(wo_up, u);
    let dot_o = wo_up.dot(wm);
    let pdf_m = mf.visible_pdf(wo_up, wm);
    if dot_o <= 0.0 || pdf_m == 0.0 {
        return None;
    }
    let wi_up = reflect(wo_up, wm);
    if wi_up.z <= 0.0 {
        return None;
    }
    Some(BsdfSample {
        wi: wi_up * sign,
        weight: fresnel::conductor(dot_o, eta, k) * mf.g1(wi_up, wm),
        pdf: pdf_m / (4.0 * dot_o),
        specular: false,
        eta: 1.0,
    })
}

/// The smooth limit: a mirror tinted by the conductor's Fresnel reflectance at θo.
#[inline]
pub fn sample_smooth(eta: Vec3A, k: Vec3A, wo: Vec3A) -> Option<BsdfSample> {
    if wo.z == 0.0 {
        return None;
    }
    Some(BsdfSample {
        wi: reflect_z(wo),
        weight: fresnel::conductor(wo.z, eta, k),
        pdf: 1.0,
        specular: true,
        eta: 1.0,
    })
}
