//! Ray queries against the whole scene: a TLAS over instances, each a triangle mesh (a BLAS under
//! an affine transform), an analytic sphere or an area light's emitting shape.

pub mod blas;
pub mod bvh8;
pub mod crack;
pub mod tlas;
pub mod triangle;

#[cfg(test)]
mod test_util;

use glam::{Affine3A, Mat3A, Vec3A};

use self::{blas::Blas, crack::Cracks, tlas::Tlas, triangle::hit_point};
use crate::render::{lights::AreaEmitter, ray::gamma, sphere::Sphere};

/// What one instance is.
#[derive(Debug, Clone, Copy)]
pub enum Shape {
    /// `blas` indexes `Accel::blases`; `to_world` maps mesh to world coordinates.
    Mesh {
        blas: u32,
        to_world: Affine3A,
    },
    Sphere(Sphere),
    Area(AreaEmitter),
}

/// A mesh instance's transforms, precomputed once per frame.
#[derive(Debug, Clone, Copy)]
struct Placement {
    to_local: Affine3A,
    to_world: Affine3A,
    normal_to_world: Mat3A,
}

/// The mesh instances that did not move since the previous frame, merged into one world-space
/// BLAS: static scenery costs one BVH traversal, not one per wall. Rebuilt only when its
/// membership changes (e.g. the first frame the pieces move, or when a piece comes to rest).
struct StaticPart {
    blas: Blas,
    /// For each triangle of `blas`: (instance, source triangle).
    owner: Vec<(u32, u32)>,
    /// Members and the transforms they were merged with.
    members: Vec<(u32, Affine3A)>,
    /// Per shape, the index in `blas` of its first triangle (`u32::MAX` for a non-member): a
    /// member's triangles are merged in their source order.
    first: Vec<u32>,
    /// The crack faces among the triangles and what lies around them.
    cracks: Cracks,
}

/// The closest surface a ray met.
#[derive(Debug, Clone, Copy)]
pub struct Hit {
    pub t: f32,
    pub p: Vec3A,
    /// Conservative per-axis bound on the error of `p` (for ray offsetting).
    pub p_error: Vec3A,
    /// Unit geometric normal on the surface's front side (triangle winding, sphere outside, light face).
    pub n: Vec3A,
    pub instance: u32,
    /// The source triangle of a mesh (0 for other shapes).
    pub triangle: u32,
}

/// Surfaces a ray must not see: up to three instances, each for `t` up to its own bound (the
/// surface a crossing ray just left and a coincident one, as at a crack; or a whole instance).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Skip {
    pub entries: [(u32, f32); 3],
}

impl Skip {
    pub const NONE: Skip = Skip {
        entries: [(u32::MAX, 0.0); 3],
    };

    /// Whether nothing is left out (no entry names an instance): integer compares only.
    pub fn is_empty(&self) -> bool {
        self.entries.iter().all(|e| e.0 == u32::MAX)
    }

    /// Whether a hit on `instance` at `t` is left out.
    pub fn ignores(&self, instance: u32, t: f32) -> bool {
        self.entries.iter().any(|&(i, bound)| i == instance && t <= bound)
    }

    /// The lower bound on `t` for hits on `instance`.
    fn t_min(&self, instance: u32) -> f32 {
        self.entries
            .iter()
            .filter(|e| e.0 == instance)
            .map(|e| e.1)
            .fold(0.0, f32::max)
    }

    /// This skip plus `instance` up to `t`, in the first free entry (or replacing the last).
    pub fn with(mut self, instance: u32, t: f32) -> Skip {
        let slot = self.entries.iter().position(|e| e.0 == u32::MAX).unwrap_or(2);
        self.entries[slot] = (instance, t);
        self
    }
}

pub struct Accel {
    blases: Vec<Blas>,
    /// Each BLAS's triangles in source order, for merging static instances.
    blas_triangles: Vec<Vec<[Vec3A; 3]>>,
    shapes: Vec<Shape>,
    placements: Vec<Option<Placement>>,
    statics: Option<StaticPart>,
    /// The TLAS's leaves: indices of the shapes not in the static part. The static part is
    /// tested before the TLAS, outside it: a static scene then needs no TLAS at all, and in a
    /// moving one the static hit (walls, floor) shortens the ray before the pieces are visited.
    items: Vec<u32>,
    tlas: Tlas,
}

