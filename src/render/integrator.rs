//! Unidirectional path tracing with next-event estimation and multiple importance sampling
//! (Veach 1997, power heuristic), as Mitsuba 3's `path` integrator does it, so the two agree:
//!
//! - `max_depth` counts path vertices: 1 sees emitters directly, 2 adds direct lighting, ...
//! - At every non-specular vertex a light is sampled (NEE) and a BSDF direction is sampled; an
//!   emitter hit by the BSDF direction is weighted against the light-sampling pdf of that point.
//! - Area lights can be left out of camera rays, as Cycles does by default (a lamp's
//!   `visible_camera` is off): a camera ray passes through the lamp, while every later vertex
//!   (a mirror, the far side of glass) and next-event estimation still see it.
//!   Delta BSDF lobes and delta lights have no competing strategy and get weight 1.
//! - Russian roulette from the fifth bounce on, surviving with min(max(β·η²), 0.95), where η² is
//!   the product of η'² over the refractions so far (pbrt-v4's `etaScale`; Mitsuba does the same).
//!   Radiance crossing into ice is scaled by 1/η'² (the solid angle shrinks), so β alone drops by
//!   1/1.31² each time a camera path enters a piece, and rises again when it leaves: a roulette on
//!   β alone kills paths for the medium they are in, not for what they still carry. With the
//!   factor undone, a path inside the ice survives as it would outside it.
//! - With `caustics_by_light_tracing`, the paths E D … D G⁺ L (see `caustics`) are the light
//!   tracer's: this tracer adds nothing for them (`Caustic` follows where a path stands).
//! - Optionally (`clamp_indirect`, as Cycles' "clamp indirect"), the light a sample gathers after
//!   its first bounce is scaled down so that no channel exceeds the clamp. That removes fireflies
//!   (rare caustic paths through rough ice onto diffuse walls) at the price of bias: the energy
//!   above the clamp is lost. Direct light (emitters seen, and light reaching the first surface by
//!   either strategy) is never clamped. `None` adds every contribution as before, bit for bit.

use glam::{Vec2, Vec3A};

use super::{
    accel::Accel,
    accel::{Hit, Skip},
    bsdf::{Bsdf, BsdfSample},
    features::Record,
    frame::Frame,
    guide::{CausticGuide, Directions, GUIDED},
    lights::Lights,
    materials::{InstanceSurfaces, Surface},
    ray::{BEHIND, SHADOW_EPSILON, offset_behind_cos, offset_ray_origin_cos},
    sampler::PixelSampler,
};

const RR_DEPTH: u32 = 5;
const RR_MAX_SURVIVAL: f32 = 0.95;

pub struct PathTracer<'a> {
    pub accel: &'a Accel,
    pub lights: &'a Lights,
    pub instances: &'a [InstanceSurfaces],
    pub max_depth: u32,
    /// Largest channel value of the light a sample gathers after its first bounce; `None`: no
    /// clamp (unbiased).
    pub clamp_indirect: Option<f32>,
    /// Instances from this index on (the area lights) are not seen by camera rays; `u32::MAX`:
    /// every instance is.
    pub hidden_from_camera: u32,
    /// Paths E D G⁺ L (a non-specular first surface, then glass only, then an area emitter) are
    /// left to the light tracer (`caustics`): this tracer adds nothing for them.
    pub caustics_by_light_tracing: bool,
    /// Directions towards the caustics, learnt from light paths (`guide`): at a diffuse vertex
    /// of a path whose light through the glass is this tracer's, the direction is drawn from a
    /// mixture of the guide and the BSDF.
    pub guide: Option<&'a CausticGuide>,
}

/// Where a camera path stands with respect to the light tracer's paths (`caustics`): from the
/// camera, a non-specular opaque first surface, any vertices, then a non-specular opaque vertex D,
/// one or more dielectric vertices and an area emitter (E … D G⁺ L).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Caustic {
    /// Not such a path (the first surface is glass or specular, or the light tracer is off), or
    /// the last opaque vertex was specular.
    No,
    /// The last vertex was a non-specular opaque one.
    Diffuse,
    /// A non-specular opaque vertex, then only dielectric ones: light reaching an area emitter
    /// from here, by a BSDF sample or by next-event estimation, is the light tracer's.
    Glass,
}

