//! The images a denoiser is guided by, written by the path tracer beside the colour: per pixel,
//! the albedo, shading normal and distance of the first non-specular vertex of each path, and the
//! variance of the pixel's mean.
//!
//! A path is followed through delta lobes (smooth glass, mirrors) to its first non-specular
//! vertex, so the background seen through the ice has the features of what is seen there; the
//! albedo is then that surface's reflectance times the throughput of the specular bounces before
//! it (Open Image Denoise's convention). A path that never meets a non-specular surface (it
//! leaves the scene, or ends at an emitter or the depth limit first) keeps its throughput as
//! albedo and has a zero normal and zero distance: what OIDN asks for a background (constant
//! albedo, zero normal), and a feature no surface has.

use glam::Vec3A;

use super::accel::Hit;
use super::bsdf::Bsdf;
use super::materials::Surface;

/// What the integrator tells about the vertices of a path, in order.
pub trait Record {
    /// The path met `hit` travelling along `dir`, with throughput `beta` (before the surface's
    /// BSDF) and the surface there.
    fn vertex(&mut self, hit: &Hit, dir: Vec3A, surface: &Surface, beta: Vec3A);
}

/// Records nothing (the plain render): the calls compile to nothing.
impl Record for () {
    #[inline(always)]
    fn vertex(&mut self, _: &Hit, _: Vec3A, _: &Surface, _: Vec3A) {}
}

/// The features of one path: its first non-specular vertex.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathFeatures {
    pub albedo: Vec3A,
    /// The shading normal (turned towards the viewer on opaque surfaces); zero if none was met.
    pub normal: Vec3A,
    /// Length of the path from the camera to that vertex (through the specular bounces).
    pub distance: f32,
    /// Path length so far, while the vertex is not found yet.
    travelled: f32,
    found: bool,
}

impl Default for PathFeatures {
    fn default() -> Self {
        PathFeatures {
            albedo: Vec3A::ONE,
            normal: Vec3A::ZERO,
            distance: 0.0,
            travelled: 0.0,
            found: false,
        }
    }
}

/// How much light a surface sends back overall, for the albedo image: a diffuse surface's
/// reflectance, a dielectric's tint, a conductor's reflectance at normal incidence.
pub fn albedo(bsdf: &Bsdf) -> Vec3A {
    match *bsdf {
        Bsdf::Lambert { reflectance } | Bsdf::Mirror { reflectance } => reflectance,
        Bsdf::Dielectric { tint, .. } | Bsdf::RoughDielectric { tint, .. } => tint,
        Bsdf::Conductor { eta, k, .. } => {
            // Fresnel reflectance of a conductor at normal incidence.
            let (m, p) = (eta - Vec3A::ONE, eta + Vec3A::ONE);
            (m * m + k * k) / (p * p + k * k)
        }
    }
}

impl Record for PathFeatures {
    fn vertex(&mut self, hit: &Hit, dir: Vec3A, surface: &Surface, beta: Vec3A) {
        if self.found {
            return;
        }
        self.travelled += hit.t;
        match surface {
            Surface::Emitter(_) => {
                // An emitter seen (directly or through glass): the path ends here.
                self.albedo = beta;
                self.found = true;
            }
            Surface::Opaque(b) | Surface::Dielectric(b) => {
                if b.is_specular() {
                    return;
                }
                self.albedo = beta * albedo(b);
                let turned = matches!(surface, Surface::Opaque(_)) && dir.dot(hit.n) > 0.0;
                self.normal = if turned { -hit.n } else { hit.n };
                self.distance = self.travelled;
                self.found = true;
            }
        }
    }
}

