//! Light sources and their sampling for next-event estimation.
//!
//! Units follow `scene::types`: a one-sided area light of power P and area A has radiance
//! L = P/(πA)·colour (its power is π·A·L); a point light has intensity I = P/(4π)·colour; a spot
//! light is a point light masked by its cone (Blender's convention: the cone does not concentrate
//! power); a sun gives irradiance E = P·colour on a surface facing it. Emissive triangles (Emitter
//! materials) are area lights with the material's radiance, emitting on their front side.
//! A light is chosen in proportion to its power, then a point on it uniformly by area.

use glam::{Vec2, Vec3A};

use crate::render::ray::gamma;

/// An area light's emitting shape: a rectangle or an ellipse with half axes `ex`, `ey` (world),
/// facing `normal`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AreaEmitter {
    pub center: Vec3A,
    pub ex: Vec3A,
    pub ey: Vec3A,
    pub normal: Vec3A,
    pub ellipse: bool,
    pub radiance: Vec3A,
}

impl AreaEmitter {
    pub fn area(&self) -> f32 {
        let full = 4.0 * self.ex.length() * self.ey.length();
        if self.ellipse {
            full * std::f32::consts::FRAC_PI_4
        } else {
            full
        }
    }

    pub fn bounds(&self) -> (Vec3A, Vec3A) {
        let e = self.ex.abs() + self.ey.abs();
        let slack = gamma(4) * (self.center.abs() + e);
        (self.center - e - slack, self.center + e + slack)
    }

    pub fn intersect_t(&self, origin: Vec3A, dir: Vec3A, t_max: f32) -> Option<f32> {
        let denom = dir.dot(self.normal);
        if denom == 0.0 {
            return None;
        }
        let t = (self.center - origin).dot(self.normal) / denom;
        if !(t > 0.0 && t < t_max) {
            return None;
        }
        let d = origin + t * dir - self.center;
        let u = d.dot(self.ex) / self.ex.length_squared();
        let v = d.dot(self.ey) / self.ey.length_squared();
        let inside = if self.ellipse {
            u * u + v * v <= 1.0
        } else {
            u.abs() <= 1.0 && v.abs() <= 1.0
        };
        inside.then_some(t)
    }

    /// The hit point projected onto the light's plane, and a bound on its error.
    pub fn hit_at(&self, origin: Vec3A, dir: Vec3A, t: f32) -> (Vec3A, Vec3A) {
        let p = origin + t * dir;
        let p = p - self.normal * (p - self.center).dot(self.normal);
        (p, gamma(8) * (p.abs() + self.center.abs() + origin.abs()))
    }

    /// A point uniformly distributed over the shape.
    pub(crate) fn sample_point(&self, u: Vec2) -> Vec3A {
        let (a, b) = if self.ellipse {
            concentric_disk(u)
        } else {
            (2.0 * u.x - 1.0, 2.0 * u.y - 1.0)
        };
        self.center + a * self.ex + b * self.ey
    }
}

