//! Isotropic microfacet distributions (Beckmann and GGX/Trowbridge–Reitz): a rough surface is
//! modelled as a field of tiny mirror facets whose normals m are distributed with density D(m)
//! (normalised so that ∫ D(m) cos θm dm = 1: the facets project onto a unit of macro area).
//!
//! - Masking-shadowing: Smith's model, G1(w, m) = 1/(1 + Λ(w)), the fraction of facets with
//!   normal m seen from w, and G = G1(wo)·G1(wi) (separable form, as in Walter et al. 2007
//!   and Mitsuba 3).
//! - Sampling: the distribution of *visible* normals, D_w(m) = G1(w, m) max(0, w·m) D(m) / cos θw
//!   (Heitz & d'Eon 2014), which only produces facets the viewer can see, so no sample is wasted
//!   and the weights stay close to 1. GGX uses Heitz 2018 (a hemisphere cap sampled in the
//!   stretched configuration); Beckmann inverts the CDF of its visible slopes (Jakob 2014).
//!
//! α is the RMS slope of the facets (Beckmann: tan²θm ~ α²·Exp(1), so θm = atan(α √(−ln(1−u)))
//! when sampling D·cos, the seed paper's meaning). Both distributions are stretch-invariant: a
//! roughness α is the α = 1 distribution with slopes scaled by α, which is how sampling works.

use std::f32::consts::FRAC_1_PI;

use glam::{Vec2, Vec3A};

use super::erf::{erfc_scaled, erfinv};
use super::frame::{cos_theta, sin_cos_turn, sin2_theta, tan2_theta};
use crate::scene::Distribution;

/// Below this α a surface is treated as perfectly smooth (delta lobes): the distribution would
/// be too peaked for f32 and for sampling to find light sources anyway.
pub const SMOOTH_ALPHA: f32 = 1e-3;

/// 1/√π.
const FRAC_1_SQRT_PI: f32 = 0.564_189_6;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Microfacet {
    alpha: f32,
    distribution: Distribution,
}

impl Microfacet {
    pub fn new(alpha: f32, distribution: Distribution) -> Microfacet {
        Microfacet {
            alpha: alpha.max(SMOOTH_ALPHA),
            distribution,
        }
    }

    /// Density of facet normals m (m in the upper hemisphere), per unit solid angle and unit
    /// macro area.
    #[inline]
    pub fn d(&self, m: Vec3A) -> f32 {
        let cos2 = m.z * m.z;
        if m.z <= 0.0 {
            return 0.0;
        }
        let a2 = self.alpha * self.alpha;
        match self.distribution {
            // exp(−tan²θ/α²) / (π α² cos⁴θ): Gaussian slopes.
            Distribution::Beckmann => {
                let cos4 = cos2 * cos2;
                if cos4 < 1e-30 {
                    return 0.0;
                }
                (-tan2_theta(m) / a2).exp() * FRAC_1_PI / (a2 * cos4)
            }
            // 1 / (π α² (sin²θ/α² + cos²θ)²): the slope distribution of an ellipsoid, with a
            // long (polynomial) tail. Written without tan θ so it is finite everywhere.
            Distribution::Ggx => {
                let t = sin2_theta(m) / a2 + cos2;
                FRAC_1_PI / (a2 * t * t)
            }
        }
    }

    /// Smith's Λ(w): G1 = 1/(1 + Λ), the ratio of the shadowed to the visible projected area of
    /// the microsurface seen from w. Depends only on θw for isotropic distributions.
    #[inline]
    fn lambda(&self, w: Vec3A) -> f32 {
        let sin2 = sin2_theta(w);
        if sin2 == 0.0 {
            return 0.0;
        }
        match self.distribution {
            Distribution::Beckmann => {
                // a = cot θ / α; Λ = (e^(−a²)/(a√π) − erfc(a)) / 2, below 1e-9 for a > 4.
                let a = w.z.abs() / (self.alpha * sin2.sqrt());
                if a > 4.0 {
                    return 0.0;
                }
                0.5 * (-a * a).exp() * (FRAC_1_SQRT_PI / a - erfc_scaled(a))
            }
            Distribution::Ggx => {
                let a2_tan2 = self.alpha * self.alpha * tan2_theta(w);
                0.5 * ((1.0 + a2_tan2).sqrt() - 1.0)
            }
        }
    }

    /// Masking: the fraction of facets with normal m that are visible from w. Zero when the
    /// facet faces away from w relative to the macro surface (a back-facing facet).
    #[inline]
    pub fn g1(&self, w: Vec3A, m: Vec3A) -> f32 {
        if w.dot(m) * cos_theta(w) <= 0.0 {
            return 0.0;
        }
        1.0 / (1.0 + self.lambda(w))
    }

    /// Masking-shadowing of a path wo → m → wi (separable Smith form).
    #[inline]
    pub fn g(&self, wo: Vec3A, wi: Vec3A, m: Vec3A) -> f32 {
        self.g1(wo, m) * self.g1(wi, m)
    }

    /// Density D_w(m) of the visible normals seen from w (w.z > 0), the density of
    /// `sample_visible`.
    #[inline]
    pub fn visible_pdf(&self, w: Vec3A, m: Vec3A) -> f32 {
        if w.z <= 0.0 {
            return 0.0;
        }
        self.g1(w, m) * w.dot(m).max(0.0) * self.d(m) / w.z
    }