/// A ray in an instance's coordinates: origin, direction, `t_max`.
type LocalRay = (Vec3A, Vec3A, f32);

/// The closest TLAS hit of a closest-hit query before the surface point is worked out. The static
/// part's hit is kept apart (it is met first, and most rays end there): it is not moved into this
/// record and out again.
enum Candidate {
    Mesh(u32, blas::BlasHit),
    Analytic(u32),
}

impl Accel {
    pub fn new(blases: Vec<Blas>, shapes: Vec<Shape>) -> Accel {
        let blas_triangles = blases.iter().map(Blas::source_triangles).collect();
        let mut accel = Accel {
            blases,
            blas_triangles,
            shapes: Vec::new(),
            placements: Vec::new(),
            statics: None,
            items: Vec::new(),
            tlas: Tlas::default(),
        };
        accel.set_shapes(shapes);
        accel
    }

    pub fn shapes(&self) -> &[Shape] {
        &self.shapes
    }

    /// Half the diagonal of the world bounds of everything (0 for an empty scene).
    pub fn radius(&self) -> f32 {
        let statics = self.statics.as_ref().map(|s| s.blas.bounds);
        let bounds = match (self.tlas.bounds(), statics) {
            (Some(a), Some(b)) => Some((a.0.min(b.0), a.1.max(b.1))),
            (a, b) => a.or(b),
        };
        bounds.map_or(0.0, |(lo, hi)| 0.5 * (hi - lo).length())
    }

    /// Replaces the instances (new poses) and rebuilds the top level. Meshes whose transform did
    /// not change since the previous call (all of them on the first) form the static part.
    pub fn set_shapes(&mut self, shapes: Vec<Shape>) {
        let first = self.shapes.len() != shapes.len();
        let unchanged = |i: usize, s: &Shape| match (s, self.shapes.get(i)) {
            (Shape::Mesh { blas, to_world }, Some(Shape::Mesh { blas: b, to_world: w })) => {
                blas == b && to_world == w
            }
            _ => false,
        };
        let members: Vec<(u32, Affine3A)> = shapes
            .iter()
            .enumerate()
            .filter_map(|(i, s)| match s {
                Shape::Mesh { to_world, .. } if first || unchanged(i, s) => Some((i as u32, *to_world)),
                _ => None,
            })
            .collect();
        if self.statics.as_ref().map(|s| &s.members) != Some(&members) {
            self.statics = self.merge_static(&shapes, members);
        }
        let static_set: Vec<bool> = {
            let mut v = vec![false; shapes.len()];
            for &(i, _) in self.statics.iter().flat_map(|s| &s.members) {
                v[i as usize] = true;
            }
            v
        };
        self.placements = shapes
            .iter()
            .map(|s| match *s {
                Shape::Mesh { to_world, .. } => Some(Placement {
                    to_local: to_world.inverse(),
                    to_world,
                    normal_to_world: to_world.matrix3.inverse().transpose(),
                }),
                _ => None,
            })
            .collect();
        self.items = (0..shapes.len() as u32)
            .filter(|&i| !static_set[i as usize])
            .collect();
        let bounds: Vec<(Vec3A, Vec3A)> = self
            .items
            .iter()
            .map(|&i| self.world_bounds(&shapes[i as usize]))
            .collect();
        self.tlas = Tlas::build(&bounds);
        self.shapes = shapes;
    }

    fn merge_static(&self, shapes: &[Shape], members: Vec<(u32, Affine3A)>) -> Option<StaticPart> {
        let mut triangles = Vec::new();
        let mut owner = Vec::new();
        let mut first = vec![u32::MAX; shapes.len()];
        for &(i, to_world) in &members {
            let Shape::Mesh { blas, .. } = shapes[i as usize] else {
                continue;
            };
            first[i as usize] = owner.len() as u32;
            for (t, v) in self.blas_triangles[blas as usize].iter().enumerate() {
                triangles.push(v.map(|p| to_world.transform_point3a(p)));
                owner.push((i, t as u32));
            }
        }
        let instance: Vec<u32> = owner.iter().map(|o| o.0).collect();
        let cracks = Cracks::build(&triangles, &instance);
        Some(StaticPart {
            blas: Blas::from_triangles(triangles)?,
            owner,
            members,
            first,
            cracks,
        })
    }

