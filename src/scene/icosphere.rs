//! A subdivided icosahedron: the tessellated stand-in written for an analytic sphere (a bubble),
//! so that Blender, which knows no analytic spheres, imports something of the right size.
//! icefall itself renders the analytic sphere.

use std::collections::HashMap;

use glam::DVec3;

use super::TriMesh;

/// A closed, outward-facing icosphere of the given radius centred on the origin: an icosahedron
/// whose triangles are split into four `subdivisions` times, every vertex pushed onto the sphere.
/// 0 gives 20 triangles, 1 gives 80, 2 gives 320.
pub fn icosphere(radius: f64, subdivisions: u32) -> TriMesh {
    let phi = (1.0 + 5f64.sqrt()) / 2.0;
    let mut positions: Vec<DVec3> = [
        (-1.0, phi, 0.0),
        (1.0, phi, 0.0),
        (-1.0, -phi, 0.0),
        (1.0, -phi, 0.0),
        (0.0, -1.0, phi),
        (0.0, 1.0, phi),
        (0.0, -1.0, -phi),
        (0.0, 1.0, -phi),
        (phi, 0.0, -1.0),
        (phi, 0.0, 1.0),
        (-phi, 0.0, -1.0),
        (-phi, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| DVec3::new(x, y, z).normalize())
    .collect();
    let mut triangles: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..subdivisions {
        let mut midpoint: HashMap<(u32, u32), u32> = HashMap::new();
        let mut mid = |a: u32, b: u32, positions: &mut Vec<DVec3>| -> u32 {
            *midpoint.entry((a.min(b), a.max(b))).or_insert_with(|| {
                let p = (positions[a as usize] + positions[b as usize]).normalize();
                positions.push(p);
                (positions.len() - 1) as u32
            })
        };
        let mut next = Vec::with_capacity(triangles.len() * 4);
        for [a, b, c] in triangles {
            let ab = mid(a, b, &mut positions);
            let bc = mid(b, c, &mut positions);
            let ca = mid(c, a, &mut positions);
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        triangles = next;
    }
    let n = triangles.len();
    TriMesh {
        positions: positions.into_iter().map(|p| p * radius).collect(),
        triangles,
        triangle_group: vec![0; n],
        groups: vec![String::new()],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Signed volume by the divergence theorem (positive for outward winding).
    fn volume(m: &TriMesh) -> f64 {
        m.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| m.positions[i as usize]);
                a.dot(b.cross(c)) / 6.0
            })
            .sum()
    }

    #[test]
    fn icosphere_is_closed_outward_on_the_sphere_and_approaches_its_volume() {
        let r = 0.01;
        let sphere = 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
        let mut last_error = f64::INFINITY;
        for s in 0..4 {
            let m = icosphere(r, s);
            assert!(m.is_closed(), "subdivisions {s}");
            assert_eq!(m.triangles.len(), 20 * 4usize.pow(s));
            assert!(m.positions.iter().all(|p| (p.length() - r).abs() < 1e-15));
            let v = volume(&m);
            // Inscribed polyhedron: smaller than the sphere, and closer with every subdivision.
            assert!(v > 0.0 && v < sphere);
            let error = (sphere - v) / sphere;
            assert!(error < last_error);
            last_error = error;
        }
        assert!(last_error < 0.01, "{last_error}");
    }
}
