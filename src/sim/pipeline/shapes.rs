//! The shape each piece collides with: the convex hull of its vertices, in its body frame
//! (centre of mass at the origin, principal axes), so that the pose of the hull is the body's
//! (x, q_b).
//!
//! Voronoi cells are convex, so their hull is the piece itself. A non-convex piece (a melting
//! shape, an imported mesh) collides as its hull: it can rest on its hull's faces and its
//! hollows are not reached by other pieces.

use glam::{DMat3, DVec3};

use super::polytope::Polytope;
use crate::sim::body::Body;

/// The convex hull of `body`'s vertices (body frame), or `None` for a flat or degenerate piece.
pub(crate) fn hull(body: &Body) -> Option<Polytope> {
    let points: Vec<DVec3> = body.body_vertices().collect();
    Polytope::from_points(&points)
}

/// The body's pose: body frame → world (rotation, then the centre of mass).
pub(crate) fn pose(body: &Body) -> (DMat3, DVec3) {
    (body.rotation(), body.position())
}