    fn world_bounds(&self, shape: &Shape) -> (Vec3A, Vec3A) {
        match shape {
            Shape::Mesh { blas, to_world } => {
                let (lo, hi) = self.blases[*blas as usize].bounds;
                let centre = to_world.transform_point3a(0.5 * (lo + hi));
                let half = 0.5 * (hi - lo);
                let m = to_world.matrix3;
                let extent = m.x_axis.abs() * half.x + m.y_axis.abs() * half.y + m.z_axis.abs() * half.z;
                // Widen by the rounding of the transform itself.
                let slack = gamma(3) * (centre.abs() + extent);
                (centre - extent - slack, centre + extent + slack)
            }
            Shape::Sphere(s) => s.bounds(),
            Shape::Area(a) => a.bounds(),
        }
    }

    /// The ray in a mesh instance's own coordinates (same parameter t, so the same `t_max`).
    ///
    /// The origin is moved to the instance's own origin before the linear part is undone:
    /// `M⁻¹(o − T)` rather than `M⁻¹o − M⁻¹T`. For a ray leaving a surface of a small piece far
    /// from the world origin, `o − T` is exact (Sterbenz) and small, so the rounding is of the
    /// piece's size; the other form cancels two large terms and can lose more than the ray's
    /// offset, which lets it re-hit the surface it left.
    fn to_local(&self, i: u32, origin: Vec3A, dir: Vec3A, t_max: f32) -> LocalRay {
        let pl = self.placements[i as usize].as_ref().expect("mesh placement");
        (
            pl.to_local.matrix3 * (origin - pl.to_world.translation),
            pl.to_local.transform_vector3a(dir),
            t_max,
        )
    }

    /// The closest hit on mesh instance `item` (of BLAS `blas`) of `ray` (origin, direction and
    /// `t_max` in the instance's own coordinates). Kept out of line so the TLAS visit stays small
    /// for the other shapes (an area light, a bubble).
    #[inline(never)]
    fn intersect_instance(&self, item: u32, blas: u32, ray: LocalRay, skip: &Skip) -> Option<blas::BlasHit> {
        self.blases[blas as usize].intersect(ray.0, ray.1, ray.2, |_, t| skip.ignores(item, t))
    }

    /// Whether mesh instance `item` occludes `ray`; out of line like `intersect_instance`.
    #[inline(never)]
    fn occluded_instance(&self, item: u32, blas: u32, ray: LocalRay, skip: &Skip) -> bool {
        self.blases[blas as usize].occluded(ray.0, ray.1, ray.2, |_, t| skip.ignores(item, t))
    }

    /// The closest hit on TLAS item `item` of `ray` (world origin and direction) before `t_max`,
    /// recorded in `best`; its `t`.
    #[inline]
    fn visit_closest(
        &self,
        item: u32,
        (origin, dir): (Vec3A, Vec3A),
        t_max: f32,
        skip: &Skip,
        best: &mut Option<Candidate>,
    ) -> Option<f32> {
        let item = self.items[item as usize];
        let t = match &self.shapes[item as usize] {
            Shape::Mesh { blas, .. } => {
                let ray = self.to_local(item, origin, dir, t_max);
                let h = self.intersect_instance(item, *blas, ray, skip)?;
                *best = Some(Candidate::Mesh(item, h));
                return Some(h.hit.t);
            }
            Shape::Sphere(s) => s.intersect_t(origin, dir, skip.t_min(item), t_max)?,
            Shape::Area(a) => a.intersect_t(origin, dir, t_max)?,
        };
        *best = Some(Candidate::Analytic(item));
        Some(t)
    }

