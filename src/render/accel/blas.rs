//! Bottom level: one 8-wide BVH per triangle mesh, built once in the mesh's own coordinates, with
//! the watertight triangle test in its leaves. Moving a piece never touches it.

use glam::Vec3A;
use obvhs::aabb::Aabb;

use super::bvh8::{BoxRay, Bvh8};
use super::triangle::{LANES, Triangle8, TriangleHit, WatertightRay};
use crate::render::ray::gamma;
use crate::scene::TriMesh;

/// A BVH leaf: its triangles packed for the 8-wide test, and their indices in the source mesh.
#[derive(Debug, Clone)]
struct Leaf {
    triangles: Triangle8,
    source: [u32; LANES],
    /// Bit `lane` set for the lanes that hold a triangle.
    lanes: u32,
}

#[derive(Debug, Clone)]
pub struct Blas {
    bvh: Bvh8,
    leaves: Vec<Leaf>,
    /// The vertices and unit normal of lane `l` of leaf `i` at `LANES·i + l`, side by side, for
    /// the hit that is returned (a gather from a `Triangle8`'s lanes costs a dozen instructions
    /// per ray).
    hit_triangles: Vec<HitTriangle>,
    triangle_count: usize,
    pub bounds: (Vec3A, Vec3A),
}

/// What a hit returns of its triangle: one cache line.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
pub(super) struct HitTriangle {
    pub vertices: [Vec3A; 3],
    /// `(v₁ − v₀) × (v₂ − v₀)` normalized, worked out once at build time: the square root and
    /// division at the end of every closest-hit query were on its critical path.
    pub normal: Vec3A,
}

impl HitTriangle {
    /// The one place this normal is computed, so that every query that returns the triangle
    /// (the BLAS's, the crack lists') gives it bit for bit the same.
    pub fn new(vertices: [Vec3A; 3]) -> HitTriangle {
        let v = vertices;
        HitTriangle {
            vertices,
            normal: (v[1] - v[0]).cross(v[2] - v[0]).normalize(),
        }
    }

    pub fn hit(&self, hit: TriangleHit, triangle: u32) -> BlasHit {
        BlasHit {
            hit,
            triangle,
            vertices: self.vertices,
            normal: self.normal,
        }
    }
}

/// A hit in mesh coordinates: the source triangle, its vertices, its unit normal and where on it.
#[derive(Debug, Clone, Copy)]
pub struct BlasHit {
    pub hit: TriangleHit,
    pub triangle: u32,
    pub vertices: [Vec3A; 3],
    /// The winding's unit normal, `(v₁ − v₀) × (v₂ − v₀)` normalized (bit for bit).
    pub normal: Vec3A,
}

impl Blas {
    /// `None` for a mesh without triangles.
    pub fn new(mesh: &TriMesh) -> Option<Blas> {
        Blas::from_triangles(
            mesh.triangles
                .iter()
                .map(|t| t.map(|i| mesh.positions[i as usize].as_vec3a()))
                .collect(),
        )
    }

    /// A BLAS over triangles given by their vertices; hits report indices into `triangles`.
    pub fn from_triangles(triangles: Vec<[Vec3A; 3]>) -> Option<Blas> {
        if triangles.is_empty() {
            return None;
        }
        let boxes: Vec<Aabb> = triangles
            .iter()
            .map(|v| Aabb::new(v[0].min(v[1].min(v[2])), v[0].max(v[1].max(v[2]))))
            .collect();
        let bounds = boxes.iter().fold(
            (Vec3A::splat(f32::INFINITY), Vec3A::splat(f32::NEG_INFINITY)),
            |(lo, hi), b| (lo.min(b.min), hi.max(b.max)),
        );
        // The tree is built over boxes grown by a few ulps of their coordinates: a margin for the
        // box test that costs nothing, and the builder made a better tree from them on the
        // benchmark, whose axis-aligned walls have boxes of zero thickness (11 % fewer node visits
        // per ray, measured with the medium build).
        let grown: Vec<Aabb> = boxes
            .iter()
            .map(|b| {
                let slack = gamma(4) * b.min.abs().max(b.max.abs());
                Aabb::new(b.min - slack, b.max + slack)
            })
            .collect();
        let (bvh, leaf_triangles) = Bvh8::build(&grown)?;
        let hit_triangles = leaf_triangles
            .iter()
            .flat_map(|prims| {
                (0..LANES).map(|lane| {
                    HitTriangle::new(
                        prims
                            .get(lane)
                            .map_or([Vec3A::ZERO; 3], |&i| triangles[i as usize]),
                    )
                })
            })
            .collect();
        let leaves = leaf_triangles
            .iter()
            .map(|prims| {
                let mut source = [0; LANES];
                source[..prims.len()].copy_from_slice(prims);
                let tris: Vec<[Vec3A; 3]> = prims.iter().map(|&i| triangles[i as usize]).collect();
                Leaf {
                    triangles: Triangle8::new(&tris),
                    source,
                    lanes: (1 << prims.len()) - 1,
                }
            })
            .collect();
        Some(Blas {
            bvh,
            leaves,
            hit_triangles,
            triangle_count: triangles.len(),
            bounds,
        })
    }

