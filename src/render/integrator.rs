//! Unidirectional path tracing with next-event estimation and multiple importance sampling
//! (Veach 1997, power heuristic), as Mitsuba 3's `path` integrator does it, so the two agree:
//!
//! - `max_depth` counts path vertices: 1 sees emitters directly, 2 adds direct lighting, ...
//! - At every non-specular vertex a light is sampled (NEE) and a BSDF direction is sampled; an
//!   emitter hit by the BSDF direction is weighted against the light-sampling pdf of that point.
//!   Delta BSDF lobes and delta lights have no competing strategy and get weight 1.
//! - Russian roulette from the fifth bounce on, surviving with min(max β, 0.95).

use glam::{Vec2, Vec3A};

use super::{
    accel::Accel,
    frame::Frame,
    lights::Lights,
    materials::{InstanceSurfaces, Surface},
    ray::{SHADOW_EPSILON, offset_ray_origin},
    sampler::PixelSampler,
};

const RR_DEPTH: u32 = 5;
const RR_MAX_SURVIVAL: f32 = 0.95;

pub struct PathTracer<'a> {
    pub accel: &'a Accel,
    pub lights: &'a Lights,
    pub instances: &'a [InstanceSurfaces],
    pub max_depth: u32,
}

/// The power heuristic with β = 2 for two strategies of one sample each.
fn power_heuristic(pdf_a: f32, pdf_b: f32) -> f32 {
    let (a, b) = (pdf_a * pdf_a, pdf_b * pdf_b);
    if a == 0.0 {
        0.0
    } else if a.is_infinite() {
        1.0
    } else {
        a / (a + b)
    }
}

impl PathTracer<'_> {
    /// Radiance arriving at `origin` from direction `dir` (unit).
    pub fn radiance(&self, mut origin: Vec3A, mut dir: Vec3A, sampler: &mut PixelSampler) -> Vec3A {
        let mut radiance = Vec3A::ZERO;
        let mut beta = Vec3A::ONE;
        // The previous vertex, for weighting emitters hit by a BSDF sample.
        let mut prev_specular = true;
        let mut prev_pdf = 0.0f32;
        let mut prev_p = origin;
        let mut depth = 0;
        if self.max_depth == 0 {
            return radiance;
        }
        while let Some(hit) = self.accel.intersect(origin, dir, f32::INFINITY) {
            let wo = -dir;
            let instance = &self.instances[hit.instance as usize];
            let bsdf = match *instance.surface(hit.triangle) {
                Surface::Emitter(le) => {
                    if wo.dot(hit.n) > 0.0 {
                        let weight = match instance.light(hit.triangle) {
                            Some(light) if !prev_specular => {
                                power_heuristic(prev_pdf, self.lights.pdf(light, prev_p, hit.p, hit.n))
                            }
                            _ => 1.0,
                        };
                        radiance += beta * le * weight;
                    }
                    break;
                }
                Surface::Opaque(b) => (b, if wo.dot(hit.n) < 0.0 { -hit.n } else { hit.n }, true),
                Surface::Dielectric(b) => (b, hit.n, false),
            };
            let (bsdf, n, opaque) = bsdf;
            if depth + 1 >= self.max_depth {
                break;
            }
            let frame = Frame::from_normal(n);
            let wo_local = frame.to_local(wo);
            // Four dimensions for the BSDF sample and roulette; four more for light sampling only
            // where it happens (the count still depends on the path alone, not on the thread).
            let u_bsdf = sampler.next_4d();

            if !bsdf.is_specular() {
                let u_light = sampler.next_4d();
                if let Some((ls, delta)) =
                    self.lights
                        .sample(hit.p, u_light[0], Vec2::new(u_light[1], u_light[2]))
                {
                    let wi_local = frame.to_local(ls.wi);
                    if !opaque || wi_local.z > 0.0 {
                        let f = bsdf.eval(wo_local, wi_local) * wi_local.z.abs();
                        if f != Vec3A::ZERO {
                            let o = offset_ray_origin(hit.p, hit.p_error, hit.n, ls.wi);
                            if !self.accel.occluded(o, ls.target - o, 1.0 - SHADOW_EPSILON) {
                                let w = if delta {
                                    1.0
                                } else {
                                    power_heuristic(ls.pdf, bsdf.pdf(wo_local, wi_local))
                                };
                                radiance += beta * f * ls.weight * w;
                            }
                        }
                    }
                }
            }

            let Some(bs) = bsdf.sample(wo_local, u_bsdf[0], Vec2::new(u_bsdf[1], u_bsdf[2])) else {
                break;
            };
            beta *= bs.weight;
            if beta.max_element() <= 0.0 || !beta.is_finite() {
                break;
            }
            dir = frame.to_world(bs.wi).normalize();
            origin = offset_ray_origin(hit.p, hit.p_error, hit.n, dir);
            prev_specular = bs.specular;
            prev_pdf = bs.pdf;
            prev_p = hit.p;
            depth += 1;
            if depth >= RR_DEPTH {
                let survive = beta.max_element().min(RR_MAX_SURVIVAL);
                if u_bsdf[3] >= survive {
                    break;
                }
                beta /= survive;
            }
        }
        radiance
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn power_heuristic_balances_and_handles_extremes() {
        assert_eq!(power_heuristic(1.0, 1.0), 0.5);
        assert!((power_heuristic(3.0, 1.0) - 0.9).abs() < 1e-6);
        assert_eq!(power_heuristic(0.0, 1.0), 0.0);
        assert_eq!(power_heuristic(f32::INFINITY, 1.0), 1.0);
    }
}
