//! The shape each piece collides with: the convex hull of its vertices, in its body frame
//! (centre of mass at the origin, principal axes), so that the pose of the hull is the body's
//! (x, q_b).
//!
//! Voronoi cells are convex, so their hull is the piece itself. A non-convex piece (a melting
//! shape, an imported mesh) collides as its hull: it can rest on its hull's faces and its
//! hollows are not reached by other pieces.

use glam::{DQuat, DVec3};
use parry3d_f64::math::{Pose, Rotation, Vector};
use parry3d_f64::shape::ConvexPolyhedron;

use crate::sim::body::Body;

/// The convex hull of `body`'s vertices (body frame), or `None` for a flat or degenerate piece.
pub(crate) fn hull(body: &Body) -> Option<ConvexPolyhedron> {
    let points: Vec<Vector> = body.body_vertices().map(to_parry).collect();
    ConvexPolyhedron::from_convex_hull(&points)
}

/// The body's pose: body frame → world.
pub(crate) fn pose(body: &Body) -> Pose {
    let q: DQuat = body.q_body();
    Pose::from_parts(to_parry(body.position()), Rotation::from_xyzw(q.x, q.y, q.z, q.w))
}

/// parry's vector type (its own glam version) from ours.
pub(crate) fn to_parry(v: DVec3) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

/// Our vector type from parry's.
pub(crate) fn from_parry(v: Vector) -> DVec3 {
    DVec3::new(v.x, v.y, v.z)
}
