//! Small queries on triangle meshes that several stages need.

use std::collections::HashMap;

use glam::{DMat4, DVec3};

use super::TriMesh;

impl TriMesh {
    /// True when the mesh is watertight and consistently oriented: every directed edge (a, b) of a
    /// triangle is matched by exactly one (b, a) of another, and no triangle is degenerate in its
    /// indices. This is what "closed" means for mass properties and inside/outside tests.
    pub fn is_closed(&self) -> bool {
        if self.triangles.is_empty() {
            return false;
        }
        let mut directed: HashMap<(u32, u32), u32> = HashMap::with_capacity(self.triangles.len() * 3);
        for t in &self.triangles {
            if t[0] == t[1] || t[1] == t[2] || t[2] == t[0] {
                return false;
            }
            for k in 0..3 {
                *directed.entry((t[k], t[(k + 1) % 3])).or_insert(0) += 1;
            }
        }
        directed
            .iter()
            .all(|(&(a, b), &n)| n == 1 && directed.get(&(b, a)) == Some(&1))
    }

    /// Axis-aligned bounds of the mesh after `transform`, or `None` for a mesh with no triangles.
    pub fn bounds(&self, transform: &DMat4) -> Option<(DVec3, DVec3)> {
        let mut used = self
            .triangles
            .iter()
            .flatten()
            .map(|&i| self.positions[i as usize]);
        let first = transform.transform_point3(used.next()?);
        Some(used.fold((first, first), |(lo, hi), p| {
            let q = transform.transform_point3(p);
            (lo.min(q), hi.max(q))
        }))
    }
}

/// An axis-aligned box from `lo` to `hi`: 8 vertices, 12 outward-facing triangles, one group.
pub fn box_mesh(lo: DVec3, hi: DVec3) -> TriMesh {
    let corner = |i: u32| {
        DVec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        )
    };
    let quads = [
        [0, 2, 3, 1], // -z
        [4, 5, 7, 6], // +z
        [0, 1, 5, 4], // -y
        [2, 6, 7, 3], // +y
        [0, 4, 6, 2], // -x
        [1, 3, 7, 5], // +x
    ];
    let triangles: Vec<[u32; 3]> = quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect();
    TriMesh {
        positions: (0..8).map(corner).collect(),
        triangle_group: vec![0; triangles.len()],
        triangles,
        groups: vec![String::new()],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tetra() -> TriMesh {
        TriMesh {
            positions: vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z],
            triangles: vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]],
            triangle_group: vec![0; 4],
            groups: vec![String::new()],
        }
    }

    #[test]
    fn tetrahedron_is_closed_and_losing_a_face_opens_it() {
        let mut m = tetra();
        assert!(m.is_closed());
        m.triangles.pop();
        assert!(!m.is_closed());
    }

    #[test]
    fn inconsistent_orientation_is_not_closed() {
        let mut m = tetra();
        m.triangles[0] = [0, 1, 2];
        assert!(!m.is_closed());
    }

    #[test]
    fn bounds_follow_the_transform() {
        let t = DMat4::from_translation(DVec3::new(1.0, 2.0, 3.0)) * DMat4::from_scale(DVec3::splat(2.0));
        let (lo, hi) = tetra().bounds(&t).unwrap();
        assert_eq!(lo, DVec3::new(1.0, 2.0, 3.0));
        assert_eq!(hi, DVec3::new(3.0, 4.0, 5.0));
    }
}
