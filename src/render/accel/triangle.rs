//! Watertight ray/triangle intersection (Woop, Benthin & Wald 2013; pbrt-v4 §6.5.3).
//!
//! The triangle is moved into a frame where the ray runs along +z from the origin; the hit test is
//! then three 2D edge functions. An edge shared by two triangles gives exactly opposite values in
//! both (zeros are recomputed exactly in f64): a ray through a shared edge or vertex hits at
//! least one of the triangles, never slips between them. The hit distance is kept only when it is
//! provably positive given the rounding error.

use glam::{BVec4A, Vec3A, Vec4};

use crate::render::ray::gamma;

/// The per-ray part of the test (axis permutation and shear), computed once per ray and BLAS,
/// kept splatted across the four lanes so that a leaf test starts with its vertex loads.
#[derive(Debug, Clone, Copy)]
pub struct WatertightRay {
    /// The origin's coordinates, permuted like the axes (`o[2]` on the dominant axis).
    o: [Vec4; 3],
    /// The ray's dominant axis is `k[2]`; `k[0]`, `k[1]` follow it cyclically.
    k: [usize; 3],
    /// The shear that maps the direction onto +z: x += sx·z, y += sy·z, then z *= sz.
    sx: Vec4,
    sy: Vec4,
    sz: Vec4,
}

/// Up to four triangles side by side, tested against one ray at once (Embree's "triangle4"):
/// `v[vertex][axis]` holds that coordinate of the four triangles (lane = triangle). Unused lanes
/// are left out by the lane mask the tests take.
#[derive(Debug, Clone, Copy)]
pub struct Triangle4 {
    v: [[Vec4; 3]; 3],
}

impl Triangle4 {
    /// Packs up to four triangles (lane = position in `triangles`).
    pub fn new(triangles: &[[Vec3A; 3]]) -> Triangle4 {
        debug_assert!(triangles.len() <= 4);
        let mut v = [[[0.0; 4]; 3]; 3];
        for (lane, t) in triangles.iter().enumerate() {
            for (vertex, p) in t.iter().enumerate() {
                for axis in 0..3 {
                    v[vertex][axis][lane] = p[axis];
                }
            }
        }
        Triangle4 {
            v: v.map(|vertex| vertex.map(Vec4::from_array)),
        }
    }

    /// The vertices of triangle `lane`.
    pub fn triangle(&self, lane: usize) -> [Vec3A; 3] {
        self.v.map(|c| {
            Vec3A::new(
                c[0].to_array()[lane],
                c[1].to_array()[lane],
                c[2].to_array()[lane],
            )
        })
    }
}

/// Where a ray hit a triangle: parameter `t` and barycentrics of the three vertices.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TriangleHit {
    pub t: f32,
    pub b: [f32; 3],
}

/// The hits of one ray on a `Triangle4`: lane `l` hit when bit `l` of `mask` is set.
#[derive(Debug, Clone, Copy)]
pub struct Hits4 {
    pub mask: u32,
    t: [f32; 4],
    b: [[f32; 4]; 3],
}

impl Hits4 {
    pub fn get(&self, lane: usize) -> TriangleHit {
        TriangleHit {
            t: self.t[lane],
            b: [self.b[0][lane], self.b[1][lane], self.b[2][lane]],
        }
    }

    pub fn t(&self, lane: usize) -> f32 {
        self.t[lane]
    }
}

impl WatertightRay {
    pub fn new(origin: Vec3A, dir: Vec3A) -> WatertightRay {
        WatertightRay::with_recip(origin, dir, dir.recip())
    }

    /// The same given `inv_dir = dir.recip()`, which a box test of the same ray has computed:
    /// the shear then needs no division of its own.
    #[inline]
    pub fn with_recip(origin: Vec3A, dir: Vec3A, inv_dir: Vec3A) -> WatertightRay {
        let kz = dir.abs().max_position();
        // The two axes after kz, cyclically.
        let kx = if kz == 2 { 0 } else { kz + 1 };
        let ky = if kx == 2 { 0 } else { kx + 1 };
        let (dx, dy, inv_dz) = (dir[kx], dir[ky], inv_dir[kz]);
        WatertightRay {
            o: [origin[kx], origin[ky], origin[kz]].map(Vec4::splat),
            k: [kx, ky, kz],
            sx: Vec4::splat(-dx * inv_dz),
            sy: Vec4::splat(-dy * inv_dz),
            sz: Vec4::splat(inv_dz),
        }
    }

    /// The hit with `t` in `(0, t_max)` on one triangle, if any.
    pub fn intersect(&self, p: &[Vec3A; 3], t_max: f32) -> Option<TriangleHit> {
        let hits = self.intersect4(&Triangle4::new(&[*p]), 1, t_max);
        (hits.mask != 0).then(|| hits.get(0))
    }

