//! A rough dielectric interface (frosted glass, the ice surface): Walter, Marschner, Li and
//! Torrance 2007, "Microfacet Models for Refraction through Rough Surfaces".
//!
//! Each microfacet is a smooth dielectric interface. For a pair (wo, wi) only one facet normal
//! can connect them: for reflection the half vector wo + wi, for refraction the generalised
//! half vector ∝ η_o wo + η_i wi (Snell's law on the facet). The BSDF is
//!   f_r = F D G / (4 |cos θo cos θi|),
//!   f_t = |wi·m| |wo·m| (1 − F) D G / (|cos θo cos θi| (wi·m + wo·m/η')²) / η'²,
//! with η' = η_i/η_o the IOR on the wi side over the IOR on the wo side, the last 1/η'² being
//! the radiance scaling of refraction (camera paths carry radiance). The denominator of f_t
//! comes from the Jacobian dm/dwi = |wi·m| / (wi·m + wo·m/η')² of the refraction map.
//!
//! Sampling: a visible facet normal m from D_wo, then reflection with probability F(wo·m) or
//! refraction with 1 − F, so the solid-angle pdf is D_wo(m)·F/(4|wo·m|) or
//! D_wo(m)·(1 − F)·dm/dwi, and the weight f|cos θi|/pdf simplifies to G1(wi, m) (over η'² for
//! refraction). The tint colours transmitted light only.

use glam::{Vec2, Vec3A};

use super::frame::{reflect, refract, same_hemisphere};
use super::microfacet::Microfacet;
use super::{BsdfSample, fresnel};

/// The facet normal (upper hemisphere) joining wo and wi, and η' (1 for reflection), or `None`
/// when no facet can: grazing directions, or a back-facing facet (one that would have to be
/// seen from behind by wo or wi).
#[inline]
fn half_vector(eta: f32, wo: Vec3A, wi: Vec3A) -> Option<(Vec3A, f32)> {
    let (cos_o, cos_i) = (wo.z, wi.z);
    if cos_o == 0.0 || cos_i == 0.0 {
        return None;
    }
    let etap = if cos_o * cos_i > 0.0 {
        1.0
    } else if cos_o > 0.0 {
        eta
    } else {
        1.0 / eta
    };
    let wm = (wi * etap + wo).try_normalize()?;
    let wm = if wm.z < 0.0 { -wm } else { wm };
    if wm.dot(wi) * cos_i <= 0.0 || wm.dot(wo) * cos_o <= 0.0 {
        return None;
    }
    Some((wm, etap))
}

/// wo seen from the upper hemisphere: the visible-normal distribution is defined for views
/// from above, and a view from below sees the mirrored (negated) configuration.
#[inline]
fn upper(w: Vec3A) -> Vec3A {
    if w.z < 0.0 { -w } else { w }
}

#[inline]
pub fn eval(tint: Vec3A, eta: f32, mf: &Microfacet, wo: Vec3A, wi: Vec3A) -> Vec3A {
    let Some((wm, etap)) = half_vector(eta, wo, wi) else {
        return Vec3A::ZERO;
    };
    let (dot_o, dot_i) = (wo.dot(wm), wi.dot(wm));
    let f = fresnel::dielectric(dot_o, eta);
    let dg = mf.d(wm) * mf.g(wo, wi, wm);
    let cos_io = (wo.z * wi.z).abs();
    if same_hemisphere(wo, wi) {
        Vec3A::splat(dg * f / (4.0 * cos_io))
    } else {
        let denom = dot_i + dot_o / etap;
        let ft = dg * (1.0 - f) * (dot_i * dot_o).abs() / (cos_io * denom * denom);
        tint * (ft / (etap * etap))
    }
}

#[inline]
pub fn pdf(eta: f32, mf: &Microfacet, wo: Vec3A, wi: Vec3A) -> f32 {
    let Some((wm, etap)) = half_vector(eta, wo, wi) else {
        return 0.0;
    };
    let (dot_o, dot_i) = (wo.dot(wm), wi.dot(wm));
    let r = fresnel::dielectric(dot_o, eta);
    let pdf_m = mf.visible_pdf(upper(wo), wm);
    if same_hemisphere(wo, wi) {
        pdf_m * r / (4.0 * dot_o.abs())
    } else {
        let denom = dot_i + dot_o / etap;
        pdf_m * (1.0 - r) * dot_i.abs() / (denom * denom)
    }
}

#[inline]
pub fn sample(tint: Vec3A, eta: f32, mf: &Microfacet, wo: Vec3A, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
    if wo.z == 0.0 {
        return None;
    }
    let wo_up = upper(wo);
    let wm = mf.sample_visible(wo_up, u);
    let dot_o = wo.dot(wm);
    let pdf_m = mf.visible_pdf(wo_up, wm);
    if dot_o == 0.0 || pdf_m == 0.0 {
        return None;
    }
    let r = fresnel::dielectric(dot_o, eta);
    if u_lobe < r {
        let wi = reflect(wo, wm);
        if !same_hemisphere(wo, wi) {
            return None;
        }
        return Some(BsdfSample {
            wi,
            weight: Vec3A::splat(mf.g1(wi, wm)),
            pdf: pdf_m * r / (4.0 * dot_o.abs()),
            specular: false,
            eta: 1.0,
        });
    }
    let (wi, etap) = refract(wo, wm, eta)?;
    if wi.z * wo.z >= 0.0 {
        return None;
    }
    let dot_i = wi.dot(wm);
    let denom = dot_i + dot_o / etap;
    Some(BsdfSample {
        wi,
        weight: tint * (mf.g1(wi, wm) / (etap * etap)),
        pdf: pdf_m * (1.0 - r) * dot_i.abs() / (denom * denom),
        specular: false,
        eta: etap,
    })
}
