//! The renderer: owns the acceleration structure, lights and surfaces of one scene, takes new
//! poses per frame, and renders tiles in parallel.
//!
//! Tiles are independent and each pixel's samples depend only on (pixel, sample index, seed), so
//! the film is the same bytes for any number of threads.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use glam::{Affine3A, DMat4, Vec2, Vec3A};
use rayon::prelude::*;

use super::{
    RenderError, RenderSettings,
    accel::{Accel, Shape, blas::Blas},
    camera::PinholeCamera,
    caustics::{CausticTracer, GlassBounds},
    features::{Features, PathFeatures, PixelSums},
    film::Film,
    guide::CausticGuide,
    integrator::PathTracer,
    lights::{AreaEmitter, Light, Lights},
    materials::{self, InstanceSurfaces, Surface},
    sampler::PixelStream,
    sphere::Sphere,
};
use crate::scene::{self, AreaShape, Camera, LightKind, Scene};

const TILE: u32 = 16;

/// What a scene node contributes to the accelerator.
#[derive(Debug, Clone, Copy)]
enum NodeShape {
    Mesh { blas: u32 },
    Sphere { radius: f32 },
}

pub struct Renderer {
    camera: Camera,
    /// One entry per node that has geometry: (node index, its shape).
    node_shapes: Vec<(usize, NodeShape)>,
    /// The scene's own lights (point, spot, sun, area): they do not move with the nodes.
    fixed_lights: Vec<Light>,
    /// Area lights as intersectable shapes (after the node shapes in the instance order).
    area_shapes: Vec<AreaEmitter>,
    /// Mesh-space triangles of emissive instances (instance index, triangle index, vertices).
    emissive: Vec<(usize, u32, [Vec3A; 3])>,
    instances: Vec<InstanceSurfaces>,
    accel: Accel,
    lights: Lights,
    /// Each BLAS's bounding sphere in mesh coordinates (centre, radius).
    blas_spheres: Vec<(Vec3A, f32)>,
    /// A sphere around every dielectric instance of the current frame.
    glass: Option<GlassBounds>,
}