/// Shirley & Chiu's concentric map of the unit square onto the unit disk (area preserving).
fn concentric_disk(u: Vec2) -> (f32, f32) {
    let (x, y) = (2.0 * u.x - 1.0, 2.0 * u.y - 1.0);
    if x == 0.0 && y == 0.0 {
        return (0.0, 0.0);
    }
    let (r, theta) = if x.abs() > y.abs() {
        (x, std::f32::consts::FRAC_PI_4 * (y / x))
    } else {
        (
            y,
            std::f32::consts::FRAC_PI_2 - std::f32::consts::FRAC_PI_4 * (x / y),
        )
    };
    (r * theta.cos(), r * theta.sin())
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Light {
    Area(AreaEmitter),
    /// An emissive mesh triangle in world space; emits on the side of (p1−p0)×(p2−p0).
    Triangle {
        p: [Vec3A; 3],
        radiance: Vec3A,
    },
    Point {
        position: Vec3A,
        intensity: Vec3A,
    },
    /// `cos_outer`: cosine of the half cone angle; `cos_inner`: where the blend reaches full power.
    Spot {
        position: Vec3A,
        axis: Vec3A,
        intensity: Vec3A,
        cos_outer: f32,
        cos_inner: f32,
    },
    /// `to_light`: unit direction towards the sun; `irradiance` on a surface facing it.
    Sun {
        to_light: Vec3A,
        irradiance: Vec3A,
    },
}

/// A sampled light point as seen from a shading point.
#[derive(Debug, Clone, Copy)]
pub struct LightSample {
    /// Unit direction from the shading point to the light.
    pub wi: Vec3A,
    /// The shadow ray's end point (far away for the sun).
    pub target: Vec3A,
    /// Incident radiance divided by the solid-angle pdf of the point (delta lights: Li directly).
    pub weight: Vec3A,
    /// Solid-angle pdf of `wi` including the light choice (for MIS); 0 for delta lights.
    pub pdf: f32,
}

pub(crate) fn luminance(c: Vec3A) -> f32 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

/// Blender's spot cone: full inside, smoothstep over the blend region, zero outside.
fn spot_falloff(cos: f32, cos_outer: f32, cos_inner: f32) -> f32 {
    if cos <= cos_outer {
        return 0.0;
    }
    if cos >= cos_inner {
        return 1.0;
    }
    let x = (cos - cos_outer) / (cos_inner - cos_outer);
    x * x * (3.0 - 2.0 * x)
}

impl Light {
    /// Emitted power (luminance-weighted), used to choose among lights.
    fn power(&self, scene_radius: f32) -> f32 {
        use std::f32::consts::PI;
        match *self {
            Light::Area(a) => PI * self.area() * luminance(a.radiance),
            Light::Triangle { radiance, .. } => PI * self.area() * luminance(radiance),
            Light::Point { intensity, .. } | Light::Spot { intensity, .. } => 4.0 * PI * luminance(intensity),
            Light::Sun { irradiance, .. } => PI * scene_radius * scene_radius * luminance(irradiance),
        }
    }

    /// The emitting area of an area light or emissive triangle (0 for the others).
    pub(crate) fn area(&self) -> f32 {
        match *self {
            Light::Area(a) => a.area(),
            Light::Triangle { p, .. } => 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).length(),
            _ => 0.0,
        }
    }

    /// Samples incident light at `p` from this light (without the choice probability); `area`
    /// is `self.area()`, computed once per light. An area light, the usual light of a scene, is
    /// sampled in place; the other kinds out of line, so the caller's code stays small.
    #[inline(always)]
    fn sample(&self, p: Vec3A, u: Vec2, scene_radius: f32, area: f32) -> Option<(LightSample, bool)> {
        match self {
            Light::Area(a) => area_sample(p, a.sample_point(u), a.normal, area, a.radiance),
            _ => self.sample_other(p, u, scene_radius, area),
        }
    }

    /// `sample` for the lights other than `Area`.
    #[inline(never)]
    fn sample_other(&self, p: Vec3A, u: Vec2, scene_radius: f32, area: f32) -> Option<(LightSample, bool)> {
        match *self {
            Light::Area(a) => area_sample(p, a.sample_point(u), a.normal, area, a.radiance),
            Light::Triangle { p: v, radiance } => {
                let (q, n) = triangle_point(v, u);
                area_sample(p, q, n, area, radiance)
            }
            Light::Point { position, intensity } => {
                let d = position - p;
                let dist2 = d.length_squared();
                let wi = d / dist2.sqrt();
                Some((
                    LightSample {
                        wi,
                        target: position,
                        weight: intensity / dist2,
                        pdf: 0.0,
                    },
                    true,
                ))
            }
            Light::Spot {
                position,
                axis,
                intensity,
                cos_outer,
                cos_inner,
            } => {
                let d = position - p;
                let dist2 = d.length_squared();
                let wi = d / dist2.sqrt();
                let mask = spot_falloff((-wi).dot(axis), cos_outer, cos_inner);
                (mask > 0.0).then(|| {
                    (
                        LightSample {
                            wi,
                            target: position,
                            weight: intensity * mask / dist2,
                            pdf: 0.0,
                        },
                        true,
                    )
                })
            }
            Light::Sun { to_light, irradiance } => Some((
                LightSample {
                    wi: to_light,
                    target: p + to_light * (4.0 * scene_radius),
                    weight: irradiance,
                    pdf: 0.0,
                },
                true,
            )),
        }
    }
}