/// A sample's radiance, its indirect part kept apart when it is to be clamped.
struct SampleRadiance {
    total: Vec3A,
    indirect: Vec3A,
    clamp: Option<f32>,
}

impl SampleRadiance {
    /// Adds `c`, light that reaches the path's vertex `vertex` (0 = the first surface seen).
    fn add(&mut self, c: Vec3A, vertex: u32) {
        if vertex > 0 && self.clamp.is_some() {
            self.indirect += c;
        } else {
            self.total += c;
        }
    }

    fn finish(self) -> Vec3A {
        match self.clamp {
            None => self.total,
            Some(limit) => {
                let peak = self.indirect.max_element();
                // Scaling (not per-channel min) keeps the colour of the clamped light.
                let scale = if peak > limit { limit / peak } else { 1.0 };
                self.total + self.indirect * scale
            }
        }
    }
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

/// A direction at a guided vertex: with probability `GUIDED` from the caustic guide's
/// `directions`, otherwise from the BSDF (`u[0]` chooses, and is reused within the choice), with
/// the weight f·cos/pdf and the pdf of the one-sample mixture (Veach 1997, §9.2.4). Returns the
/// sample in the local frame, its world direction, and the mixture's pdf over the BSDF's: a
/// guided direction towards a bright caustic has a high pdf and so a small weight (the light it
/// finds makes up for it), and the roulette judges the path by its weight times that ratio, the
/// BSDF sample's weight f·cos/pdf_bsdf, not by the small weight alone.
#[inline]
fn mixture_sample(
    bsdf: &Bsdf,
    directions: &Directions,
    frame: &Frame,
    wo: Vec3A,
    u: [f32; 4],
) -> Option<(BsdfSample, Vec3A, f32)> {
    // The direction, f·cos and the BSDF's pdf of it.
    let (wi, world, f, pdf_bsdf) = if u[0] < GUIDED {
        let world = directions.sample(u[0] / GUIDED, Vec2::new(u[1], u[2]));
        let wi = frame.to_local(world);
        (wi, world, bsdf.eval(wo, wi) * wi.z.abs(), bsdf.pdf(wo, wi))
    } else {
        let u_lobe = ((u[0] - GUIDED) / (1.0 - GUIDED)).min(1.0 - f32::EPSILON);
        let bs = bsdf.sample(wo, u_lobe, Vec2::new(u[1], u[2]))?;
        (bs.wi, frame.to_world(bs.wi), bs.weight * bs.pdf, bs.pdf)
    };
    let pdf = GUIDED * directions.pdf(world) + (1.0 - GUIDED) * pdf_bsdf;
    if !(pdf > 0.0 && pdf_bsdf > 0.0) || f == Vec3A::ZERO {
        return None;
    }
    Some((
        BsdfSample {
            wi,
            weight: f / pdf,
            pdf,
            specular: false,
            eta: 1.0,
        },
        world,
        pdf / pdf_bsdf,
    ))
}

/// The start of a ray leaving `hit` in unit direction `w`, and what it must not see.
///
/// A ray reflected off an opaque surface, or inside a piece of glass, starts beyond the error
/// bound on its own side: nothing on that side may coincide with the surface. Every other ray
/// starts just behind the surface and ignores it for the first few ulps, so a coincident face of
/// another piece is met next, at t ≈ 0⁺. That is a crack (ice | air | ice with zero gap): a ray
/// crossing the first face meets the second; a ray in the (empty) gap, reflected off one face,
/// meets the other, as it would across a real gap. When a crossed surface was met within the
/// previous skip window (it coincides with the one before), that one is ignored too, so the ray
/// does not bounce between the two faces of the crack.
///
/// `cos_w` and `cos_wo` are `w·hit.n` and `wo·hit.n`: the caller has them already (a local
/// frame's z is that very dot product, up to an exact change of sign).
#[inline(always)]
pub(super) fn spawn(hit: &Hit, cos_w: f32, cos_wo: f32, prev: &Skip, dielectric: bool) -> (Vec3A, Skip) {
    let reflected = cos_w * cos_wo > 0.0;
    // For a dielectric, hit.n points out of the piece: wo on its side means the ray is outside.
    if reflected && !(dielectric && cos_wo > 0.0) {
        return (
            offset_ray_origin_cos(hit.p, hit.p_error, hit.n, cos_w),
            Skip::NONE,
        );
    }
    let (origin, t) = offset_behind_cos(hit.p, hit.p_error, hit.n, cos_w, BEHIND);
    let mut skip = Skip::NONE.with(hit.instance, t);
    if reflected {
        return (origin, skip);
    }
    if let Some(&(coincident, _)) = prev
        .entries
        .iter()
        .find(|&&(i, _)| i != u32::MAX && prev.ignores(i, hit.t))
    {
        skip = skip.with(coincident, t);
    }
    (origin, skip)
}

impl PathTracer<'_> {
    fn is_dielectric(&self, hit: &Hit) -> bool {
        matches!(
            self.instances[hit.instance as usize].surface(hit.triangle),
            Surface::Dielectric(_)
        )
    }