    /// The triangles in their source order.
    pub fn source_triangles(&self) -> Vec<[Vec3A; 3]> {
        let mut out = vec![[Vec3A::ZERO; 3]; self.triangle_count];
        for leaf in &self.leaves {
            for lane in 0..leaf.lanes.count_ones() as usize {
                out[leaf.source[lane] as usize] = leaf.triangles.triangle(lane);
            }
        }
        out
    }

    /// The closest hit of `origin + t·dir` with `t` in `(0, t_max)`, leaving out hits for which
    /// `ignore(source triangle, t)` is true.
    #[inline]
    pub fn intersect(
        &self,
        origin: Vec3A,
        dir: Vec3A,
        t_max: f32,
        ignore: impl Fn(u32, f32) -> bool,
    ) -> Option<BlasHit> {
        self.intersect_recip(origin, dir, dir.recip(), t_max, ignore)
    }

    /// `intersect` given `inv_dir = dir.recip()`, for a caller that needs it too.
    #[inline]
    pub fn intersect_recip(
        &self,
        origin: Vec3A,
        dir: Vec3A,
        inv_dir: Vec3A,
        t_max: f32,
        ignore: impl Fn(u32, f32) -> bool,
    ) -> Option<BlasHit> {
        let wray = WatertightRay::with_recip(origin, dir, inv_dir);
        let mut best: Option<(TriangleHit, u32, usize)> = None;
        self.bvh.closest(
            &BoxRay::with_recip(origin, dir, inv_dir),
            t_max,
            |index, t_max| {
                let leaf = &self.leaves[index as usize];
                let hits = wray.intersect8(&leaf.triangles, leaf.lanes, t_max);
                let mut closer = None;
                let mut mask = hits.mask;
                while mask != 0 {
                    let lane = mask.trailing_zeros() as usize & (LANES - 1);
                    mask &= mask - 1;
                    let t = hits.t(lane);
                    if t <= closer.unwrap_or(t_max) && !ignore(leaf.source[lane], t) {
                        best = Some((hits.get(lane), index, lane));
                        closer = Some(t);
                    }
                }
                closer
            },
        )?;
        best.map(|(hit, index, lane)| {
            self.hit_triangles[LANES * index as usize + lane]
                .hit(hit, self.leaves[index as usize].source[lane])
        })
    }

    /// True when anything not ignored lies on `origin + t·dir` for `t` in `(0, t_max)`.
    #[inline]
    pub fn occluded(&self, origin: Vec3A, dir: Vec3A, t_max: f32, ignore: impl Fn(u32, f32) -> bool) -> bool {
        self.occluded_recip(origin, dir, dir.recip(), t_max, ignore)
    }

    /// `occluded` given `inv_dir = dir.recip()`.
    #[inline]
    pub fn occluded_recip(
        &self,
        origin: Vec3A,
        dir: Vec3A,
        inv_dir: Vec3A,
        t_max: f32,
        ignore: impl Fn(u32, f32) -> bool,
    ) -> bool {
        // Most shadow rays reach no leaf: the triangle test's set-up waits for the first.
        let mut wray = None;
        self.bvh
            .any(&BoxRay::with_recip(origin, dir, inv_dir), t_max, |index| {
                let leaf = &self.leaves[index as usize];
                let wray = wray.get_or_insert_with(|| watertight_ray(origin, dir, inv_dir));
                let hits = wray.intersect8(&leaf.triangles, leaf.lanes, t_max);
                let mut mask = hits.mask;
                while mask != 0 {
                    let lane = mask.trailing_zeros() as usize & (LANES - 1);
                    mask &= mask - 1;
                    if !ignore(leaf.source[lane], hits.t(lane)) {
                        return true;
                    }
                }
                false
            })
    }
}

