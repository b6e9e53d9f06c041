//! A subdivided icosahedron: the tessellated stand-in written for an analytic sphere, so that
//! Blender (which knows no analytic spheres) shows something of the right size.

use std::collections::HashMap;

use glam::DVec3;

use crate::scene::TriMesh;

/// An icosphere of the given radius centred on the origin: an icosahedron whose triangles are
/// split in four `level` times, every vertex pushed out onto the sphere. Closed, outward facing,
/// 20·4^level triangles in one group named `symbol`.
pub fn icosphere(radius: f64, level: u32, symbol: &str) -> TriMesh {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut positions: Vec<DVec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .into_iter()
    .map(|(x, y, z)| DVec3::new(x, y, z).normalize())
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
    for _ in 0..level {
        let mut midpoints: HashMap<(u32, u32), u32> = HashMap::new();
        let mut mid = |a: u32, b: u32, positions: &mut Vec<DVec3>| {
            *midpoints.entry((a.min(b), a.max(b))).or_insert_with(|| {
                positions.push((positions[a as usize] + positions[b as usize]).normalize());
                (positions.len() - 1) as u32
            })
        };
        triangles = triangles
            .iter()
            .flat_map(|&[a, b, c]| {
                let ab = mid(a, b, &mut positions);
                let bc = mid(b, c, &mut positions);
                let ca = mid(c, a, &mut positions);
                [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
            })
            .collect();
    }
    TriMesh {
        positions: positions.into_iter().map(|p| p * radius).collect(),
        triangle_group: vec![0; triangles.len()],
        triangles,
        groups: vec![symbol.to_string()],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn icosphere_is_closed_outward_and_on_the_sphere() {
        let m = icosphere(2.0, 2, "s");
        assert_eq!(m.triangles.len(), 320);
        assert_eq!(m.positions.len(), 162);
        assert!(m.is_closed());
        for p in &m.positions {
            assert!((p.length() - 2.0).abs() < 1e-12);
        }
        // Outward: the signed volume is positive and close to the ball's (within 5 % at 320 faces).
        let volume: f64 = m
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| m.positions[i as usize]);
                a.dot(b.cross(c)) / 6.0
            })
            .sum();
        let ball = 4.0 / 3.0 * std::f64::consts::PI * 8.0;
        assert!(volume > 0.95 * ball && volume < ball, "volume {volume} vs {ball}");
    }
}
