//! Scenes built in code for the report: a cracked cube (used when no scene file is given) and
//! single boxes for the stiff cases (slivers, fast spinners, a tunnelling piece).
//!
//! A box is a closed, outward-facing 12-triangle mesh around its node's origin; the node carries
//! the box's centre as a translation, as Blender does with "origin to geometry". No static
//! scenery: the floor is then z = 0.

use glam::{DMat4, DVec3};

use crate::scene::{Geometry, GeometryInstance, Node, Scene, Shape, TriMesh};

/// A closed box mesh with the given full side lengths, centred on the origin.
pub fn box_mesh(size: DVec3) -> TriMesh {
    crate::scene::box_mesh(-0.5 * size, 0.5 * size)
}

/// A scene of boxes: `(name, centre, full size)` each, no camera, lights or materials.
pub fn boxes(file: &str, pieces: &[(String, DVec3, DVec3)]) -> Scene {
    let mut scene = Scene::empty(file);
    for (name, centre, size) in pieces {
        let world = DMat4::from_translation(*centre);
        scene.nodes.push(Node {
            name: name.clone(),
            id: name.clone(),
            parent: None,
            local: world,
            world,
            instance: Some(GeometryInstance {
                geometry: scene.geometries.len(),
                materials: vec![None],
            }),
        });
        scene.geometries.push(Geometry {
            id: format!("{name}-mesh"),
            name: name.clone(),
            shape: Shape::Mesh(box_mesh(*size)),
        });
    }
    scene
}

/// One box piece named "piece" at `centre`.
pub fn single_box(centre: DVec3, size: DVec3) -> Scene {
    boxes("synthetic box", &[("piece".into(), centre, size)])
}

/// A cube of side `side` centred at `centre`, cracked into 8 boxes by three planes off the centre
/// (at 0.1, −0.15 and 0.05 of the side), so the pieces differ in size and none is symmetric.
pub fn cracked_cube(side: f64, centre: DVec3) -> Scene {
    let cuts = DVec3::new(0.1, -0.15, 0.05) * side;
    let lo = centre - DVec3::splat(0.5 * side);
    let hi = centre + DVec3::splat(0.5 * side);
    let mid = centre + cuts;
    let mut pieces = Vec::new();
    for i in 0..8 {
        let pick = |bit: usize, lo: f64, mid: f64, hi: f64| if i & bit == 0 { (lo, mid) } else { (mid, hi) };
        let (x0, x1) = pick(1, lo.x, mid.x, hi.x);
        let (y0, y1) = pick(2, lo.y, mid.y, hi.y);
        let (z0, z1) = pick(4, lo.z, mid.z, hi.z);
        let (a, b) = (DVec3::new(x0, y0, z0), DVec3::new(x1, y1, z1));
        pieces.push((format!("piece_{i}"), 0.5 * (a + b), b - a));
    }
    boxes("synthetic cracked cube", &pieces)
}

/// The same scene moved rigidly by `offset` (every node's world transform, and the roots' local ones).
pub fn translated(scene: &Scene, offset: DVec3) -> Scene {
    let t = DMat4::from_translation(offset);
    let mut out = scene.clone();
    for node in &mut out.nodes {
        node.world = t * node.world;
        if node.parent.is_none() {
            node.local = t * node.local;
        }
    }
    for light in &mut out.lights {
        light.world = t * light.world;
    }
    if let Some(camera) = &mut out.camera {
        camera.world = t * camera.world;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_is_closed_and_has_its_size() {
        let m = box_mesh(DVec3::new(1.0, 0.01, 0.001));
        assert!(m.is_closed());
        let (lo, hi) = m.bounds(&DMat4::IDENTITY).unwrap();
        assert_eq!(hi - lo, DVec3::new(1.0, 0.01, 0.001));
        // Outward orientation: the signed volume Σ a·(b×c)/6 is positive.
        let vol: f64 = m
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| m.positions[i as usize]);
                a.dot(b.cross(c)) / 6.0
            })
            .sum();
        assert!((vol - 1e-5).abs() < 1e-18, "{vol}");
    }

    #[test]
    fn cracked_cube_pieces_fill_the_cube() {
        let scene = cracked_cube(2.0, DVec3::new(0.0, 0.0, 3.0));
        assert_eq!(scene.nodes.len(), 8);
        let mut volume = 0.0;
        let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
        for node in &scene.nodes {
            let Shape::Mesh(m) = &scene.geometries[node.instance.as_ref().unwrap().geometry].shape else {
                unreachable!()
            };
            assert!(m.is_closed());
            let (a, b) = m.bounds(&node.world).unwrap();
            volume += (b - a).x * (b - a).y * (b - a).z;
            (lo, hi) = (lo.min(a), hi.max(b));
        }
        assert!((volume - 8.0).abs() < 1e-12);
        assert!((lo - DVec3::new(-1.0, -1.0, 2.0)).length() < 1e-12);
        assert!((hi - DVec3::new(1.0, 1.0, 4.0)).length() < 1e-12);
    }

    #[test]
    fn translation_moves_every_node() {
        let scene = cracked_cube(1.0, DVec3::ZERO);
        let far = translated(&scene, DVec3::new(1e5, 0.0, 0.0));
        for (a, b) in scene.nodes.iter().zip(&far.nodes) {
            let d = b.world.transform_point3(DVec3::ZERO) - a.world.transform_point3(DVec3::ZERO);
            assert_eq!(d, DVec3::new(1e5, 0.0, 0.0));
        }
    }
}
