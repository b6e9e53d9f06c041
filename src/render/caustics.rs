//! Caustics by light tracing: light that leaves an area light, passes through the ice (one or
//! more glass interactions, smooth or rough) and lands on a diffuse surface the camera sees.
//!
//! The path tracer finds such a path only when a direction sampled at the diffuse surface
//! happens to run through the ice and out onto the lamp. A smooth glass chain gives next-event
//! estimation nothing to connect to, so the floor under an ice cube and the walls around it are
//! lit by the rare BSDF samples that do: the bright, noisy speckle of caustics. From the lamp's
//! side the same paths are easy (Veach 1997, ch. 10; pbrt-v4's light tracing, BDPT's t = 1):
//! leave the lamp towards the ice, follow the glass, and at the first diffuse surface connect to
//! the camera.
//!
//! The two estimators share the work by path type, not by weights (a partition of path space,
//! so no MIS is needed and both stay unbiased). Read from the camera E, with D a non-specular
//! opaque vertex, G a dielectric one and L an area emitter:
//!
//! - paths E D … D G⁺ L, whose first surface is non-specular and opaque and whose light reached
//!   its last opaque vertex, a non-specular one, through glass straight from an area emitter,
//!   belong to the light tracer: the caustic on the floor (E D G⁺ L) and the caustic seen in
//!   diffuse interreflection (E D D G⁺ L: a wall lit by the floor's caustic). The path tracer
//!   drops every contribution of them (the emitter hit after the glass, and next-event
//!   estimation at rough glass vertices towards area lights), see `integrator::Caustic`. A light
//!   path leaves the lamp, crosses the glass, and from its first opaque vertex on connects to
//!   the camera at every non-specular vertex;
//! - every other path (E D L, paths seen through the ice E G …, point, spot and sun light
//!   through rough glass, ...) stays with the path tracer.
//!
//! Only directions from the lamp towards the glass can start such a path, so emission is
//! sampled uniformly in the cone that the glass's bounding sphere subtends (exact: a direction
//! outside it meets something else first, and that path is the path tracer's). The connection
//! to the camera is checked as the camera ray would see it (a hidden lamp does not block it).
//!
//! The same light paths, traced only to their first landing after the glass (`photons`), train
//! the caustic guide (`guide`), which helps the path tracer with what is seen through the ice.
//!
//! Importance, not radiance, flows along a light path: at a refraction the radiance scaling
//! 1/η'² that the BSDF's weight holds is undone (pbrt-v4's `TransportMode::Importance`).
//!
//! Film measurement: a pixel is the mean of the radiance over its area on the image plane at
//! distance 1 (box filter, as the camera rays sample it). A point D seen through the pinhole at
//! distance d, at angle θ off the axis, covers dA_plane = cos θ_D dA_D / (d² cos³ θ), so a light
//! path that reaches D with throughput β adds β·f·cos θ_D / (d² cos³ θ) / A_pixel, divided by
//! the number of light paths.

use glam::{Vec2, Vec3A};
use rayon::prelude::*;

use super::{
    accel::Skip,
    camera::PinholeCamera,
    frame::Frame,
    guide::Photon,
    integrator::{PathTracer, spawn},
    lights::Light,
    materials::Surface,
    ray::{gamma, offset_ray_origin_cos},
    sampler::{PixelSampler, PixelStream},
};

/// Light paths per deterministic chunk: each chunk has its own sample stream and its own list of
/// splats, and the lists are added in chunk order, so the film does not depend on the threads.
const CHUNK: u32 = 1 << 14;
/// Russian roulette on a light path from this many vertices on.
const RR_VERTICES: u32 = 5;

/// A sphere that holds every dielectric surface of a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GlassBounds {
    pub center: Vec3A,
    pub radius: f32,
}

