//! Bottom level: one obvhs CWBVH (compressed 8-wide BVH, Ylitie et al. 2017) per triangle mesh,
//! built once in the mesh's own coordinates. Moving a piece never touches it.

use std::time::Duration;

use glam::Vec3A;
use obvhs::{
    Boundable, BvhBuildParams, aabb::Aabb, cwbvh::CwBvh, cwbvh::builder::build_cwbvh, ray::Ray as BvhRay,
    ray::RayHit,
};

use super::triangle::{TriangleHit, WatertightRay};
use crate::scene::TriMesh;

/// A triangle's bounding box, widened by a few ulps of its coordinates: obvhs's box test is
/// not conservative under rounding, and a ray grazing a box that holds an edge must not cull it
/// (the triangle test decides, watertightly).
struct PaddedTriangle(Aabb);

impl PaddedTriangle {
    fn new(v: &[Vec3A; 3]) -> PaddedTriangle {
        let (lo, hi) = (v[0].min(v[1].min(v[2])), v[0].max(v[1].max(v[2])));
        let pad = 1e-6 * (lo.abs().max(hi.abs()) + (hi - lo)) + f32::MIN_POSITIVE;
        PaddedTriangle(Aabb::new(lo - pad, hi + pad))
    }
}

impl Boundable for PaddedTriangle {
    fn aabb(&self) -> Aabb {
        self.0
    }
}

pub struct Blas {
    bvh: CwBvh,
    /// Triangle vertices in the BVH's primitive order (no indirection while traversing).
    triangles: Vec<[Vec3A; 3]>,
    /// For each entry of `triangles`, its index in the source mesh.
    source_index: Vec<u32>,
    pub bounds: (Vec3A, Vec3A),
}

/// A hit in mesh coordinates: the source triangle, its vertices and where on it.
#[derive(Debug, Clone, Copy)]
pub struct BlasHit {
    pub hit: TriangleHit,
    pub triangle: u32,
    pub vertices: [Vec3A; 3],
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
        let padded: Vec<PaddedTriangle> = triangles.iter().map(PaddedTriangle::new).collect();
        let bvh = build_cwbvh(&padded, BvhBuildParams::medium_build(), &mut Duration::default());
        let (lo, hi) = padded.iter().fold(
            (Vec3A::splat(f32::INFINITY), Vec3A::splat(f32::NEG_INFINITY)),
            |(lo, hi), t| (lo.min(t.0.min), hi.max(t.0.max)),
        );
        let triangles = bvh
            .primitive_indices
            .iter()
            .map(|&i| triangles[i as usize])
            .collect();
        Some(Blas {
            source_index: bvh.primitive_indices.clone(),
            bvh,
            triangles,
            bounds: (lo, hi),
        })
    }

    /// The triangles in their source order.
    pub fn source_triangles(&self) -> Vec<[Vec3A; 3]> {
        let mut out = vec![[Vec3A::ZERO; 3]; self.triangles.len()];
        for (t, &i) in self.triangles.iter().zip(&self.source_index) {
            out[i as usize] = *t;
        }
        out
    }

    /// The closest hit of `origin + t·dir` with `t` in `(0, t_max)`.
    pub fn intersect(&self, origin: Vec3A, dir: Vec3A, t_max: f32) -> Option<BlasHit> {
        let wray = WatertightRay::new(origin, dir);
        let mut best: Option<(TriangleHit, usize)> = None;
        let mut hit = RayHit::none();
        self.bvh.ray_traverse(
            BvhRay::new(origin, dir, 0.0, t_max),
            &mut hit,
            |ray, id| match wray.intersect(&self.triangles[id], ray.tmax) {
                Some(h) => {
                    best = Some((h, id));
                    h.t
                }
                None => f32::INFINITY,
            },
        );
        best.map(|(hit, id)| BlasHit {
            hit,
            triangle: self.source_index[id],
            vertices: self.triangles[id],
        })
    }

    /// True when anything lies on `origin + t·dir` for `t` in `(0, t_max)`.
    pub fn occluded(&self, origin: Vec3A, dir: Vec3A, t_max: f32) -> bool {
        let wray = WatertightRay::new(origin, dir);
        !self
            .bvh
            .ray_traverse_miss(BvhRay::new(origin, dir, 0.0, t_max), |ray, id| {
                wray.intersect(&self.triangles[id], ray.tmax)
                    .map_or(f32::INFINITY, |h| h.t)
            })
    }
}
