//! Analytic spheres (air bubbles, the course scenes' balls): exact, and far cheaper than a
//! tessellation. The quadratic is solved in f64 from f32 inputs, which makes the roots accurate to
//! far below the ray-offset distance, so a ray leaving a sphere never re-hits it at t ≈ 0.

use glam::{DVec3, Vec3A};

use crate::render::ray::gamma;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    pub center: Vec3A,
    pub radius: f32,
}

/// A sphere hit: parameter, point, its error bound and the outward unit normal.
#[derive(Debug, Clone, Copy)]
pub struct SphereHit {
    pub t: f32,
    pub p: Vec3A,
    pub p_error: Vec3A,
    pub n: Vec3A,
}

impl Sphere {
    pub fn bounds(&self) -> (Vec3A, Vec3A) {
        (self.center - self.radius, self.center + self.radius)
    }

    /// The closest root of |o + t·d − c| = r with `t` in `(0, t_max)`.
    pub fn intersect_t(&self, origin: Vec3A, dir: Vec3A, t_max: f32) -> Option<f32> {
        let o = origin.as_dvec3() - self.center.as_dvec3();
        let d = dir.as_dvec3();
        let r = self.radius as f64;
        let a = d.length_squared();
        let b = o.dot(d);
        // Hearn & Baker's form of the discriminant: r² − |o − (o·d/|d|²) d|² avoids cancellation.
        let perp: DVec3 = o - (b / a) * d;
        let disc = r * r - perp.length_squared();
        if disc < 0.0 {
            return None;
        }
        let root = (a * disc).sqrt();
        // Numerically stable roots (q and c/q).
        let q = if b < 0.0 { -b + root } else { -b - root };
        let c = o.length_squared() - r * r;
        let (mut t0, mut t1) = (q / a, c / q);
        if t0 > t1 {
            std::mem::swap(&mut t0, &mut t1);
        }
        let t = if t0 > 0.0 { t0 } else { t1 };
        (t > 0.0 && t < t_max as f64 && t.is_finite()).then_some(t as f32)
    }

    /// The surface point at `t`, reprojected onto the sphere, with its error bound (pbrt-v4 §6.8.5).
    pub fn hit_at(&self, origin: Vec3A, dir: Vec3A, t: f32) -> SphereHit {
        let local = origin.as_dvec3() + t as f64 * dir.as_dvec3() - self.center.as_dvec3();
        let local = (local * (self.radius as f64 / local.length())).as_vec3a();
        let p = self.center + local;
        let p_error = gamma(5) * local.abs() + gamma(2) * (self.center.abs() + local.abs());
        SphereHit {
            t,
            p,
            p_error,
            n: (local / self.radius).normalize(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ray_from_outside_hits_the_near_side_and_from_inside_the_far_side() {
        let s = Sphere {
            center: Vec3A::new(0.0, 0.0, 5.0),
            radius: 1.0,
        };
        let t = s.intersect_t(Vec3A::ZERO, Vec3A::Z, f32::INFINITY).unwrap();
        assert!((t - 4.0).abs() < 1e-6);
        let t = s
            .intersect_t(Vec3A::new(0.0, 0.0, 5.0), Vec3A::Z, f32::INFINITY)
            .unwrap();
        assert!((t - 1.0).abs() < 1e-6);
        assert!(s.intersect_t(Vec3A::ZERO, -Vec3A::Z, f32::INFINITY).is_none());
        assert!(s.intersect_t(Vec3A::ZERO, Vec3A::Z, 3.9).is_none());
    }

    #[test]
    fn hit_point_lies_on_the_sphere_within_its_bound() {
        let s = Sphere {
            center: Vec3A::new(10.0, -3.0, 2.0),
            radius: 0.01,
        };
        let o = Vec3A::new(0.0, 0.0, 0.0);
        let d = (s.center + Vec3A::new(0.003, 0.002, 0.0) - o).normalize();
        let t = s.intersect_t(o, d, f32::INFINITY).unwrap();
        let h = s.hit_at(o, d, t);
        let r = (h.p.as_dvec3() - s.center.as_dvec3()).length();
        assert!((r - 0.01).abs() < h.p_error.max_element() as f64 * 2.0, "{r}");
        assert!(h.n.dot(d) < 0.0);
    }
}
