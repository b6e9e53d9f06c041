//! Scenes for the ice tools' tests.

use glam::DMat4;
use icefall::scene::{Geometry, GeometryInstance, Material, MaterialKind, Node, Scene, Shape, TriMesh};

/// A scene with one node `name` holding `mesh` (placed by `world`) in smooth ice of IOR 1.31.
pub fn ice_node_scene(name: &str, mesh: TriMesh, world: DMat4) -> Scene {
    Scene {
        file: "test".into(),
        up_axis: "Z_UP".into(),
        meter: 1.0,
        geometries: vec![Geometry {
            id: format!("{name}-mesh"),
            name: name.into(),
            shape: Shape::Mesh(mesh),
        }],
        nodes: vec![Node {
            name: name.into(),
            id: name.into(),
            parent: None,
            local: world,
            world,
            instance: Some(GeometryInstance {
                geometry: 0,
                materials: vec![Some(0)],
            }),
        }],
        materials: vec![Material {
            id: "ice".into(),
            name: "ice".into(),
            kind: MaterialKind::Glass {
                tint: [1.0; 3],
                ior: 1.31,
            },
            ior: Some(1.31),
        }],
        lights: vec![],
        camera: None,
    }
}
