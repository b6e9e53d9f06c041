//! Watertight ray/triangle intersection (Woop, Benthin & Wald 2013; pbrt-v4 §6.5.3).
//!
//! The triangle is moved into a frame where the ray runs along +z from the origin; the hit test is
//! then three 2D edge functions. An edge shared by two triangles gives exactly opposite values in
//! both (zeros are recomputed exactly in f64): a ray through a shared edge or vertex hits at
//! least one of the triangles, never slips between them. The hit distance is kept only when it is
//! provably positive given the rounding error. Up to eight triangles are tested at once, one to a
//! lane.

use glam::Vec3A;
use wide::{CmpEq, CmpGe, CmpGt, CmpLe, CmpLt, CmpNe, f32x8};

use crate::render::ray::gamma;

/// Triangles tested side by side: one to a lane of an 8-wide vector (an AVX register).
pub const LANES: usize = 8;

/// The per-ray part of the test (axis permutation and shear), computed once per ray and BLAS,
/// kept splatted across the lanes so that a leaf test starts with its vertex loads.
#[derive(Debug, Clone, Copy)]
pub struct WatertightRay {
    /// The origin's coordinates, permuted like the axes (`o[2]` on the dominant axis).
    o: [f32x8; 3],
    /// The ray's dominant axis is `k[2]`; `k[0]`, `k[1]` follow it cyclically.
    k: [usize; 3],
    /// The shear that maps the direction onto +z: x += sx·z, y += sy·z, then z *= sz.
    sx: f32x8,
    sy: f32x8,
    sz: f32x8,
}

/// Up to eight triangles side by side, tested against one ray at once (Embree's "triangle8"):
/// `v[vertex][axis]` holds that coordinate of the eight triangles (lane = triangle). Unused lanes
/// are left out by the lane mask the tests take.
#[derive(Debug, Clone, Copy)]
pub struct Triangle8 {
    v: [[f32x8; 3]; 3],
}

