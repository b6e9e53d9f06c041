//! Ray queries against the whole scene: a TLAS over instances, each a triangle mesh (a BLAS under
//! an affine transform), an analytic sphere or an area light's emitting shape.

pub mod blas;
pub mod tlas;
pub mod triangle;

use glam::{Affine3A, Mat3A, Vec3A};

use self::{blas::Blas, tlas::Tlas, triangle::hit_point};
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
    to_world: Affine3A,
    to_local: Affine3A,
    normal_to_world: Mat3A,
    identity: bool,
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

pub struct Accel {
    blases: Vec<Blas>,
    shapes: Vec<Shape>,
    placements: Vec<Option<Placement>>,
    tlas: Tlas,
}

impl Accel {
    pub fn new(blases: Vec<Blas>, shapes: Vec<Shape>) -> Accel {
        let mut accel = Accel {
            blases,
            shapes: Vec::new(),
            placements: Vec::new(),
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
        self.tlas
            .bounds()
            .map_or(0.0, |(lo, hi)| 0.5 * (hi - lo).length())
    }

    /// Replaces the instances (new poses) and rebuilds only the top level.
    pub fn set_shapes(&mut self, shapes: Vec<Shape>) {
        self.placements = shapes
            .iter()
            .map(|s| match *s {
                Shape::Mesh { to_world, .. } => Some(Placement {
                    to_world,
                    to_local: to_world.inverse(),
                    normal_to_world: to_world.matrix3.inverse().transpose(),
                    identity: to_world == Affine3A::IDENTITY,
                }),
                _ => None,
            })
            .collect();
        let bounds: Vec<(Vec3A, Vec3A)> = shapes.iter().map(|s| self.world_bounds(s)).collect();
        self.tlas = Tlas::build(&bounds);
        self.shapes = shapes;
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

    /// The closest hit with `t` in `(0, t_max)`.
    pub fn intersect(&self, origin: Vec3A, dir: Vec3A, t_max: f32) -> Option<Hit> {
        let mut best: Option<(u32, Option<blas::BlasHit>)> = None;
        let t = self
            .tlas
            .closest(origin, dir, t_max, |i, t_max| match &self.shapes[i as usize] {
                Shape::Mesh { blas, .. } => {
                    let pl = self.placements[i as usize].as_ref().expect("mesh placement");
                    let (o, d) = if pl.identity {
                        (origin, dir)
                    } else {
                        (
                            pl.to_local.transform_point3a(origin),
                            pl.to_local.transform_vector3a(dir),
                        )
                    };
                    let h = self.blases[*blas as usize].intersect(o, d, t_max)?;
                    best = Some((i, Some(h)));
                    Some(h.hit.t)
                }
                Shape::Sphere(s) => {
                    let t = s.intersect_t(origin, dir, t_max)?;
                    best = Some((i, None));
                    Some(t)
                }
                Shape::Area(a) => {
                    let t = a.intersect_t(origin, dir, t_max)?;
                    best = Some((i, None));
                    Some(t)
                }
            })?;
        let (instance, mesh_hit) = best?;
        Some(match (&self.shapes[instance as usize], mesh_hit) {
            (Shape::Mesh { .. }, Some(h)) => {
                let pl = self.placements[instance as usize]
                    .as_ref()
                    .expect("mesh placement");
                let v = h.vertices;
                let (p, err) = hit_point(&v, h.hit.b);
                let n = (v[1] - v[0]).cross(v[2] - v[0]);
                let (p, p_error, n) = if pl.identity {
                    (p, err, n.normalize())
                } else {
                    let (p, e) = transform_point_with_error(&pl.to_world, p, err);
                    (p, e, (pl.normal_to_world * n).normalize())
                };
                Hit {
                    t,
                    p,
                    p_error,
                    n,
                    instance,
                    triangle: h.triangle,
                }
            }
            (Shape::Sphere(s), _) => {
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
            (Shape::Area(a), _) => {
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
            (Shape::Mesh { .. }, None) => unreachable!("mesh hits carry their triangle"),
        })
    }

    /// True when any surface lies on the ray for `t` in `(0, t_max)`.
    pub fn occluded(&self, origin: Vec3A, dir: Vec3A, t_max: f32) -> bool {
        self.tlas
            .any(origin, dir, t_max, |i| match &self.shapes[i as usize] {
                Shape::Mesh { blas, .. } => {
                    let pl = self.placements[i as usize].as_ref().expect("mesh placement");
                    let (o, d) = if pl.identity {
                        (origin, dir)
                    } else {
                        (
                            pl.to_local.transform_point3a(origin),
                            pl.to_local.transform_vector3a(dir),
                        )
                    };
                    self.blases[*blas as usize].occluded(o, d, t_max)
                }
                Shape::Sphere(s) => s.intersect_t(origin, dir, t_max).is_some(),
                Shape::Area(a) => a.intersect_t(origin, dir, t_max).is_some(),
            })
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
