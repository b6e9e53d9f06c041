//! Watertight ray/triangle intersection (Woop, Benthin & Wald 2013; pbrt-v4 §6.5.3).
//!
//! The triangle is moved into a frame where the ray runs along +z from the origin; the hit test is
//! then three 2D edge functions. An edge shared by two triangles gives exactly opposite values in
//! both (zeros are recomputed exactly in f64): a ray through a shared edge or vertex hits at
//! least one of the triangles, never slips between them. The hit distance is kept only when it is
//! provably positive given the rounding error.

use glam::{Mat3A, Vec3A};

use crate::render::ray::gamma;

/// The per-ray part of the test (axis permutation and shear), computed once per ray and BLAS.
#[derive(Debug, Clone, Copy)]
pub struct WatertightRay {
    origin: Vec3A,
    /// Permutes the ray's dominant axis to z and shears the ray onto +z: row x is
    /// e_kx + sx·e_kz, row y is e_ky + sy·e_kz, row z is e_kz (each entry is 0, 1 or s, so the
    /// product rounds exactly like the scalar formula).
    shear: Mat3A,
    sz: f32,
}

/// Where a ray hit a triangle: parameter `t` and barycentrics of the three vertices.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TriangleHit {
    pub t: f32,
    pub b: [f32; 3],
}

impl WatertightRay {
    pub fn new(origin: Vec3A, dir: Vec3A) -> WatertightRay {
        let kz = dir.abs().max_position();
        let kx = (kz + 1) % 3;
        let ky = (kx + 1) % 3;
        let (dx, dy, dz) = (dir[kx], dir[ky], dir[kz]);
        let (sx, sy) = (-dx / dz, -dy / dz);
        let unit = |k: usize| Vec3A::AXES[k];
        let rows = Mat3A::from_cols(unit(kx) + sx * unit(kz), unit(ky) + sy * unit(kz), unit(kz));
        WatertightRay {
            origin,
            shear: rows.transpose(),
            sz: 1.0 / dz,
        }
    }

    /// The hit with `t` in `(0, t_max)`, if any.
    #[inline]
    pub fn intersect(&self, p: &[Vec3A; 3], t_max: f32) -> Option<TriangleHit> {
        // Translate to the ray origin, permute so the ray's dominant axis is z, shear onto +z.
        let shear = |v: Vec3A| self.shear * (v - self.origin);
        let q = [shear(p[0]), shear(p[1]), shear(p[2])];
        // In f32, a shared edge gives exactly opposite values in its two triangles (the same two
        // products, subtracted the other way round); only a zero is ambiguous, and then the exact
        // f64 products decide.
        let edge = |a: Vec3A, b: Vec3A| a.x * b.y - a.y * b.x;
        let edge_exact = |a: Vec3A, b: Vec3A| (a.x as f64 * b.y as f64 - a.y as f64 * b.x as f64) as f32;
        let (mut e0, mut e1, mut e2) = (edge(q[1], q[2]), edge(q[2], q[0]), edge(q[0], q[1]));
        if e0 == 0.0 || e1 == 0.0 || e2 == 0.0 {
            (e0, e1, e2) = (
                edge_exact(q[1], q[2]),
                edge_exact(q[2], q[0]),
                edge_exact(q[0], q[1]),
            );
        }
        if (e0 < 0.0 || e1 < 0.0 || e2 < 0.0) && (e0 > 0.0 || e1 > 0.0 || e2 > 0.0) {
            return None;
        }
        let det = e0 + e1 + e2;
        if det == 0.0 {
            return None;
        }
        let z = [q[0].z * self.sz, q[1].z * self.sz, q[2].z * self.sz];
        let t_scaled = e0 * z[0] + e1 * z[1] + e2 * z[2];
        if det < 0.0 && (t_scaled >= 0.0 || t_scaled < t_max * det) {
            return None;
        }
        if det > 0.0 && (t_scaled <= 0.0 || t_scaled > t_max * det) {
            return None;
        }
        let inv_det = 1.0 / det;
        let t = t_scaled * inv_det;

        // Reject t unless it is positive beyond its error bound (pbrt-v4 §6.8.4).
        let max_zt = z[0].abs().max(z[1].abs()).max(z[2].abs());
        let max_xt = q[0].x.abs().max(q[1].x.abs()).max(q[2].x.abs());
        let max_yt = q[0].y.abs().max(q[1].y.abs()).max(q[2].y.abs());
        let delta_z = gamma(3) * max_zt;
        let delta_x = gamma(5) * (max_xt + max_zt);
        let delta_y = gamma(5) * (max_yt + max_zt);
        let delta_e = 2.0 * (gamma(2) * max_xt * max_yt + delta_y * max_xt + delta_x * max_yt);
        let max_e = e0.abs().max(e1.abs()).max(e2.abs());
        let delta_t = 3.0 * (gamma(3) * max_e * max_zt + delta_e * max_zt + delta_z * max_e) * inv_det.abs();
        if t <= delta_t {
            return None;
        }
        Some(TriangleHit {
            t,
            b: [e0 * inv_det, e1 * inv_det, e2 * inv_det],
        })
    }
}

/// The hit point from barycentrics and its conservative per-axis error bound (pbrt-v4 eq. 6.31).
pub fn hit_point(p: &[Vec3A; 3], b: [f32; 3]) -> (Vec3A, Vec3A) {
    let point = b[0] * p[0] + b[1] * p[1] + b[2] * p[2];
    let abs_sum = (b[0] * p[0]).abs() + (b[1] * p[1]).abs() + (b[2] * p[2]).abs();
    (point, gamma(7) * abs_sum)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri() -> [Vec3A; 3] {
        [
            Vec3A::new(0.0, 0.0, 0.0),
            Vec3A::new(1.0, 0.0, 0.0),
            Vec3A::new(0.0, 1.0, 0.0),
        ]
    }

    #[test]
    fn hits_inside_with_the_right_t_and_barycentrics() {
        let r = WatertightRay::new(Vec3A::new(0.25, 0.25, 2.0), Vec3A::new(0.0, 0.0, -1.0));
        let h = r.intersect(&tri(), f32::INFINITY).unwrap();
        assert!((h.t - 2.0).abs() < 1e-6);
        assert!((h.b[0] - 0.5).abs() < 1e-6 && (h.b[1] - 0.25).abs() < 1e-6);
        let (p, err) = hit_point(&tri(), h.b);
        assert!((p - Vec3A::new(0.25, 0.25, 0.0)).abs().max_element() <= err.max_element() + 1e-7);
    }

    #[test]
    fn misses_outside_behind_and_beyond_t_max() {
        let down = Vec3A::new(0.0, 0.0, -1.0);
        assert!(
            WatertightRay::new(Vec3A::new(0.8, 0.8, 2.0), down)
                .intersect(&tri(), 10.0)
                .is_none()
        );
        assert!(
            WatertightRay::new(Vec3A::new(0.2, 0.2, -1.0), down)
                .intersect(&tri(), 10.0)
                .is_none()
        );
        assert!(
            WatertightRay::new(Vec3A::new(0.2, 0.2, 2.0), down)
                .intersect(&tri(), 1.5)
                .is_none()
        );
    }
}