/// `WatertightRay::with_recip` out of line, for shadow rays: most reach no leaf, and inlined,
/// part of the set-up (the dominant axis) was hoisted out of the first leaf visit into every ray.
#[inline(never)]
fn watertight_ray(origin: Vec3A, dir: Vec3A, inv_dir: Vec3A) -> WatertightRay {
    WatertightRay::with_recip(origin, dir, inv_dir)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::accel::test_util::random_point;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A bumpy grid of quads (triangles sharing edges and vertices) and loose triangles around it.
    fn mesh(rng: &mut ChaCha8Rng) -> (Vec<[Vec3A; 3]>, Vec<Vec3A>) {
        let n = 12;
        let grid: Vec<Vec3A> = (0..=n)
            .flat_map(|i| (0..=n).map(move |j| (i, j)))
            .map(|(i, j)| Vec3A::new(i as f32 - 6.0, j as f32 - 6.0, rng.random_range(-0.3..0.3)))
            .collect();
        let at = |i: usize, j: usize| grid[i * (n + 1) + j];
        let mut triangles = Vec::new();
        for i in 0..n {
            for j in 0..n {
                triangles.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
                triangles.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
            }
        }
        for _ in 0..200 {
            let c = random_point(rng, 6.0);
            triangles.push([c, c + random_point(rng, 0.5), c + random_point(rng, 0.5)]);
        }
        (triangles, grid)
    }

    /// The nearest hit over all triangles, tested one by one: (t, triangle).
    fn brute_force(triangles: &[[Vec3A; 3]], o: Vec3A, d: Vec3A, skip: Option<u32>) -> Option<(f32, u32)> {
        let ray = WatertightRay::new(o, d);
        (0..triangles.len() as u32)
            .filter(|&i| Some(i) != skip)
            .filter_map(|i| {
                ray.intersect(&triangles[i as usize], f32::INFINITY)
                    .map(|h| (h.t, i))
            })
            .min_by(|a, b| a.0.total_cmp(&b.0))
    }

    /// The 8-wide tree with 8-wide leaves finds what testing every triangle finds: the nearest
    /// distance, on a triangle at that distance, with the hit's own vertices; the next one when
    /// the nearest is ignored; and occlusion exactly when there is a hit.
    #[test]
    fn closest_and_occluded_match_testing_every_triangle() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let (triangles, grid) = mesh(&mut rng);
        let blas = Blas::from_triangles(triangles.clone()).unwrap();
        let mut hits = 0;
        for k in 0..3000 {
            let o = random_point(&mut rng, 8.0);
            // Every third ray is aimed exactly at a grid vertex.
            let d = if k % 3 == 0 {
                grid[rng.random_range(0..grid.len())] - o
            } else {
                random_point(&mut rng, 1.0)
            };
            let expected = brute_force(&triangles, o, d, None);
            let found = blas.intersect(o, d, f32::INFINITY, |_, _| false);
            assert_eq!(found.map(|h| h.hit.t), expected.map(|e| e.0), "ray {k}: {o} {d}");
            assert_eq!(
                blas.occluded(o, d, f32::INFINITY, |_, _| false),
                expected.is_some()
            );
            let Some(h) = found else { continue };
            hits += 1;
            let tri = h.triangle as usize;
            assert_eq!(h.vertices, triangles[tri]);
            let v = h.vertices;
            assert_eq!(h.normal, (v[1] - v[0]).cross(v[2] - v[0]).normalize());
            let alone = WatertightRay::new(o, d).intersect(&triangles[tri], f32::INFINITY);
            assert_eq!(alone.map(|a| a.t), Some(h.hit.t));
            let next = blas.intersect(o, d, f32::INFINITY, |t, _| t == h.triangle);
            let next_expected = brute_force(&triangles, o, d, Some(h.triangle));
            assert_eq!(
                next.map(|n| n.hit.t),
                next_expected.map(|e| e.0),
                "ray {k}, second hit"
            );
        }
        assert!(hits > 1000, "{hits} hits");
    }
}
