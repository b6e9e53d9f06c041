//! Inside/outside and distance queries against a closed triangle mesh.
//!
//! Inside is decided by the generalised winding number (Jacobson et al. 2013): the solid angle
//! that the surface subtends at the query point, divided by 4π. It is 1 inside and 0 outside a
//! closed, outward-oriented mesh, and it degrades gracefully (to fractional values) near small
//! holes or overlaps, where a ray-parity test flips on a single bad crossing. Each triangle's solid
//! angle comes from the formula of Van Oosterom and Strackee (1983), which is stable for every
//! configuration (atan2 of a triple product and a sum of dot products).
//!
//! Distance to the surface is the minimum of exact point-to-triangle distances (the closest-point
//! case analysis of Ericson, "Real-Time Collision Detection", §5.1.5).

use std::f64::consts::PI;

use glam::{DMat4, DVec3};

use crate::scene::TriMesh;

/// A closed mesh placed in world space, ready for point queries.
#[derive(Debug, Clone)]
pub struct Solid {
    triangles: Vec<[DVec3; 3]>,
    lo: DVec3,
    hi: DVec3,
}

impl Solid {
    /// The mesh's triangles after `transform` (its node's world matrix). A transform that mirrors
    /// (negative determinant) flips the triangles back so that they stay outward facing.
    pub fn new(mesh: &TriMesh, transform: &DMat4) -> Solid {
        let mirrored = transform.determinant() < 0.0;
        let triangles: Vec<[DVec3; 3]> = mesh
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| transform.transform_point3(mesh.positions[i as usize]));
                if mirrored { [a, c, b] } else { [a, b, c] }
            })
            .collect();
        let (lo, hi) = triangles.iter().flatten().fold(
            (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
            |(lo, hi), &p| (lo.min(p), hi.max(p)),
        );
        Solid { triangles, lo, hi }
    }

    /// Axis-aligned bounds (lo, hi).
    pub fn bounds(&self) -> (DVec3, DVec3) {
        (self.lo, self.hi)
    }

    /// Generalised winding number of the surface around `p`: ≈1 inside, ≈0 outside.
    pub fn winding_number(&self, p: DVec3) -> f64 {
        let total: f64 = self
            .triangles
            .iter()
            .map(|&[a, b, c]| solid_angle(a - p, b - p, c - p))
            .sum();
        total / (4.0 * PI)
    }

    /// True when `p` is inside (winding number above one half). Points outside the bounding box
    /// are rejected without summing.
    pub fn contains(&self, p: DVec3) -> bool {
        p.cmpge(self.lo).all() && p.cmple(self.hi).all() && self.winding_number(p) > 0.5
    }

    /// Unsigned distance from `p` to the nearest point of the surface.
    pub fn distance_to_surface(&self, p: DVec3) -> f64 {
        self.triangles
            .iter()
            .map(|&[a, b, c]| (closest_point_on_triangle(p, a, b, c) - p).length_squared())
            .fold(f64::INFINITY, f64::min)
            .sqrt()
    }
}

/// Signed solid angle of triangle (a, b, c) seen from the origin (Van Oosterom & Strackee):
/// tan(Ω/2) = a·(b×c) / (|a||b||c| + (a·b)|c| + (a·c)|b| + (b·c)|a|).
fn solid_angle(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let (la, lb, lc) = (a.length(), b.length(), c.length());
    let numerator = a.dot(b.cross(c));
    let denominator = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
    2.0 * numerator.atan2(denominator)
}

/// The point of triangle (a, b, c) closest to `p`, by the Voronoi regions of its vertices, edges
/// and face (Ericson §5.1.5). Degenerate triangles fall through to an edge or vertex region.
pub fn closest_point_on_triangle(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = va + vb + vc;
    if denom.abs() < f64::MIN_POSITIVE {
        // Collinear vertices that passed every region test: the nearest vertex will do.
        return [a, b, c]
            .into_iter()
            .min_by(|x, y| (*x - p).length_squared().total_cmp(&(*y - p).length_squared()))
            .unwrap_or(a);
    }
    let v = vb / denom;
    let w = vc / denom;
    a + ab * v + ac * w
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::box_mesh;

    #[test]
    fn winding_number_is_one_inside_and_zero_outside_a_box() {
        let s = Solid::new(&box_mesh(DVec3::ZERO, DVec3::ONE), &DMat4::IDENTITY);
        assert!((s.winding_number(DVec3::splat(0.5)) - 1.0).abs() < 1e-12);
        assert!((s.winding_number(DVec3::new(0.01, 0.99, 0.5)) - 1.0).abs() < 1e-9);
        assert!(s.winding_number(DVec3::new(1.5, 0.5, 0.5)).abs() < 1e-12);
        assert!(s.contains(DVec3::new(0.999, 0.001, 0.5)));
        assert!(!s.contains(DVec3::new(1.001, 0.5, 0.5)));
    }

    #[test]
    fn mirroring_transform_keeps_inside_inside() {
        let m = DMat4::from_scale(DVec3::new(-2.0, 1.0, 1.0));
        let s = Solid::new(&box_mesh(DVec3::ZERO, DVec3::ONE), &m);
        assert!((s.winding_number(DVec3::new(-1.0, 0.5, 0.5)) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn distance_covers_face_edge_and_vertex_regions() {
        let s = Solid::new(&box_mesh(DVec3::ZERO, DVec3::ONE), &DMat4::IDENTITY);
        // Inside: nearest face.
        assert!((s.distance_to_surface(DVec3::new(0.2, 0.5, 0.5)) - 0.2).abs() < 1e-12);
        // Outside beside an edge: distance to the edge.
        let d = s.distance_to_surface(DVec3::new(2.0, 2.0, 0.5));
        assert!((d - 2f64.sqrt()).abs() < 1e-12, "{d}");
        // Outside beside a corner.
        let d = s.distance_to_surface(DVec3::splat(2.0));
        assert!((d - 3f64.sqrt()).abs() < 1e-12, "{d}");
    }
}