    /// At a crack two dielectric faces coincide, and the closest-hit query may return either. The
    /// ray must leave the piece it is in before it enters the next (total internal reflection
    /// happens on the way out), so an entering hit is replaced by a coincident leaving one.
    pub(super) fn leave_before_enter(&self, origin: Vec3A, dir: Vec3A, hit: Hit, skip: &Skip) -> Hit {
        if dir.dot(hit.n) >= 0.0 || !self.is_dielectric(&hit) {
            return hit;
        }
        let cos = dir.dot(hit.n).abs().max(1e-6);
        let margin = hit.t * 1e-5 + 4.0 * hit.n.abs().dot(hit.p_error) / cos;
        // Nothing but `hit` lies before hit.t (it is the closest), so the coincident face is
        // within hit.t + margin: the query covers only the stretch around the hit, from a few
        // margins before it (a short ray visits a few nodes around the hit, not the whole way
        // from the ray's origin; starting well before the faces keeps them clear of the
        // triangle test's own error bound on t). The skip bounds and the found t move with the
        // start.
        let start = (hit.t - 4.0 * margin).max(0.0);
        let mut local = skip.with(hit.instance, f32::INFINITY);
        for e in &mut local.entries {
            e.1 -= start;
        }
        // The face left is usually the one the entered face coincides with: found among the
        // triangles around it, without a traversal.
        match self.accel.intersect_near(
            (hit.instance, hit.triangle),
            origin + start * dir,
            dir,
            hit.t + margin - start,
            &local,
        ) {
            Some(other) if dir.dot(other.n) > 0.0 && self.is_dielectric(&other) => Hit {
                t: other.t + start,
                ..other
            },
            _ => hit,
        }
    }

    /// Radiance arriving at `origin` from direction `dir` (unit). `record` is told about the
    /// vertices the path meets (the denoiser's features); `()` records nothing, at no cost.
    pub fn radiance<R: Record>(
        &self,
        origin: Vec3A,
        dir: Vec3A,
        sampler: &mut PixelSampler,
        record: &mut R,
    ) -> Vec3A {
        self.trace::<true, R>(origin, dir, sampler, record)
    }