/// Per-pixel feature images of a film (same size and order as its pixels).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Features {
    pub width: u32,
    pub height: u32,
    /// Mean albedo of the pixel's paths.
    pub albedo: Vec<[f32; 3]>,
    /// Mean shading normal (not renormalised: shorter where the pixel sees an edge).
    pub normal: Vec<[f32; 3]>,
    /// Mean distance to the first non-specular vertex.
    pub distance: Vec<f32>,
    /// Variance of the pixel's mean colour (per channel): the samples' variance over their count
    /// (0 where a pixel has one sample: see `spp`).
    pub variance: Vec<[f32; 3]>,
    /// Samples per pixel of the film (0: not known). With one, `variance` holds nothing.
    pub spp: u32,
}

/// Sums over one pixel's samples, in f64 so that thousands of samples lose nothing.
#[derive(Debug, Clone, Copy, Default)]
pub struct PixelSums {
    colour: glam::DVec3,
    colour_sq: glam::DVec3,
    albedo: glam::DVec3,
    normal: glam::DVec3,
    distance: f64,
    count: u32,
}

/// One pixel's features, as stored in [`Features`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PixelFeatures {
    pub albedo: [f32; 3],
    pub normal: [f32; 3],
    pub distance: f32,
    pub variance: [f32; 3],
}

impl PixelSums {
    pub fn add(&mut self, colour: Vec3A, path: &PathFeatures) {
        let c = colour.as_dvec3();
        self.colour += c;
        self.colour_sq += c * c;
        self.albedo += path.albedo.as_dvec3();
        self.normal += path.normal.as_dvec3();
        self.distance += f64::from(path.distance);
        self.count += 1;
    }

    pub fn finish(&self) -> PixelFeatures {
        let n = f64::from(self.count.max(1));
        let mean = self.colour / n;
        // Unbiased sample variance, divided by n: the variance of the mean.
        let var = if self.count > 1 {
            ((self.colour_sq - mean * mean * n) / (n - 1.0)).max(glam::DVec3::ZERO) / n
        } else {
            glam::DVec3::ZERO
        };
        let f = |v: glam::DVec3| (v / n).as_vec3().to_array();
        PixelFeatures {
            albedo: f(self.albedo),
            normal: f(self.normal),
            distance: (self.distance / n) as f32,
            variance: var.as_vec3().to_array(),
        }
    }
}

impl Features {
    /// Empty images of `width` × `height`.
    pub fn new(width: u32, height: u32) -> Features {
        let n = (width * height) as usize;
        Features {
            width,
            height,
            albedo: vec![[0.0; 3]; n],
            normal: vec![[0.0; 3]; n],
            distance: vec![0.0; n],
            variance: vec![[0.0; 3]; n],
            spp: 0,
        }
    }

    pub fn set(&mut self, i: usize, p: &PixelFeatures) {
        self.albedo[i] = p.albedo;
        self.normal[i] = p.normal;
        self.distance[i] = p.distance;
        self.variance[i] = p.variance;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pixel_variance_is_the_variance_of_the_mean() {
        // Samples 0, 1, 2, 3: mean 1.5, sample variance 5/3, variance of the mean 5/12.
        let mut sums = PixelSums::default();
        for v in [0.0, 1.0, 2.0, 3.0] {
            sums.add(Vec3A::splat(v), &PathFeatures::default());
        }
        let p = sums.finish();
        for c in p.variance {
            assert!((c - 5.0 / 12.0).abs() < 1e-6, "{c}");
        }
        assert_eq!(p.albedo, [1.0; 3]);
        assert_eq!(p.normal, [0.0; 3]);
    }

    #[test]
    fn conductor_albedo_is_normal_incidence_fresnel() {
        // eta 1.5, k 0: ((0.5)/(2.5))² = 0.04, the dielectric's F0.
        let b = Bsdf::Conductor {
            eta: Vec3A::splat(1.5),
            k: Vec3A::ZERO,
            alpha: 0.3,
            distribution: crate::scene::Distribution::Beckmann,
        };
        assert!((albedo(&b) - Vec3A::splat(0.04)).abs().max_element() < 1e-6);
    }
}