/// The sample of point `q` (front normal `n`) on an emitter of area `area` and radiance
/// `radiance`, chosen uniformly by area, seen from `p`: the area density 1/A becomes the
/// solid-angle density dist²/(cos θ_light · A).
#[inline(always)]
fn area_sample(p: Vec3A, q: Vec3A, n: Vec3A, area: f32, radiance: Vec3A) -> Option<(LightSample, bool)> {
    let d = q - p;
    let dist2 = d.length_squared();
    let wi = d / dist2.sqrt();
    let cos_light = -wi.dot(n);
    if cos_light <= 0.0 || dist2 == 0.0 {
        return None;
    }
    let pdf = dist2 / (cos_light * area);
    Some((
        LightSample {
            wi,
            target: q,
            weight: radiance / pdf,
            pdf,
        },
        false,
    ))
}

/// The discrete distribution proportional to `weights` (all zero if they sum to zero): its
/// probabilities and their running sums.
pub(crate) fn distribution(weights: &[f32]) -> (Vec<f32>, Vec<f32>) {
    let total: f32 = weights.iter().sum();
    let pmf: Vec<f32> = weights
        .iter()
        .map(|w| if total > 0.0 { w / total } else { 0.0 })
        .collect();
    let mut acc = 0.0;
    let cdf = pmf
        .iter()
        .map(|p| {
            acc += p;
            acc
        })
        .collect();
    (pmf, cdf)
}

/// A point uniformly distributed over triangle `v`, and the triangle's front normal.
pub(crate) fn triangle_point(v: [Vec3A; 3], u: Vec2) -> (Vec3A, Vec3A) {
    let su = u.x.sqrt();
    let (b0, b1) = (1.0 - su, u.y * su);
    let q = b0 * v[0] + b1 * v[1] + (1.0 - b0 - b1) * v[2];
    (q, (v[1] - v[0]).cross(v[2] - v[0]).normalize())
}

/// All lights and the discrete distribution that chooses among them.
#[derive(Debug, Clone, Default)]
pub struct Lights {
    lights: Vec<Light>,
    /// Running sums of the choice probabilities (last = 1).
    cdf: Vec<f32>,
    pmf: Vec<f32>,
    /// Each light's `Light::area`.
    area: Vec<f32>,
    scene_radius: f32,
    /// Some light has power (else nothing is sampled).
    any: bool,
    /// A single light with all the power: no choice to make.
    lone: bool,
}

impl Lights {
    /// `scene_radius` bounds the scene (the sun's shadow rays and power need it).
    pub fn new(lights: Vec<Light>, scene_radius: f32) -> Lights {
        let power: Vec<f32> = lights.iter().map(|l| l.power(scene_radius).max(0.0)).collect();
        let (pmf, cdf) = distribution(&power);
        Lights {
            area: lights.iter().map(Light::area).collect(),
            any: pmf.iter().any(|&p| p != 0.0),
            lone: pmf == [1.0],
            lights,
            cdf,
            pmf,
            scene_radius,
        }
    }

    pub fn is_empty(&self) -> bool {
        !self.any
    }

    /// Every light, in index order.
    pub fn all(&self) -> &[Light] {
        &self.lights
    }

    /// Probability that `sample` picks light `index`.
    pub fn pmf(&self, index: u32) -> f32 {
        self.pmf[index as usize]
    }