    /// Whether TLAS item `item` occludes `ray` (world origin and direction) before `t_max`.
    #[inline]
    fn visit_occluded(&self, item: u32, (origin, dir): (Vec3A, Vec3A), t_max: f32, skip: &Skip) -> bool {
        let item = self.items[item as usize];
        match &self.shapes[item as usize] {
            Shape::Mesh { blas, .. } => {
                self.occluded_instance(item, *blas, self.to_local(item, origin, dir, t_max), skip)
            }
            Shape::Sphere(s) => s.intersect_t(origin, dir, skip.t_min(item), t_max).is_some(),
            Shape::Area(a) => a.intersect_t(origin, dir, t_max).is_some(),
        }
    }

    /// The closest hit with `t` in `(0, t_max)`, apart from what `skip` leaves out.
    pub fn intersect(&self, origin: Vec3A, dir: Vec3A, t_max: f32, skip: &Skip) -> Option<Hit> {
        let mut t_max = t_max;
        let mut static_hit = None;
        // One division for the static part's box and triangle tests and the TLAS's boxes.
        let inv_dir = dir.recip();
        if let Some(statics) = &self.statics {
            // One instance of the traversal for both cases (the test runs only on hits).
            let none = skip.is_empty();
            let ignore = |tri: u32, t: f32| !none && skip.ignores(statics.owner[tri as usize].0, t);
            static_hit = statics.blas.intersect_recip(origin, dir, inv_dir, t_max, ignore);
            if let Some(h) = &static_hit {
                t_max = h.hit.t;
            }
        }
        let ray = (origin, dir);
        let mut best: Option<Candidate> = None;
        // A TLAS of one leaf (the area lights of a static scene) is visited in place: the same
        // instances in the same order as its traversal, without the call, and only when the ray
        // enters their box before the static hit.
        let t = match self.tlas.single_leaf(origin, inv_dir, t_max) {
            Some(leaf) => {
                let mut found = None;
                for &i in leaf {
                    if let Some(t) = self.visit_closest(i, ray, t_max, skip, &mut best) {
                        t_max = t;
                        found = Some(t);
                    }
                }
                found
            }
            None => self.tlas.closest(origin, dir, t_max, |i, t_max| {
                self.visit_closest(i, ray, t_max, skip, &mut best)
            }),
        };
        // Anything the TLAS found is closer than the static hit (its query ended there).
        let (t, best) = match (t, best) {
            (Some(t), Some(best)) => (t, best),
            _ => return static_hit.map(|h| self.static_hit(h)),
        };
        Some(match best {
            Candidate::Mesh(instance, h) => {
                let pl = self.placements[instance as usize]
                    .as_ref()
                    .expect("mesh placement");
                let v = h.vertices;
                let (p, err) = hit_point(&v, h.hit.b);
                let (p, p_error) = transform_point_with_error(&pl.to_world, p, err);
                let n = (pl.normal_to_world * (v[1] - v[0]).cross(v[2] - v[0])).normalize();
                Hit {
                    t,
                    p,
                    p_error,
                    n,
                    instance,
                    triangle: h.triangle,
                }
            }
            Candidate::Analytic(instance) => match &self.shapes[instance as usize] {
                Shape::Sphere(s) => {
                    let h = s.hit_at(origin, dir, t);
                    Hit {
                        t,
                        p: h.p,
                        p_error: h.p_error,
                        n: h.n,
                        instance,
                        triangle: 0,
                    }
                }
                Shape::Area(a) => {
                    let (p, p_error) = a.hit_at(origin, dir, t);
                    Hit {
                        t,
                        p,
                        p_error,
                        n: a.normal,
                        instance,
                        triangle: 0,
                    }
                }
                Shape::Mesh { .. } => unreachable!("mesh hits carry their triangle"),
            },
        })
    }