    /// Samples a visible facet normal seen from w (w.z > 0) with density `visible_pdf(w, ·)`.
    #[inline]
    pub fn sample_visible(&self, w: Vec3A, u: Vec2) -> Vec3A {
        // Stretch the view to the α = 1 configuration.
        let a = self.alpha;
        let ws = Vec3A::new(a * w.x, a * w.y, w.z).normalize();
        match self.distribution {
            Distribution::Ggx => sample_ggx_visible_unit(ws, a, u),
            Distribution::Beckmann => sample_beckmann_visible_unit(ws, a, u),
        }
    }
}

/// Heitz 2018, "Sampling the GGX Distribution of Visible Normals": for α = 1 GGX is a
/// hemisphere, and its visible normals seen from `ws` are the points of the disk it projects
/// onto perpendicular to `ws` (uniform in projected area), lifted back onto the hemisphere.
/// The half of the disk that the hemisphere's horizon hides is squeezed into the other half.
#[inline]
fn sample_ggx_visible_unit(ws: Vec3A, alpha: f32, u: Vec2) -> Vec3A {
    // An orthonormal basis (t1, t2, ws), t1 horizontal.
    let len2 = ws.x * ws.x + ws.y * ws.y;
    let t1 = if len2 > 0.0 {
        Vec3A::new(-ws.y, ws.x, 0.0) / len2.sqrt()
    } else {
        Vec3A::X
    };
    let t2 = ws.cross(t1);
    // Uniform point on the unit disk (polar mapping).
    let r = u.x.sqrt();
    let (sin_phi, cos_phi) = sin_cos_turn(u.y);
    let p1 = r * cos_phi;
    let mut p2 = r * sin_phi;
    // Warp the lower half of the disk into the visible part of the projected hemisphere.
    let s = 0.5 * (1.0 + ws.z);
    p2 = (1.0 - s) * (1.0 - p1 * p1).max(0.0).sqrt() + s * p2;
    // Lift onto the hemisphere and unstretch (normals transform with the inverse stretch).
    let n = p1 * t1 + p2 * t2 + (1.0 - p1 * p1 - p2 * p2).max(0.0).sqrt() * ws;
    Vec3A::new(alpha * n.x, alpha * n.y, n.z.max(0.0)).normalize_or(Vec3A::Z)
}

/// Visible-normal sampling of Beckmann (Jakob 2014, "An Improved Visible Normal Sampling
/// Routine for the Beckmann Distribution"; Heitz & d'Eon 2014). For α = 1 the facet slopes
/// (x̃, ỹ) (m ∝ (−x̃, −ỹ, 1)) are independent unit Gaussians, e^(−x̃²−ỹ²)/π. Seen from a direction
/// at angle θ in the xz-plane, each facet's visible projected area is ∝ (1 − x̃ tan θ)⁺, so
/// ỹ stays Gaussian and x̃ has the marginal ∝ (1 − x̃ tan θ) e^(−x̃²) on x̃ < cot θ, whose CDF is
///   C(x̃) ∝ 1 + erf(x̃) + tan θ e^(−x̃²)/√π.
/// That CDF is inverted by Newton's method with bisection safeguards in the variable b = erf(x̃),
/// where it is smooth (dC/db ∝ 1 − x̃ tan θ). The slopes are then rotated to the azimuth of the
/// view and scaled by α.
#[inline]
fn sample_beckmann_visible_unit(ws: Vec3A, alpha: f32, u: Vec2) -> Vec3A {
    let sin_t = (ws.x * ws.x + ws.y * ws.y).sqrt();
    let cos_t = ws.z;
    let tan_t = sin_t / cos_t;
    let cot_t = cos_t / sin_t; // +∞ at normal incidence: erf → 1, e^(−cot²) → 0.
    let k = tan_t * FRAC_1_SQRT_PI;
    let e = (-cot_t * cot_t).exp();
    let (mut lo, mut hi) = (-1.0f32, 1.0 - erfc_scaled(cot_t) * e); // hi = erf(cot θ)
    let norm = 1.0 / (1.0 + hi + k * e);
    let target = u.x;
    // Exact at normal incidence (then C is linear in b).
    let mut b = -1.0 + (1.0 + hi) * target;
    let mut x = 0.0;
    for _ in 0..24 {
        if !(b >= lo && b <= hi) {
            b = 0.5 * (lo + hi);
        }
        x = erfinv(b);
        let value = norm * (1.0 + b + k * (-x * x).exp()) - target;
        if value.abs() < 1e-6 {
            break;
        }
        if value > 0.0 {
            hi = b;
        } else {
            lo = b;
        }
        b -= value / (norm * (1.0 - x * tan_t));
    }
    let slope_x = x;
    let slope_y = erfinv(2.0 * u.y - 1.0);
    // Rotate from the view's azimuth frame into the local frame, then unstretch.
    let (cos_phi, sin_phi) = if sin_t > 0.0 {
        (ws.x / sin_t, ws.y / sin_t)
    } else {
        (1.0, 0.0)
    };
    let sx = alpha * (cos_phi * slope_x - sin_phi * slope_y);
    let sy = alpha * (sin_phi * slope_x + cos_phi * slope_y);
    Vec3A::new(-sx, -sy, 1.0).normalize()
}