impl GlassBounds {
    /// The sphere around `spheres` (centre, radius), `None` for none.
    pub fn around(spheres: impl IntoIterator<Item = (Vec3A, f32)>) -> Option<GlassBounds> {
        let spheres: Vec<(Vec3A, f32)> = spheres.into_iter().collect();
        let (mut lo, mut hi) = (Vec3A::splat(f32::INFINITY), Vec3A::splat(f32::NEG_INFINITY));
        for &(c, r) in &spheres {
            lo = lo.min(c - Vec3A::splat(r));
            hi = hi.max(c + Vec3A::splat(r));
        }
        let center = 0.5 * (lo + hi);
        let radius = spheres
            .iter()
            .map(|&(c, r)| (c - center).length() + r)
            .fold(f32::NEG_INFINITY, f32::max);
        // A little slack for rounding: a direction that grazes the glass must stay inside.
        (radius.is_finite() && radius >= 0.0).then(|| GlassBounds {
            center,
            radius: radius * (1.0 + 1e-4) + gamma(4) * center.abs().max_element(),
        })
    }
}

/// The area emitters (area lights and emissive triangles), chosen in proportion to their power.
struct Emitters {
    lights: Vec<Light>,
    cdf: Vec<f32>,
    pmf: Vec<f32>,
    area: Vec<f32>,
}

impl Emitters {
    fn new(all: &[Light]) -> Emitters {
        let lights: Vec<Light> = all
            .iter()
            .filter(|l| matches!(l, Light::Area(_) | Light::Triangle { .. }))
            .copied()
            .collect();
        let area: Vec<f32> = lights.iter().map(Light::area).collect();
        let power: Vec<f32> = lights
            .iter()
            .zip(&area)
            .map(|(l, a)| a * super::lights::luminance(radiance(l)).max(0.0))
            .collect();
        let (pmf, cdf) = super::lights::distribution(&power);
        Emitters {
            lights,
            cdf,
            pmf,
            area,
        }
    }
}

fn radiance(l: &Light) -> Vec3A {
    match *l {
        Light::Area(a) => a.radiance,
        Light::Triangle { radiance, .. } => radiance,
        _ => Vec3A::ZERO,
    }
}

/// A point uniformly on emitter `l` and its front normal.
fn emitter_point(l: &Light, u: Vec2) -> (Vec3A, Vec3A) {
    match *l {
        Light::Area(a) => (a.sample_point(u), a.normal),
        Light::Triangle { p: v, .. } => super::lights::triangle_point(v, u),
        _ => unreachable!("only area emitters are kept"),
    }
}

/// A direction uniformly in the cone from `p` around the sphere `g`, with its solid-angle pdf;
/// the cosine-weighted hemisphere around `n` when `p` is inside the sphere.
fn towards_glass(p: Vec3A, n: Vec3A, g: GlassBounds, u: Vec2) -> (Vec3A, f32) {
    use std::f32::consts::{FRAC_1_PI, TAU};
    let to_center = g.center - p;
    let dist = to_center.length();
    if dist <= g.radius {
        let r = u.x.sqrt();
        let phi = TAU * u.y;
        let z = (1.0 - u.x).max(0.0).sqrt();
        let w = Frame::from_normal(n).to_world(Vec3A::new(r * phi.cos(), r * phi.sin(), z));
        return (w, z * FRAC_1_PI);
    }
    let sin2_max = (g.radius / dist).powi(2);
    let cos_max = (1.0 - sin2_max).sqrt();
    // 1 − cos θmax without cancellation for a small, far sphere.
    let one_minus_cos_max = sin2_max / (1.0 + cos_max);
    let one_minus_cos = u.x * one_minus_cos_max;
    let cos = 1.0 - one_minus_cos;
    let sin = (one_minus_cos * (2.0 - one_minus_cos)).max(0.0).sqrt();
    let phi = TAU * u.y;
    let w = Frame::from_normal(to_center / dist).to_world(Vec3A::new(sin * phi.cos(), sin * phi.sin(), cos));
    (w, 1.0 / (TAU * one_minus_cos_max))
}

