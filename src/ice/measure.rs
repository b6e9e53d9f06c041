//! Volume and centroid of a closed triangle mesh, by the divergence theorem.
//!
//! Each triangle (a, b, c) and a reference point o span a tetrahedron of signed volume
//! (a−o)·((b−o)×(c−o))/6; over a closed, outward-oriented mesh the signed volumes add up to the
//! enclosed volume whatever o is, and their volume-weighted centroids to the solid's centroid.
//! The reference point is taken near the mesh (its first vertex) so that a mesh far from the
//! origin keeps its digits.

use glam::DVec3;

use crate::scene::TriMesh;

/// Enclosed volume and centroid of a closed mesh; positive volume for outward-facing triangles.
/// Returns `(0, first vertex)` for a mesh that encloses no volume.
pub fn volume_and_centroid(mesh: &TriMesh) -> (f64, DVec3) {
    let Some(&o) = mesh.positions.first() else {
        return (0.0, DVec3::ZERO);
    };
    let mut volume = 0.0;
    let mut moment = DVec3::ZERO;
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|i| mesh.positions[i as usize] - o);
        let v = a.dot(b.cross(c)) / 6.0;
        volume += v;
        moment += v * (a + b + c) / 4.0;
    }
    if volume == 0.0 {
        return (0.0, o);
    }
    (volume, o + moment / volume)
}

/// Enclosed volume of a closed mesh (see [`volume_and_centroid`]).
pub fn volume(mesh: &TriMesh) -> f64 {
    volume_and_centroid(mesh).0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::box_mesh;

    #[test]
    fn box_far_from_origin_has_exact_volume_and_centre() {
        let lo = DVec3::new(1.0e6, -2.0e6, 3.0e5);
        let m = box_mesh(lo, lo + DVec3::new(1.0, 2.0, 3.0));
        let (v, c) = volume_and_centroid(&m);
        assert!((v - 6.0).abs() < 1e-9, "{v}");
        assert!((c - (lo + DVec3::new(0.5, 1.0, 1.5))).length() < 1e-9, "{c}");
    }
}