    /// The hits with `t` in `(0, t_max)` on the lanes of `tris` set in `lanes`. Each lane is
    /// computed with the same operations as a lone triangle would be (lane-wise IEEE
    /// arithmetic), so watertightness holds across leaves.
    #[inline(always)]
    pub fn intersect4(&self, tris: &Triangle4, lanes: u32, t_max: f32) -> Hits4 {
        let [kx, ky, kz] = self.k.map(|k| k.min(2));
        let o = self.o;
        let (sx, sy, sz) = (self.sx, self.sy, self.sz);
        // Translate to the ray origin, permute so the ray's dominant axis is z, shear onto +z.
        let shear = |v: &[Vec4; 3]| {
            let dz = v[kz] - o[2];
            [(v[kx] - o[0]) + sx * dz, (v[ky] - o[1]) + sy * dz, dz * sz]
        };
        let q = [shear(&tris.v[0]), shear(&tris.v[1]), shear(&tris.v[2])];
        // In f32, a shared edge gives exactly opposite values in its two triangles (the same two
        // products, subtracted the other way round); only a zero is ambiguous, and then the exact
        // f64 products decide.
        let edge = |a: usize, b: usize| q[a][0] * q[b][1] - q[a][1] * q[b][0];
        let mut e = [edge(1, 2), edge(2, 0), edge(0, 1)];
        let zero = e[0].cmpeq(Vec4::ZERO) | e[1].cmpeq(Vec4::ZERO) | e[2].cmpeq(Vec4::ZERO);
        let mut exact = zero.bitmask() & lanes;
        if exact != 0 {
            let q = q.map(|v| v.map(|c| c.to_array()));
            let mut ea = e.map(|c| c.to_array());
            while exact != 0 {
                let lane = exact.trailing_zeros() as usize & 3;
                exact &= exact - 1;
                for (k, (a, b)) in [(1, 2), (2, 0), (0, 1)].into_iter().enumerate() {
                    let (qa, qb) = (&q[a], &q[b]);
                    ea[k][lane] = (qa[0][lane] as f64 * qb[1][lane] as f64
                        - qa[1][lane] as f64 * qb[0][lane] as f64) as f32;
                }
            }
            e = ea.map(Vec4::from_array);
        }
        let [e0, e1, e2] = e;
        let negative = e0.cmplt(Vec4::ZERO) | e1.cmplt(Vec4::ZERO) | e2.cmplt(Vec4::ZERO);
        let positive = e0.cmpgt(Vec4::ZERO) | e1.cmpgt(Vec4::ZERO) | e2.cmpgt(Vec4::ZERO);
        let det = e0 + e1 + e2;
        let inside = !(negative & positive) & det.cmpne(Vec4::ZERO);
        let mut hits = Hits4 {
            mask: inside.bitmask() & lanes,
            t: [0.0; 4],
            b: [[0.0; 4]; 3],
        };
        // Most leaves are missed outright: no need for distances then.
        if hits.mask == 0 {
            return hits;
        }
        let z = [q[0][2], q[1][2], q[2][2]];
        let t_scaled = e0 * z[0] + e1 * z[1] + e2 * z[2];
        let bound = Vec4::splat(t_max) * det;
        let det_negative = det.cmplt(Vec4::ZERO);
        let in_range = (det_negative & t_scaled.cmplt(Vec4::ZERO) & t_scaled.cmpge(bound))
            | (!det_negative & t_scaled.cmpgt(Vec4::ZERO) & t_scaled.cmple(bound));
        // A leaf's triangles met only behind the origin or beyond the closest hit so far (the far
        // side of a piece of ice) need no error bound.
        hits.mask &= in_range.bitmask();
        if hits.mask == 0 {
            return hits;
        }
        let inv_det = Vec4::ONE / det;
        let t = t_scaled * inv_det;

        // Reject t unless it is positive beyond its error bound (pbrt-v4 §6.8.4).
        let abs_max = |c: usize| q[0][c].abs().max(q[1][c].abs()).max(q[2][c].abs());
        let max_zt = z[0].abs().max(z[1].abs()).max(z[2].abs());
        let (max_xt, max_yt) = (abs_max(0), abs_max(1));
        let g = |n: i32| Vec4::splat(gamma(n));
        let delta_z = g(3) * max_zt;
        let delta_x = g(5) * (max_xt + max_zt);
        let delta_y = g(5) * (max_yt + max_zt);
        let delta_e = Vec4::splat(2.0) * (g(2) * max_xt * max_yt + delta_y * max_xt + delta_x * max_yt);
        let max_e = e0.abs().max(e1.abs()).max(e2.abs());
        let delta_t =
            Vec4::splat(3.0) * (g(3) * max_e * max_zt + delta_e * max_zt + delta_z * max_e) * inv_det.abs();
        let hit: BVec4A = t.cmpgt(delta_t);
        hits.mask &= hit.bitmask();
        hits.t = t.to_array();
        hits.b = [
            (e0 * inv_det).to_array(),
            (e1 * inv_det).to_array(),
            (e2 * inv_det).to_array(),
        ];
        hits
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

    /// The four lanes of a packed test give exactly what each triangle gives alone (so leaves
    /// of any size keep shared edges watertight), rays through shared vertices included.
    #[test]
    fn four_lanes_match_lone_triangles() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
        let mut p = || {
            Vec3A::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            )
        };
        let mut hits = 0;
        for i in 0..2000 {
            // A fan around a shared vertex, and a ray through that vertex or near it.
            let c = p();
            let ring = [p(), p(), p(), p()];
            let tris: Vec<[Vec3A; 3]> = (0..4).map(|k| [c, ring[k], ring[(k + 1) % 4]]).collect();
            let origin = p() * 3.0;
            let target = if i % 2 == 0 { c } else { c + 0.1 * p() };
            let ray = WatertightRay::new(origin, target - origin);
            let packed = ray.intersect4(&Triangle4::new(&tris), 0b1111, f32::INFINITY);
            for (lane, t) in tris.iter().enumerate() {
                let alone = ray.intersect4(&Triangle4::new(&[*t]), 1, f32::INFINITY);
                assert_eq!(packed.mask >> lane & 1, alone.mask, "lane {lane}");
                if alone.mask != 0 {
                    assert_eq!(packed.get(lane), alone.get(0));
                    hits += 1;
                }
            }
        }
        assert!(hits > 500, "{hits} hits");
    }
}