/// What a light path leaves behind.
enum Sink<'s> {
    /// Its connections to the camera: (pixel, value).
    Camera(&'s mut Vec<(u32, Vec3A)>),
    /// Where it first lands on an opaque surface after the glass (it ends there).
    Photons(&'s mut Vec<Photon>),
}

pub struct CausticTracer<'a> {
    /// The scene's surfaces and the crack-aware ray rules are the path tracer's.
    pub tracer: &'a PathTracer<'a>,
    pub camera: &'a PinholeCamera,
    pub glass: GlassBounds,
    pub width: u32,
    pub height: u32,
}

impl CausticTracer<'_> {
    /// Traces `paths` light paths and returns the radiance they add to each pixel (row-major,
    /// top row first), to be added to the path tracer's film.
    pub fn render(
        &self,
        lights: &[Light],
        paths: u32,
        seed: u64,
        pool: Option<&rayon::ThreadPool>,
    ) -> Vec<Vec3A> {
        let (w, h) = (self.width, self.height);
        let mut film = vec![Vec3A::ZERO; (w * h) as usize];
        // A pixel's area on the image plane at distance 1, and the estimator's 1/N.
        let pixel_area = self.camera.image_plane_area() / (w * h) as f32;
        let scale = 1.0 / (pixel_area * paths as f32);
        let splats = self.run(
            lights,
            paths,
            seed ^ 0x6c69_6768_7470_6174,
            pool,
            |emitters, sampler, out| self.trace(emitters, sampler, &mut Sink::Camera(out)),
        );
        for (pixel, value) in splats {
            film[pixel as usize] += value * scale;
        }
        film
    }

    /// Traces `paths` light paths up to where each first lands on an opaque surface after the
    /// glass, and returns those landings (the caustic guide's photons), with their throughput
    /// divided by `paths`.
    pub fn photons(
        &self,
        lights: &[Light],
        paths: u32,
        seed: u64,
        pool: Option<&rayon::ThreadPool>,
    ) -> Vec<Photon> {
        let mut photons = self.run(
            lights,
            paths,
            seed ^ 0x6775_6964_696e_6721,
            pool,
            |emitters, sampler, out| self.trace(emitters, sampler, &mut Sink::Photons(out)),
        );
        let scale = 1.0 / paths.max(1) as f32;
        for ph in &mut photons {
            ph.power *= scale;
        }
        photons
    }

    /// Runs `trace` for `paths` light paths in deterministic chunks and concatenates what they
    /// push, in chunk order.
    fn run<T: Send>(
        &self,
        lights: &[Light],
        paths: u32,
        seed: u64,
        pool: Option<&rayon::ThreadPool>,
        trace: impl Fn(&Emitters, &mut PixelSampler, &mut Vec<T>) + Sync,
    ) -> Vec<T> {
        let emitters = Emitters::new(lights);
        if paths == 0 || emitters.lights.is_empty() || emitters.pmf.iter().all(|&p| p == 0.0) {
            return Vec::new();
        }
        let chunks: Vec<u32> = (0..paths.div_ceil(CHUNK)).collect();
        let run_chunk = |&chunk: &u32| {
            let stream = PixelStream::new(chunk, u32::MAX, seed);
            let first = chunk * CHUNK;
            let count = CHUNK.min(paths - first);
            let mut out = Vec::new();
            for i in 0..count {
                trace(&emitters, &mut stream.sample(i), &mut out);
            }
            out
        };
        let run = || chunks.par_iter().map(run_chunk).collect::<Vec<_>>();
        let lists = match pool {
            Some(pool) => pool.install(run),
            None => run(),
        };
        lists.into_iter().flatten().collect()
    }

    /// One light path; a connection to the camera is pushed as (pixel, β·f·G) before the
    /// estimator's scale, or the path's first landing after the glass as a photon.
    fn trace(&self, emitters: &Emitters, sampler: &mut PixelSampler, sink: &mut Sink) {
        let tracer = self.tracer;
        let u = sampler.next_4d();
        let i = emitters
            .cdf
            .partition_point(|&c| c <= u[0])
            .min(emitters.lights.len() - 1);
        let pmf = emitters.pmf[i];
        if pmf == 0.0 {
            return;
        }
        let light = &emitters.lights[i];
        let (p, n) = emitter_point(light, Vec2::new(u[1], u[2]));
        let u2 = sampler.next_4d();
        let (mut dir, pdf_dir) = towards_glass(p, n, self.glass, Vec2::new(u2[0], u2[1]));
        let cos_light = dir.dot(n);
        if cos_light <= 0.0 || pdf_dir <= 0.0 {
            return;
        }
        // Le·cos θ / (p(light) · p(point) · p(direction)), p(point) = 1/area.
        let mut beta = radiance(light) * (cos_light * emitters.area[i] / (pmf * pdf_dir));
        let beta_start = beta.max_element();
        let p_error = gamma(8) * p.abs();
        let mut origin = offset_ray_origin_cos(p, p_error, n, 1.0);
        let mut skip = Skip::NONE;
        let mut nesting = 0u32;
        let mut crossed: Option<(u32, u32)> = None;
        // Vertices after the lamp; glass vertices before the first opaque one; whether that
        // one (D) has been met.
        let (mut vertices, mut glass_vertices, mut past_d) = (0u32, 0u32, false);
        loop {
            let Some(hit) = (match crossed.take() {
                Some(left) => tracer
                    .accel
                    .intersect_near(left, origin, dir, f32::INFINITY, &skip),
                None => tracer.accel.intersect(origin, dir, f32::INFINITY, &skip),
            }) else {
                return;
            };
            let hit = if nesting > 0 {
                tracer.leave_before_enter(origin, dir, hit, &skip)
            } else {
                hit
            };
            // A path ending at this vertex has vertices + 1 vertices with the lamp's; the path
            // tracer keeps at most `max_depth`.
            vertices += 1;
            if vertices + 1 > tracer.max_depth {
                return;
            }
            let wo = -dir;
            let cos_wo = wo.dot(hit.n);
            let (bsdf, dielectric) = match *tracer.instances[hit.instance as usize].surface(hit.triangle) {
                Surface::Emitter(_) => return,
                Surface::Opaque(b) => {
                    if !past_d {
                        // The light tracer's paths leave the lamp through glass onto a
                        // non-specular surface; any other start is the path tracer's.
                        if glass_vertices == 0 || b.is_specular() {
                            return;
                        }
                        past_d = true;
                        if let Sink::Photons(photons) = sink {
                            photons.push(Photon {
                                p: hit.p,
                                n: if cos_wo < 0.0 { -hit.n } else { hit.n },
                                w: wo,
                                power: super::lights::luminance(beta),
                            });
                            return;
                        }
                    }
                    if let (Sink::Camera(splats), false) = (&mut *sink, b.is_specular()) {
                        self.connect(&hit, &b, wo, beta, splats);
                    }
                    (b, false)
                }
                Surface::Dielectric(b) => {
                    glass_vertices += u32::from(!past_d);
                    (b, true)
                }
            };
            // A dielectric's normal tells its inside from its outside; an opaque surface is
            // shaded on the side the light arrives from.
            let turned = !dielectric && cos_wo < 0.0;
            let frame = Frame::from_normal(if turned { -hit.n } else { hit.n });
            let wo_local = frame.to_local(wo);
            let u = sampler.next_4d();
            let Some(bs) = bsdf.sample(wo_local, u[0], Vec2::new(u[1], u[2])) else {
                return;
            };
            // Importance: undo the radiance scaling 1/η'² of a refraction.
            beta *= bs.weight * (bs.eta * bs.eta);
            if beta.max_element() <= 0.0 || !beta.is_finite() {
                return;
            }
            dir = frame.to_world(bs.wi);
            let cos_wi = dir.dot(hit.n);
            (origin, skip) = spawn(&hit, cos_wi, cos_wo, &skip, dielectric);
            if dielectric && cos_wi > 0.0 {
                crossed = Some((hit.instance, hit.triangle));
            }
            if dielectric && bs.wi.z * wo_local.z < 0.0 {
                nesting = if wo_local.z > 0.0 {
                    nesting + 1
                } else {
                    nesting.saturating_sub(1)
                };
            }
            if vertices >= RR_VERTICES {
                // Judged by what is left of what left the lamp (importance has no 1/η'² swings).
                let survive = (beta.max_element() / beta_start).min(0.95);
                if u[3] >= survive {
                    return;
                }
                beta /= survive;
            }
        }
    }

    /// Connects the light path's diffuse vertex `hit`, where light arrives from direction `wo`,
    /// to the camera, if the camera sees `hit` there.
    fn connect(
        &self,
        hit: &super::accel::Hit,
        bsdf: &super::bsdf::Bsdf,
        wo: Vec3A,
        beta: Vec3A,
        splats: &mut Vec<(u32, Vec3A)>,
    ) {
        let eye = self.camera.origin();
        let Some((px, py, cos_axis)) = self.camera.raster(hit.p) else {
            return;
        };
        let to_eye = eye - hit.p;
        let d2 = to_eye.length_squared();
        let d = d2.sqrt();
        let w_eye = to_eye / d;
        // An opaque surface is shaded on the side it is seen from.
        let n = if w_eye.dot(hit.n) < 0.0 { -hit.n } else { hit.n };
        let frame = Frame::from_normal(n);
        let (eye_local, light_local) = (frame.to_local(w_eye), frame.to_local(wo));
        if light_local.z <= 0.0 || eye_local.z <= 0.0 {
            return;
        }
        let f = bsdf.eval(eye_local, light_local);
        if f == Vec3A::ZERO || !self.camera_sees(hit, -w_eye, d) {
            return;
        }
        let g = eye_local.z / (d2 * cos_axis * cos_axis * cos_axis);
        splats.push((py * self.width + px, beta * f * g));
    }

    /// Whether the camera's ray towards `hit` (direction `dir` from the eye, distance `d`) meets
    /// it first, passing through the lamps hidden from the camera as camera rays do.
    fn camera_sees(&self, hit: &super::accel::Hit, dir: Vec3A, d: f32) -> bool {
        let tracer = self.tracer;
        let mut origin = self.camera.origin();
        let mut skip = Skip::NONE;
        for _ in 0..8 {
            let Some(h) = tracer.accel.intersect(origin, dir, f32::INFINITY, &skip) else {
                return false;
            };
            let lamp = matches!(
                tracer.instances[h.instance as usize].surface(h.triangle),
                Surface::Emitter(_)
            ) && h.instance >= tracer.hidden_from_camera;
            if lamp {
                (origin, skip) = spawn(&h, dir.dot(h.n), -dir.dot(h.n), &skip, false);
                continue;
            }
            let t = (h.p - self.camera.origin()).length();
            return h.instance == hit.instance && h.triangle == hit.triangle && (t - d).abs() <= 1e-3 * d;
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cone_towards_the_glass_integrates_to_one_and_stays_inside() {
        let g = GlassBounds {
            center: Vec3A::new(0.0, 0.0, 1.0),
            radius: 0.2,
        };
        let p = Vec3A::new(0.3, -0.2, 3.0);
        let n = Vec3A::new(0.0, 0.0, -1.0);
        let dist = (g.center - p).length();
        let cos_max = (1.0 - (g.radius / dist).powi(2)).sqrt();
        let (mut inside, mut pdf_ok) = (0, 0);
        for i in 0..4096 {
            let u = Vec2::new((i % 64) as f32 / 64.0 + 1e-3, (i / 64) as f32 / 64.0 + 1e-3);
            let (w, pdf) = towards_glass(p, n, g, u);
            inside += usize::from(w.dot((g.center - p) / dist) >= cos_max * (1.0 - 1e-5));
            let expected = 1.0 / (std::f32::consts::TAU * (1.0 - cos_max));
            pdf_ok += usize::from((pdf - expected).abs() <= 1e-3 * expected);
            assert!((w.length() - 1.0).abs() < 1e-5);
        }
        assert_eq!((inside, pdf_ok), (4096, 4096));
    }
}