    /// The same answer as `intersect(origin, dir, t_max, skip)`, found without a traversal when
    /// the ray starts at `near` (instance and source triangle of a surface just met) on a crack
    /// face of the static part and meets something right there: the coincident face beyond a
    /// crack it crosses, or the face it leaves before the one it enters (see `crack`).
    #[inline]
    pub fn intersect_near(
        &self,
        near: (u32, u32),
        origin: Vec3A,
        dir: Vec3A,
        t_max: f32,
        skip: &Skip,
    ) -> Option<Hit> {
        match self.crack_hit(near, origin, dir, t_max, skip) {
            Some(hit) => Some(hit),
            None => self.intersect(origin, dir, t_max, skip),
        }
    }

    /// The static part and the index in it of an instance's source triangle, when the instance
    /// is a member.
    fn static_index(&self, (instance, triangle): (u32, u32)) -> Option<(&StaticPart, u32)> {
        let statics = self.statics.as_ref()?;
        let first = *statics.first.get(instance as usize)?;
        (first != u32::MAX).then_some((statics, first + triangle))
    }

    /// `intersect_near`'s answer from the triangles around `near`'s crack face, when they tell it.
    #[inline(never)]
    fn crack_hit(&self, near: (u32, u32), origin: Vec3A, dir: Vec3A, t_max: f32, skip: &Skip) -> Option<Hit> {
        let (statics, face) = self.static_index(near)?;
        let ignore = |tri: u32, t: f32| skip.ignores(statics.owner[tri as usize].0, t);
        let h = statics.cracks.closest(face, origin, dir, t_max, ignore)?;
        // Nothing of the top level may come closer: its bounds stay clear of the segment (the
        // segment's box grown well beyond rounding).
        if let Some((lo, hi)) = self.tlas.bounds() {
            let end = origin + h.hit.t * dir;
            let slack = Vec3A::splat(1e-4) * (Vec3A::ONE + origin.abs().max(end.abs()));
            let (a, b) = (origin.min(end) - slack, origin.max(end) + slack);
            if !(a.cmpgt(hi).any() || b.cmplt(lo).any()) {
                return None;
            }
        }
        Some(self.static_hit(h))
    }

    /// The surface point of a hit on the static part (world coordinates already).
    #[inline]
    fn static_hit(&self, h: blas::BlasHit) -> Hit {
        let (instance, triangle) = self.statics.as_ref().expect("static hit").owner[h.triangle as usize];
        let (p, p_error) = hit_point(&h.vertices, h.hit.b);
        Hit {
            t: h.hit.t,
            p,
            p_error,
            n: h.normal,
            instance,
            triangle,
        }
    }

    /// True when any surface that `skip` does not leave out lies on the ray for `t` in `(0, t_max)`.
    pub fn occluded(&self, origin: Vec3A, dir: Vec3A, t_max: f32, skip: &Skip) -> bool {
        let inv_dir = dir.recip();
        let static_hit = self.statics.as_ref().is_some_and(|s| {
            if skip.is_empty() {
                s.blas.occluded_recip(origin, dir, inv_dir, t_max, |_, _| false)
            } else {
                s.blas.occluded_recip(origin, dir, inv_dir, t_max, |tri, t| {
                    skip.ignores(s.owner[tri as usize].0, t)
                })
            }
        });
        if static_hit {
            return true;
        }
        let ray = (origin, dir);
        match self.tlas.single_leaf(origin, inv_dir, t_max) {
            Some(leaf) => leaf.iter().any(|&i| self.visit_occluded(i, ray, t_max, skip)),
            None => self
                .tlas
                .any(origin, dir, t_max, |i| self.visit_occluded(i, ray, t_max, skip)),
        }
    }
}

/// `m·p` and the bound on its error, given `p`'s own bound (pbrt-v4 §6.8.6).
pub fn transform_point_with_error(m: &Affine3A, p: Vec3A, err: Vec3A) -> (Vec3A, Vec3A) {
    let a = m.matrix3;
    let (ax, ay, az) = (a.x_axis.abs(), a.y_axis.abs(), a.z_axis.abs());
    let rounding = gamma(3) * (ax * p.x.abs() + ay * p.y.abs() + az * p.z.abs() + m.translation.abs());
    let carried = (gamma(3) + 1.0) * (ax * err.x + ay * err.y + az * err.z);
    (m.transform_point3a(p), rounding + carried)
}