/// A sphere around `points` (the centre of their bounds, the farthest point's distance).
fn bounding_sphere(points: &[glam::DVec3]) -> (Vec3A, f32) {
    let (lo, hi) = points.iter().fold(
        (glam::DVec3::INFINITY, glam::DVec3::NEG_INFINITY),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let c = 0.5 * (lo + hi);
    let r = points.iter().map(|p| (*p - c).length()).fold(0.0, f64::max);
    (c.as_vec3a(), r as f32)
}

fn to_affine(m: &DMat4) -> Affine3A {
    Affine3A::from_mat4(m.as_mat4())
}

fn rgb(c: [f64; 3]) -> Vec3A {
    Vec3A::new(c[0] as f32, c[1] as f32, c[2] as f32)
}

/// A scene light as one of ours; area lights face the light's local −Z.
fn convert_light(light: &scene::Light) -> Result<Light, RenderError> {
    use std::f32::consts::PI;
    let color = rgb(light.color);
    let power = light.power_w as f32;
    let position = light.world.transform_point3(glam::DVec3::ZERO).as_vec3a();
    let axis = light
        .world
        .transform_vector3(-glam::DVec3::Z)
        .normalize()
        .as_vec3a();
    Ok(match light.kind {
        LightKind::Point => Light::Point {
            position,
            intensity: color * power / (4.0 * PI),
        },
        LightKind::Spot { angle_deg, blend } => {
            let cos_outer = (angle_deg.to_radians() * 0.5).cos() as f32;
            let cos_inner = cos_outer + (1.0 - cos_outer) * blend.clamp(0.0, 1.0) as f32;
            Light::Spot {
                position,
                axis,
                intensity: color * power / (4.0 * PI),
                cos_outer,
                cos_inner,
            }
        }
        LightKind::Sun => Light::Sun {
            to_light: -axis,
            irradiance: color * power,
        },
        LightKind::Area {
            shape,
            size_x,
            size_y,
        } => {
            let size_y = if matches!(shape, AreaShape::Square | AreaShape::Disk) {
                size_x
            } else {
                size_y
            };
            if !(size_x > 0.0 && size_y > 0.0) {
                return Err(RenderError::Light(
                    light.name.clone(),
                    format!("area light of size {size_x} x {size_y}"),
                ));
            }
            let ex = light
                .world
                .transform_vector3(glam::DVec3::X)
                .normalize()
                .as_vec3a()
                * (0.5 * size_x) as f32;
            let ey = light
                .world
                .transform_vector3(glam::DVec3::Y)
                .normalize()
                .as_vec3a()
                * (0.5 * size_y) as f32;
            let mut emitter = AreaEmitter {
                center: position,
                ex,
                ey,
                normal: axis,
                ellipse: matches!(shape, AreaShape::Disk | AreaShape::Ellipse),
                radiance: Vec3A::ZERO,
            };
            emitter.radiance = color * power / (PI * emitter.area());
            Light::Area(emitter)
        }
    })
}

impl Renderer {
    /// Builds one BLAS per mesh geometry (once) and the TLAS from the nodes' world transforms.
    pub fn new(scene: &Scene) -> Result<Renderer, RenderError> {
        let camera = scene.camera.clone().ok_or(RenderError::NoCamera)?;
        let mut blases = Vec::new();
        let mut blas_spheres = Vec::new();
        let mut blas_of_geometry = Vec::new();
        for g in &scene.geometries {
            blas_of_geometry.push(match &g.shape {
                scene::Shape::Mesh(mesh) => Blas::new(mesh).map(|b| {
                    blases.push(b);
                    blas_spheres.push(bounding_sphere(&mesh.positions));
                    blases.len() as u32 - 1
                }),
                scene::Shape::Sphere { .. } => None,
            });
        }

        let mut node_shapes = Vec::new();
        let mut instances = Vec::new();
        let mut emissive = Vec::new();
        let mut light_count = 0u32;
        let mut fixed_lights = Vec::new();
        let mut area_shapes = Vec::new();
        for light in &scene.lights {
            let l = convert_light(light)?;
            if let Light::Area(a) = l {
                area_shapes.push(a);
            }
            fixed_lights.push(l);
            light_count += 1;
        }
        for (index, node) in scene.nodes.iter().enumerate() {
            let Some(inst) = &node.instance else { continue };
            let Some(geometry) = scene.geometries.get(inst.geometry) else {
                return Err(RenderError::Scene(format!(
                    "node '{}' instances missing geometry {}",
                    node.name, inst.geometry
                )));
            };
            let outside = materials::outside_ior(scene, index);
            let surface_of = |group: usize| {
                materials::surface(scene, inst.materials.get(group).copied().flatten(), outside)
            };
            match &geometry.shape {
                scene::Shape::Mesh(mesh) => {
                    let Some(blas) = blas_of_geometry[inst.geometry] else {
                        continue;
                    };
                    let groups: Vec<Surface> = (0..mesh.groups.len().max(1)).map(surface_of).collect();
                    let instance = node_shapes.len();
                    let mut triangle_light = Vec::new();
                    if groups.iter().any(|s| matches!(s, Surface::Emitter(_))) {
                        triangle_light = vec![u32::MAX; mesh.triangles.len()];
                        for (t, tri) in mesh.triangles.iter().enumerate() {
                            let g = mesh.triangle_group.get(t).copied().unwrap_or(0) as usize;
                            if matches!(groups.get(g), Some(Surface::Emitter(_))) {
                                triangle_light[t] = light_count;
                                light_count += 1;
                                emissive.push((
                                    instance,
                                    t as u32,
                                    tri.map(|i| mesh.positions[i as usize].as_vec3a()),
                                ));
                            }
                        }
                    }
                    let triangle_group: Arc<[u32]> = Arc::from(
                        (0..mesh.triangles.len())
                            .map(|t| mesh.triangle_group.get(t).copied().unwrap_or(0))
                            .collect::<Vec<_>>(),
                    );
                    if triangle_group.iter().any(|&g| g as usize >= groups.len()) {
                        return Err(RenderError::Scene(format!(
                            "mesh '{}' has a triangle in a missing group",
                            geometry.name
                        )));
                    }
                    instances.push(InstanceSurfaces {
                        groups,
                        triangle_group,
                        triangle_light,
                    });
                    node_shapes.push((index, NodeShape::Mesh { blas }));
                }
                scene::Shape::Sphere { radius, .. } => {
                    instances.push(InstanceSurfaces::single(surface_of(0), None));
                    node_shapes.push((
                        index,
                        NodeShape::Sphere {
                            radius: *radius as f32,
                        },
                    ));
                }
            }
        }
        // Area lights come after the nodes in the instance order; their light index is their
        // position among the scene's lights.
        let mut area_index = 0;
        for (i, l) in fixed_lights.iter().enumerate() {
            if let Light::Area(a) = l {
                instances.push(InstanceSurfaces::single(
                    Surface::Emitter(a.radiance),
                    Some(i as u32),
                ));
                area_index += 1;
            }
        }
        debug_assert_eq!(area_index, area_shapes.len());

        let mut renderer = Renderer {
            blas_spheres,
            glass: None,
            camera,
            node_shapes,
            fixed_lights,
            area_shapes,
            emissive,
            instances,
            accel: Accel::new(blases, Vec::new()),
            lights: Lights::default(),
        };
        let world: Vec<DMat4> = scene.nodes.iter().map(|n| n.world).collect();
        renderer.set_node_transforms(&world);
        Ok(renderer)
    }

    /// New world transform for every scene node (same order as `scene.nodes`); rebuilds the TLAS
    /// and the emissive-triangle lights only.
    pub fn set_node_transforms(&mut self, world: &[DMat4]) {
        let mut shapes: Vec<Shape> = self
            .node_shapes
            .iter()
            .map(|&(node, shape)| {
                let m = &world[node];
                match shape {
                    NodeShape::Mesh { blas } => Shape::Mesh {
                        blas,
                        to_world: to_affine(m),
                    },
                    NodeShape::Sphere { radius } => Shape::Sphere(Sphere {
                        center: m.transform_point3(glam::DVec3::ZERO).as_vec3a(),
                        radius: radius * m.transform_vector3(glam::DVec3::X).length() as f32,
                    }),
                }
            })
            .collect();
        self.glass = GlassBounds::around(shapes.iter().zip(&self.instances).filter_map(|(shape, inst)| {
            if !inst.groups.iter().any(|s| matches!(s, Surface::Dielectric(_))) {
                return None;
            }
            match *shape {
                Shape::Mesh { blas, to_world } => {
                    let (c, r) = self.blas_spheres[blas as usize];
                    let m = to_world.matrix3;
                    let scale = m.x_axis.length().max(m.y_axis.length()).max(m.z_axis.length());
                    Some((to_world.transform_point3a(c), r * scale))
                }
                Shape::Sphere(s) => Some((s.center, s.radius)),
                Shape::Area(_) => None,
            }
        }));
        shapes.extend(self.area_shapes.iter().map(|&a| Shape::Area(a)));
        self.accel.set_shapes(shapes);

        let mut lights = self.fixed_lights.clone();
        for &(instance, triangle, v) in &self.emissive {
            let (node, _) = self.node_shapes[instance];
            let m = to_affine(&world[node]);
            let Surface::Emitter(radiance) = *self.instances[instance].surface(triangle) else {
                unreachable!("emissive triangles have emitter surfaces")
            };
            lights.push(Light::Triangle {
                p: v.map(|p| m.transform_point3a(p)),
                radiance,
            });
        }
        self.lights = Lights::new(lights, self.accel.radius().max(1e-3));
    }

    /// Renders the film. `progress` is called with the number of samples finished so far.
    pub fn render(&self, settings: &RenderSettings, progress: &(dyn Fn(u64) + Sync)) -> Film {
        self.render_film(settings, progress, false).0
    }

    /// Renders the film and the denoiser's feature images (albedo, normal, distance, variance).
    /// The film is the same bytes as [`Renderer::render`]'s.
    pub fn render_with_features(
        &self,
        settings: &RenderSettings,
        progress: &(dyn Fn(u64) + Sync),
    ) -> (Film, Features) {
        let (film, features) = self.render_film(settings, progress, true);
        (film, features.expect("features were asked for"))
    }

    fn render_film(
        &self,
        settings: &RenderSettings,
        progress: &(dyn Fn(u64) + Sync),
        with_features: bool,
    ) -> (Film, Option<Features>) {
        let (w, h) = (settings.width.max(1), settings.height.max(1));
        let camera = PinholeCamera::new(&self.camera, w, h);
        let tracer = PathTracer {
            accel: &self.accel,
            lights: &self.lights,
            instances: &self.instances,
            max_depth: settings.max_depth,
            clamp_indirect: settings.clamp_indirect,
            // The area lights are the last instances.
            hidden_from_camera: if settings.show_lamps {
                u32::MAX
            } else {
                (self.instances.len() - self.area_shapes.len()) as u32
            },
            caustics_by_light_tracing: false,
            guide: None,
        };
        let caustic_paths = light_path_count(settings.caustic_paths, w, h, settings.spp);
        let tracer = PathTracer {
            caustics_by_light_tracing: caustic_paths > 0 && self.glass.is_some(),
            ..tracer
        };
        let pool = settings
            .threads
            .and_then(|n| rayon::ThreadPoolBuilder::new().num_threads(n).build().ok());
        // The caustic guide, trained on light paths of its own before the image.
        let guide = match (
            tracer.caustics_by_light_tracing && settings.caustic_guide,
            self.glass,
        ) {
            (true, Some(glass)) => {
                let trainer = CausticTracer {
                    tracer: &tracer,
                    camera: &camera,
                    glass,
                    width: w,
                    height: h,
                };
                let photons = trainer.photons(
                    self.lights.all(),
                    caustic_paths
                        .saturating_mul(GUIDE_TRAINING)
                        .min(GUIDE_TRAINING_MAX),
                    settings.seed,
                    pool.as_ref(),
                );
                CausticGuide::new(&photons, glass.radius)
            }
            _ => None,
        };
        let tracer = PathTracer {
            guide: guide.as_ref(),
            ..tracer
        };
        let tiles: Vec<(u32, u32)> = (0..h.div_ceil(TILE))
            .flat_map(|ty| (0..w.div_ceil(TILE)).map(move |tx| (tx * TILE, ty * TILE)))
            .collect();
        let done = AtomicU64::new(0);
        let spp = settings.spp.max(1);
        let render_tile = |&(x0, y0): &(u32, u32)| {
            let (x1, y1) = ((x0 + TILE).min(w), (y0 + TILE).min(h));
            let mut out = Vec::with_capacity(((x1 - x0) * (y1 - y0)) as usize);
            for y in y0..y1 {
                for x in x0..x1 {
                    let mut sum = glam::DVec3::ZERO;
                    let mut sums = PixelSums::default();
                    let stream = PixelStream::new(x, y, settings.seed);
                    // A sample's sample stream and camera ray: a chain of hashes, divisions and a
                    // square root that the first closest-hit query waits for.
                    let camera_ray = |s: u32| {
                        let mut sampler = stream.sample(s);
                        let u = sampler.next_4d();
                        (sampler, camera.direction(x, y, Vec2::new(u[0], u[1])))
                    };
                    let mut current = camera_ray(0);
                    for s in 0..spp {
                        // The next sample's ray is set up before this one is traced: it depends on
                        // nothing this path computes, so its latency hides behind the path's work.
                        let next = (s + 1 < spp).then(|| camera_ray(s + 1));
                        let (sampler, dir) = &mut current;
                        let mut path = PathFeatures::default();
                        let l = if with_features {
                            tracer.radiance(camera.origin(), *dir, sampler, &mut path)
                        } else {
                            tracer.radiance(camera.origin(), *dir, sampler, &mut ())
                        };
                        // A non-finite sample is a bug; keep it out of the image in release.
                        debug_assert!(l.is_finite(), "non-finite radiance at ({x}, {y}) sample {s}");
                        if l.is_finite() {
                            sum += l.as_dvec3();
                            if with_features {
                                sums.add(l, &path);
                            }
                        }
                        if let Some(next) = next {
                            current = next;
                        }
                    }
                    let p = (sum / spp as f64).as_vec3();
                    out.push(([p.x, p.y, p.z], with_features.then(|| sums.finish())));
                }
            }
            let n = done.fetch_add(out.len() as u64 * spp as u64, Ordering::Relaxed)
                + out.len() as u64 * spp as u64;
            progress(n);
            out
        };
        let run = || tiles.par_iter().map(render_tile).collect::<Vec<_>>();
        let tile_pixels = match &pool {
            Some(pool) => pool.install(run),
            None => run(),
        };
        let mut pixels = vec![[0.0f32; 3]; (w * h) as usize];
        let mut features = with_features.then(|| Features {
            spp: settings.spp,
            ..Features::new(w, h)
        });
        for (&(x0, y0), tile) in tiles.iter().zip(tile_pixels) {
            let x1 = (x0 + TILE).min(w);
            for (k, (p, f)) in tile.into_iter().enumerate() {
                let (dx, dy) = (k as u32 % (x1 - x0), k as u32 / (x1 - x0));
                let i = ((y0 + dy) * w + x0 + dx) as usize;
                pixels[i] = p;
                if let (Some(features), Some(f)) = (&mut features, f) {
                    features.set(i, &f);
                }
            }
        }
        if let (true, Some(glass)) = (tracer.caustics_by_light_tracing, self.glass) {
            let caustics = CausticTracer {
                tracer: &tracer,
                camera: &camera,
                glass,
                width: w,
                height: h,
            };
            let light = caustics.render(self.lights.all(), caustic_paths, settings.seed, pool.as_ref());
            for (p, l) in pixels.iter_mut().zip(light) {
                for c in 0..3 {
                    p[c] += l[c];
                }
            }
        }
        (
            Film {
                width: w,
                height: h,
                pixels,
            },
            features,
        )
    }
}

/// Light paths that train the caustic guide, per light path of the light tracer: a light path
/// that only has to reach its first landing is cheap, and finer cells need more photons.
const GUIDE_TRAINING: u32 = 4;
/// At most this many: the guide's cells are fixed in space, so a large image needs no more
/// photons per cell than a small one, and the photons' memory (64 bytes each) stays bounded.
const GUIDE_TRAINING_MAX: u32 = 1 << 20;

/// The number of light paths for the caustics of a `width` × `height` film at `spp`:
/// `per_sample` for every camera sample, so the light tracer's share of the noise falls as
/// 1/spp with the path tracer's (a fixed number per pixel would leave a floor of caustic noise
/// under any spp). Saturates rather than overflows.
pub fn light_path_count(per_sample: f32, width: u32, height: u32, spp: u32) -> u32 {
    let n = f64::from(per_sample.max(0.0)) * f64::from(width) * f64::from(height) * f64::from(spp);
    n.round().min(f64::from(u32::MAX)) as u32
}

#[cfg(test)]
mod light_path_tests {
    use super::light_path_count;

    #[test]
    fn light_paths_are_counted_per_camera_sample() {
        // One per pixel at 64 spp, four at 256: the count follows the samples.
        assert_eq!(light_path_count(1.0 / 64.0, 320, 180, 64), 320 * 180);
        assert_eq!(light_path_count(1.0 / 64.0, 320, 180, 256), 4 * 320 * 180);
        assert_eq!(light_path_count(0.0, 320, 180, 64), 0);
        assert_eq!(light_path_count(1e9, 8192, 8192, 4096), u32::MAX);
    }
}