    /// Chooses a light with `u_choice` and a point on it with `u`. The returned sample's weight
    /// and pdf include the choice probability. The flag is true for delta lights (no MIS).
    #[inline]
    pub fn sample(&self, p: Vec3A, u_choice: f32, u: Vec2) -> Option<(LightSample, bool)> {
        if !self.any {
            return None;
        }
        // A lone light needs no choice: with a pmf of 1, scaling by it changes nothing.
        if self.lone {
            return self.lights[0].sample(p, u, self.scene_radius, self.area[0]);
        }
        let i = self
            .cdf
            .partition_point(|&c| c <= u_choice)
            .min(self.lights.len() - 1);
        let pmf = self.pmf[i];
        if pmf == 0.0 {
            return None;
        }
        let (mut s, delta) = self.lights[i].sample(p, u, self.scene_radius, self.area[i])?;
        s.weight /= pmf;
        s.pdf *= pmf;
        Some((s, delta))
    }

    /// Solid-angle pdf (including the choice) with which `sample` reaches the point `q` on area
    /// light `index`, whose front normal is `n`, from `p`.
    pub fn pdf(&self, index: u32, p: Vec3A, q: Vec3A, n: Vec3A) -> f32 {
        let area = self.area[index as usize];
        if area == 0.0 {
            return 0.0;
        }
        let d = q - p;
        let dist2 = d.length_squared();
        let cos = (-d.dot(n) / dist2.sqrt()).abs();
        if cos == 0.0 {
            return 0.0;
        }
        self.pmf(index) * dist2 / (cos * area)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> AreaEmitter {
        AreaEmitter {
            center: Vec3A::new(0.0, 0.0, 2.0),
            ex: Vec3A::new(0.5, 0.0, 0.0),
            ey: Vec3A::new(0.0, 0.25, 0.0),
            normal: Vec3A::new(0.0, 0.0, -1.0),
            ellipse: false,
            radiance: Vec3A::splat(3.0),
        }
    }

    #[test]
    fn area_and_hits_of_rectangle_and_ellipse() {
        let mut a = square();
        assert!((a.area() - 0.5).abs() < 1e-6);
        assert!(
            a.intersect_t(Vec3A::new(0.45, 0.2, 0.0), Vec3A::Z, 10.0)
                .is_some()
        );
        a.ellipse = true;
        assert!((a.area() - std::f32::consts::PI * 0.125).abs() < 1e-6);
        assert!(
            a.intersect_t(Vec3A::new(0.45, 0.2, 0.0), Vec3A::Z, 10.0)
                .is_none()
        );
        assert!(a.intersect_t(Vec3A::new(0.3, 0.1, 0.0), Vec3A::Z, 10.0).is_some());
    }

    #[test]
    fn sample_pdf_matches_pdf_query_and_one_light_is_always_chosen() {
        let lights = Lights::new(vec![Light::Area(square())], 10.0);
        let p = Vec3A::new(0.1, -0.2, 0.0);
        let (s, delta) = lights.sample(p, 0.7, Vec2::new(0.3, 0.8)).unwrap();
        assert!(!delta);
        let q = s.target;
        assert!((lights.pdf(0, p, q, square().normal) - s.pdf).abs() < 1e-4 * s.pdf);
        assert!((s.weight * s.pdf - Vec3A::splat(3.0)).abs().max_element() < 1e-4);
    }

    #[test]
    fn lights_are_chosen_in_proportion_to_power() {
        let a = Light::Point {
            position: Vec3A::ZERO,
            intensity: Vec3A::splat(1.0),
        };
        let b = Light::Point {
            position: Vec3A::ZERO,
            intensity: Vec3A::splat(3.0),
        };
        let lights = Lights::new(vec![a, b], 1.0);
        assert!((lights.pmf(0) - 0.25).abs() < 1e-6 && (lights.pmf(1) - 0.75).abs() < 1e-6);
    }

    #[test]
    fn spot_cone_is_full_inside_and_dark_outside() {
        assert_eq!(spot_falloff(1.0, 0.9, 0.95), 1.0);
        assert_eq!(spot_falloff(0.8, 0.9, 0.95), 0.0);
        let mid = spot_falloff(0.925, 0.9, 0.95);
        assert!((mid - 0.5).abs() < 1e-4);
    }
}