impl Triangle8 {
    /// Packs up to eight triangles (lane = position in `triangles`).
    pub fn new(triangles: &[[Vec3A; 3]]) -> Triangle8 {
        debug_assert!(triangles.len() <= LANES);
        let mut v = [[[0.0; LANES]; 3]; 3];
        for (lane, t) in triangles.iter().enumerate() {
            for (vertex, p) in t.iter().enumerate() {
                for axis in 0..3 {
                    v[vertex][axis][lane] = p[axis];
                }
            }
        }
        Triangle8 {
            v: v.map(|vertex| vertex.map(f32x8::new)),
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

/// The hits of one ray on a `Triangle8`: lane `l` hit when bit `l` of `mask` is set.
#[derive(Debug, Clone, Copy)]
pub struct Hits8 {
    pub mask: u32,
    t: [f32; LANES],
    b: [[f32; LANES]; 3],
}

impl Hits8 {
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

/// The lanes where `v` is true (all bits set), as bits 0..8.
#[inline(always)]
fn bits(v: f32x8) -> u32 {
    v.move_mask() as u32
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
        // Coordinates picked by index from four-entry arrays (indices masked to 0..4): a load
        // each, where indexing a `Vec3A` is a chain of branches per pick.
        let (o, d, inv) = (
            origin.extend(0.0).to_array(),
            dir.extend(0.0).to_array(),
            inv_dir.extend(0.0).to_array(),
        );
        let (dx, dy, inv_dz) = (d[kx & 3], d[ky & 3], inv[kz & 3]);
        WatertightRay {
            o: [o[kx & 3], o[ky & 3], o[kz & 3]].map(f32x8::splat),
            k: [kx, ky, kz],
            sx: f32x8::splat(-dx * inv_dz),
            sy: f32x8::splat(-dy * inv_dz),
            sz: f32x8::splat(inv_dz),
        }
    }

    /// The hit with `t` in `(0, t_max)` on one triangle, if any.
    pub fn intersect(&self, p: &[Vec3A; 3], t_max: f32) -> Option<TriangleHit> {
        let hits = self.intersect8(&Triangle8::new(&[*p]), 1, t_max);
        (hits.mask != 0).then(|| hits.get(0))
    }

    /// The hits with `t` in `(0, t_max)` on the lanes of `tris` set in `lanes`. Each lane is
    /// computed with the same operations as a lone triangle would be (lane-wise IEEE
    /// arithmetic), so watertightness holds across leaves.
    #[inline(always)]
    pub fn intersect8(&self, tris: &Triangle8, lanes: u32, t_max: f32) -> Hits8 {
        let [kx, ky, kz] = self.k.map(|k| k.min(2));
        let o = self.o;
        let (sx, sy, sz) = (self.sx, self.sy, self.sz);
        let zero = f32x8::ZERO;
        // Translate to the ray origin, permute so the ray's dominant axis is z, shear onto +z.
        let shear = |v: &[f32x8; 3]| {
            let dz = v[kz] - o[2];
            [(v[kx] - o[0]) + sx * dz, (v[ky] - o[1]) + sy * dz, dz * sz]
        };
        let q = [shear(&tris.v[0]), shear(&tris.v[1]), shear(&tris.v[2])];
        // In f32, a shared edge gives exactly opposite values in its two triangles (the same two
        // products, subtracted the other way round); only a zero is ambiguous, and then the exact
        // f64 products decide.
        let edge = |a: usize, b: usize| q[a][0] * q[b][1] - q[a][1] * q[b][0];
        let mut e = [edge(1, 2), edge(2, 0), edge(0, 1)];
        let on_edge = e[0].cmp_eq(zero) | e[1].cmp_eq(zero) | e[2].cmp_eq(zero);
        let mut exact = bits(on_edge) & lanes;
        if exact != 0 {
            let q = q.map(|v| v.map(|c| c.to_array()));
            let mut ea = e.map(|c| c.to_array());
            while exact != 0 {
                let lane = exact.trailing_zeros() as usize & (LANES - 1);
                exact &= exact - 1;
                for (k, (a, b)) in [(1, 2), (2, 0), (0, 1)].into_iter().enumerate() {
                    let (qa, qb) = (&q[a], &q[b]);
                    ea[k][lane] = (qa[0][lane] as f64 * qb[1][lane] as f64
                        - qa[1][lane] as f64 * qb[0][lane] as f64) as f32;
                }
            }
            e = ea.map(f32x8::new);
        }
        let [e0, e1, e2] = e;
        let negative = e0.cmp_lt(zero) | e1.cmp_lt(zero) | e2.cmp_lt(zero);
        let positive = e0.cmp_gt(zero) | e1.cmp_gt(zero) | e2.cmp_gt(zero);
        let det = e0 + e1 + e2;
        let inside = !(negative & positive) & det.cmp_ne(zero);
        let mut hits = Hits8 {
            mask: bits(inside) & lanes,
            t: [0.0; LANES],
            b: [[0.0; LANES]; 3],
        };
        // Most leaves are missed outright: no need for distances then.
        if hits.mask == 0 {
            return hits;
        }
        let z = [q[0][2], q[1][2], q[2][2]];
        let t_scaled = e0 * z[0] + e1 * z[1] + e2 * z[2];
        let bound = f32x8::splat(t_max) * det;
        let det_negative = det.cmp_lt(zero);
        let in_range = (det_negative & t_scaled.cmp_lt(zero) & t_scaled.cmp_ge(bound))
            | (!det_negative & t_scaled.cmp_gt(zero) & t_scaled.cmp_le(bound));
        // A leaf's triangles met only behind the origin or beyond the closest hit so far (the far
        // side of a piece of ice) need no error bound.
        hits.mask &= bits(in_range);
        if hits.mask == 0 {
            return hits;
        }
        let inv_det = f32x8::ONE / det;
        let t = t_scaled * inv_det;

        // Reject t unless it is positive beyond its error bound (pbrt-v4 §6.8.4). (`fast_max` is
        // one maxps, as glam's `max`; the values are absolute values, never NaN for finite input.)
        let max3 = |a: f32x8, b: f32x8, c: f32x8| a.fast_max(b).fast_max(c);
        let abs_max = |c: usize| max3(q[0][c].abs(), q[1][c].abs(), q[2][c].abs());
        let max_zt = max3(z[0].abs(), z[1].abs(), z[2].abs());
        let (max_xt, max_yt) = (abs_max(0), abs_max(1));
        let g = |n: i32| f32x8::splat(gamma(n));
        let delta_z = g(3) * max_zt;
        let delta_x = g(5) * (max_xt + max_zt);
        let delta_y = g(5) * (max_yt + max_zt);
        let delta_e = f32x8::splat(2.0) * (g(2) * max_xt * max_yt + delta_y * max_xt + delta_x * max_yt);
        let max_e = max3(e0.abs(), e1.abs(), e2.abs());
        let delta_t =
            f32x8::splat(3.0) * (g(3) * max_e * max_zt + delta_e * max_zt + delta_z * max_e) * inv_det.abs();
        hits.mask &= bits(t.cmp_gt(delta_t));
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

    /// The lanes of a packed test give exactly what each triangle gives alone (so leaves of any
    /// size keep shared edges watertight), rays through shared vertices included.
    #[test]
    fn packed_lanes_match_lone_triangles() {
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
            let ring: Vec<Vec3A> = (0..LANES).map(|_| p()).collect();
            let tris: Vec<[Vec3A; 3]> = (0..LANES).map(|k| [c, ring[k], ring[(k + 1) % LANES]]).collect();
            let origin = p() * 3.0;
            let target = if i % 2 == 0 { c } else { c + 0.1 * p() };
            let ray = WatertightRay::new(origin, target - origin);
            let packed = ray.intersect8(&Triangle8::new(&tris), 0xff, f32::INFINITY);
            for (lane, t) in tris.iter().enumerate() {
                let alone = ray.intersect8(&Triangle8::new(&[*t]), 1, f32::INFINITY);
                assert_eq!(packed.mask >> lane & 1, alone.mask, "lane {lane}");
                if alone.mask != 0 {
                    assert_eq!(packed.get(lane), alone.get(0));
                    hits += 1;
                }
            }
        }
        assert!(hits > 1000, "{hits} hits");
    }
}