    /// The path tracer; `ETA_SCALED` false judges a path by β alone at the roulette, the rule
    /// that kills paths inside ice (kept for the test that measures what the η'² factor buys).
    #[inline(always)]
    fn trace<const ETA_SCALED: bool, R: Record>(
        &self,
        mut origin: Vec3A,
        mut dir: Vec3A,
        sampler: &mut PixelSampler,
        record: &mut R,
    ) -> Vec3A {
        let mut radiance = SampleRadiance {
            total: Vec3A::ZERO,
            indirect: Vec3A::ZERO,
            clamp: self.clamp_indirect,
        };
        let mut beta = Vec3A::ONE;
        // Π η'² over the refractions so far, times the guided vertices' pdf ratios (see
        // `mixture_sample`): β·rr_scale is β without the radiance scaling of the interfaces
        // crossed and without the guide's small weights, what the roulette judges a path by.
        let mut rr_scale = 1.0f32;
        // The previous vertex, for weighting emitters hit by a BSDF sample.
        let mut prev_specular = true;
        let mut prev_pdf = 0.0f32;
        let mut prev_p = origin;
        let mut depth = 0u32;
        if self.max_depth == 0 {
            return Vec3A::ZERO;
        }
        let mut skip = Skip::NONE;
        // How many dielectric surfaces the path has entered and not left (camera in the air).
        let mut nesting = 0u32;
        // The dielectric surface the ray just left towards its outside: at a crack, the
        // coincident face is met there next, at t ≈ 0⁺, and is found around it (same answer).
        let mut crossed: Option<(u32, u32)> = None;
        // The sampler is read one set of dimensions ahead: the sets depend on nothing the path
        // finds, so each is hashed while the work before its use runs (a ray's traversal, or a
        // vertex's light sampling), not in front of its use. The order of the sets is unchanged.
        let mut ahead = sampler.next_4d();
        let mut caustic = Caustic::No;
        let mut first_diffuse = false;
        loop {
            // Four dimensions for the BSDF sample and roulette at the vertex the ray is about to
            // find; four more for light sampling only where it happens (the count still depends
            // on the path alone, not on the thread).
            let u_bsdf = std::mem::replace(&mut ahead, sampler.next_4d());
            let Some(hit) = (match crossed.take() {
                Some(left) => self.accel.intersect_near(left, origin, dir, f32::INFINITY, &skip),
                None => self.accel.intersect(origin, dir, f32::INFINITY, &skip),
            }) else {
                break;
            };
            // Only a ray inside some piece can be at a crack it has to leave first.
            let hit = if nesting > 0 {
                self.leave_before_enter(origin, dir, hit, &skip)
            } else {
                hit
            };
            let wo = -dir;
            // cos θo against the geometric normal, for the emitter's side, the opaque surfaces'
            // turned normal and the ray offsets.
            let cos_wo = wo.dot(hit.n);
            let instance = &self.instances[hit.instance as usize];
            record.vertex(&hit, dir, instance.surface(hit.triangle), beta);
            let bsdf = match instance.surface(hit.triangle) {
                // A lamp hidden from the camera: the camera ray goes on through its plane.
                Surface::Emitter(_) if depth == 0 && hit.instance >= self.hidden_from_camera => {
                    (origin, skip) = spawn(&hit, dir.dot(hit.n), cos_wo, &skip, false);
                    continue;
                }
                Surface::Emitter(le) => {
                    if cos_wo > 0.0 && caustic != Caustic::Glass {
                        let weight = match instance.light(hit.triangle) {
                            Some(light) if !prev_specular => {
                                power_heuristic(prev_pdf, self.lights.pdf(light, prev_p, hit.p, hit.n))
                            }
                            _ => 1.0,
                        };
                        // Emission seen directly (depth 0) or lighting vertex depth − 1.
                        radiance.add(beta * *le * weight, depth.saturating_sub(1));
                    }
                    break;
                }
                Surface::Opaque(b) => (b, cos_wo < 0.0, true),
                Surface::Dielectric(b) => (b, false, false),
            };
            // The shading normal: an opaque surface's turned towards the viewer.
            let (bsdf, turned, opaque) = bsdf;
            let n = if turned { -hit.n } else { hit.n };
            if depth == 0 {
                first_diffuse = self.caustics_by_light_tracing && opaque && !bsdf.is_specular();
            }
            caustic = match (caustic, opaque) {
                _ if !first_diffuse => Caustic::No,
                (_, true) if !bsdf.is_specular() => Caustic::Diffuse,
                (Caustic::Diffuse | Caustic::Glass, false) => Caustic::Glass,
                _ => Caustic::No,
            };
            if depth + 1 >= self.max_depth {
                break;
            }
            let frame = Frame::from_normal(n);
            let wo_local = frame.to_local(wo);
            // The direction the path continues in is sampled before the light is: it depends on
            // neither the light sample nor the shadow ray, so its chain of square roots and
            // divisions runs while the shadow ray is traced, not after it, in front of the next
            // closest-hit query that waits for it.
            // The sampled wi is unit and the frame orthonormal, both to within a few ulps, so the
            // world direction is unit to within a few ulps too: renormalising it (a square root
            // and a division on the way to the next query) would only trade that rounding error
            // for its own.
            // A diffuse vertex whose light through the glass is this tracer's is guided there.
            let guided = match self.guide {
                Some(guide) if opaque && !bsdf.is_specular() && caustic == Caustic::No => guide.at(hit.p, n),
                _ => None,
            };
            let sampled = match guided {
                None => bsdf
                    .sample(wo_local, u_bsdf[0], Vec2::new(u_bsdf[1], u_bsdf[2]))
                    .map(|bs| (bs, frame.to_world(bs.wi), 1.0)),
                Some(directions) => mixture_sample(bsdf, directions, &frame, wo_local, u_bsdf),
            };

            if !bsdf.is_specular() {
                let u_light = std::mem::replace(&mut ahead, sampler.next_4d());
                if let Some((ls, delta)) =
                    self.lights
                        .sample(hit.p, u_light[0], Vec2::new(u_light[1], u_light[2]))
                {
                    let wi_local = frame.to_local(ls.wi);
                    if !opaque || wi_local.z > 0.0 {
                        let f = bsdf.eval(wo_local, wi_local) * wi_local.z.abs();
                        if f != Vec3A::ZERO {
                            // ls.wi·hit.n: the local z is ls.wi·n, n = ±hit.n (negation is exact).
                            let cos_wi = if turned { -wi_local.z } else { wi_local.z };
                            let (o, mut shadow_skip) = spawn(&hit, cos_wi, cos_wo, &skip, !opaque);
                            let to_light = ls.target - o;
                            // The shadow ray's parameter runs to 1 at the light, not in metres.
                            let scale = to_light.length().recip();
                            for e in &mut shadow_skip.entries {
                                e.1 *= scale;
                            }
                            // An area light reached through glass from D: the light tracer's.
                            let owned = caustic == Caustic::Glass && !delta;
                            if !owned
                                && !self
                                    .accel
                                    .occluded(o, to_light, 1.0 - SHADOW_EPSILON, &shadow_skip)
                            {
                                let w = if delta {
                                    1.0
                                } else {
                                    let pdf = bsdf.pdf(wo_local, wi_local);
                                    let pdf = match guided {
                                        Some(d) => GUIDED * d.pdf(ls.wi) + (1.0 - GUIDED) * pdf,
                                        None => pdf,
                                    };
                                    power_heuristic(ls.pdf, pdf)
                                };
                                radiance.add(beta * f * ls.weight * w, depth);
                            }
                        }
                    }
                }
            }

            let Some((bs, next_dir, guide_scale)) = sampled else {
                break;
            };
            beta *= bs.weight;
            rr_scale *= bs.eta * bs.eta * guide_scale;
            if beta.max_element() <= 0.0 || !beta.is_finite() {
                break;
            }
            dir = next_dir;
            let cos_wi = dir.dot(hit.n);
            (origin, skip) = spawn(&hit, cos_wi, cos_wo, &skip, !opaque);
            if !opaque && cos_wi > 0.0 {
                crossed = Some((hit.instance, hit.triangle));
            }
            if !opaque && bs.wi.z * wo_local.z < 0.0 {
                nesting = if wo_local.z > 0.0 {
                    nesting + 1
                } else {
                    nesting.saturating_sub(1)
                };
            }
            prev_specular = bs.specular;
            prev_pdf = bs.pdf;
            prev_p = hit.p;
            depth += 1;
            if depth >= RR_DEPTH {
                // The sample's fourth number is the roulette's own dimension: the first three
                // chose the lobe and the direction, so the decision is independent of both.
                let judged = if ETA_SCALED { beta * rr_scale } else { beta };
                let survive = judged.max_element().min(RR_MAX_SURVIVAL);
                if u_bsdf[3] >= survive {
                    break;
                }
                beta /= survive;
            }
        }
        radiance.finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::{accel::Shape, accel::blas::Blas, bsdf::Bsdf, sampler::PixelStream};
    use glam::{Affine3A, DVec3};

    /// A furnace through glass: a box emitting Le = 1 inwards around a stack of six glass slabs
    /// (IOR 1.31, clear, 0.15 m thick with 0.1 m of air between them), paths started in front of
    /// the stack towards it. A clear dielectric neither creates nor destroys light, so every
    /// direction sees exactly Le (radiance over η² is conserved along the path), whatever the
    /// reflections and refractions: the closed form is 1. A path through the stack has 12
    /// interfaces or more, so most of its vertices are past the roulette's start, half of them
    /// inside glass. Judged by β alone, a path inside a slab (β scaled by 1/1.31² = 0.58) survives
    /// with 0.58 instead of 0.95 and is weighted up by 1/0.58 when it does; judged by β·η'², it
    /// survives as it would in air. Both are unbiased; the second has less variance.
    fn slab_furnace(eta_scaled: bool, paths: u32) -> (f64, f64) {
        let to_world = Affine3A::IDENTITY;
        let mut room = crate::scene::box_mesh(DVec3::splat(-3.0), DVec3::splat(3.0));
        room.triangles.iter_mut().for_each(|t| t.swap(1, 2));
        let mut blases = vec![Blas::new(&room).expect("room")];
        let mut shapes = vec![Shape::Mesh { blas: 0, to_world }];
        let mut instances = vec![InstanceSurfaces::single(Surface::Emitter(Vec3A::ONE), None)];
        let glass = Surface::Dielectric(Bsdf::Dielectric {
            tint: Vec3A::ONE,
            eta: 1.31,
        });
        for k in 0..6 {
            let x0 = -1.2 + 0.25 * k as f64;
            let slab = crate::scene::box_mesh(DVec3::new(x0, -1.0, -1.0), DVec3::new(x0 + 0.15, 1.0, 1.0));
            blases.push(Blas::new(&slab).expect("slab"));
            shapes.push(Shape::Mesh {
                blas: k + 1,
                to_world,
            });
            instances.push(InstanceSurfaces::single(glass, None));
        }
        let accel = Accel::new(blases, shapes);
        let lights = Lights::new(Vec::new(), accel.radius());
        let tracer = PathTracer {
            accel: &accel,
            lights: &lights,
            instances: &instances,
            max_depth: 1000,
            clamp_indirect: None,
            hidden_from_camera: u32::MAX,
            caustics_by_light_tracing: false,
            guide: None,
        };
        let origin = Vec3A::new(-2.5, 0.0, 0.0);
        let (mut sum, mut sum2) = (0.0f64, 0.0f64);
        for i in 0..paths {
            let mut sampler = PixelStream::new(i % 64, i / 64, 5).sample(0);
            // Directions within about 20° of the stack's axis (the first two numbers, as a
            // camera ray would use them).
            let u = sampler.next_4d();
            let dir = Vec3A::new(1.0, 0.7 * (u[0] - 0.5), 0.7 * (u[1] - 0.5)).normalize();
            let l = if eta_scaled {
                tracer.trace::<true, ()>(origin, dir, &mut sampler, &mut ())
            } else {
                tracer.trace::<false, ()>(origin, dir, &mut sampler, &mut ())
            };
            let v = f64::from(l.x);
            sum += v;
            sum2 += v * v;
        }
        let n = f64::from(paths);
        let mean = sum / n;
        (mean, (sum2 / n - mean * mean).max(0.0))
    }

    #[test]
    fn roulette_through_glass_keeps_the_mean_and_lowers_the_variance() {
        let paths = 40_000;
        let (mean_new, var_new) = slab_furnace(true, paths);
        let (mean_old, var_old) = slab_furnace(false, paths);
        eprintln!(
            "slab furnace: eta-scaled mean {mean_new} var {var_new}; beta-only mean {mean_old} var {var_old}"
        );
        for (mean, var, what) in [(mean_new, var_new, "β·η'²"), (mean_old, var_old, "β")] {
            let stderr = (var / f64::from(paths)).sqrt();
            assert!(
                (mean - 1.0).abs() < 5.0 * stderr + 1e-4,
                "{what}: mean {mean} ± {stderr}, expected 1"
            );
        }
        assert!(
            var_new < 0.5 * var_old,
            "variance {var_new} not well below {var_old}"
        );
    }

    #[test]
    fn power_heuristic_balances_and_handles_extremes() {
        assert_eq!(power_heuristic(1.0, 1.0), 0.5);
        assert!((power_heuristic(3.0, 1.0) - 0.9).abs() < 1e-6);
        assert_eq!(power_heuristic(0.0, 1.0), 0.0);
        assert_eq!(power_heuristic(f32::INFINITY, 1.0), 1.0);
    }
}
