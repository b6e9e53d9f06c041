//! Scenes for the ice tools' tests.

use glam::DMat4;
use icefall::cli::shape::add_object;
use icefall::scene::{Material, MaterialKind, Scene, TriMesh};

/// A scene with one node `name` holding `mesh` (placed by `world`) in smooth ice of IOR 1.31.
pub fn ice_node_scene(name: &str, mesh: TriMesh, world: DMat4) -> Scene {
    let mut scene = Scene::empty("test");
    scene.materials.push(Material {
        id: "ice".into(),
        name: "ice".into(),
        kind: MaterialKind::Glass {
            tint: [1.0; 3],
            ior: 1.31,
        },
        ior: Some(1.31),
    });
    add_object(&mut scene, name, mesh, 0, world);
    scene
}
